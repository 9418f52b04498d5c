# Target "simulate": random worlds of thesis §8.1-8.2, every decomposition algorithm on each, the
# exact optimum on windows of a few worlds, and Tables 8.2-8.4 next to the thesis's numbers.
# Worlds are made and decomposed in chunks of simulate.worlds_per_chunk (one job each).


rule simulate_worlds:
    output:
        "data/sim/worlds/{setting}/{chunk}.parquet",
    params:
        simulate=config["simulate"],
        improve=config["decomposition"]["improve"],
        worlds=lambda w: sim_chunk_worlds(int(w.chunk)),
    log:
        "data/sim/logs/worlds/{setting}/{chunk}.log",
    benchmark:
        "data/sim/benchmarks/worlds/{setting}/{chunk}.tsv"
    script:
        "../scripts/simulate_worlds.py"


rule simulate_decompose:
    input:
        "data/sim/worlds/{setting}/{chunk}.parquet",
    output:
        "data/sim/decompositions/{setting}/{chunk}.parquet",
    params:
        simulate=config["simulate"],
        improve=config["decomposition"]["improve"],
    log:
        "data/sim/logs/decompose/{setting}/{chunk}.log",
    benchmark:
        "data/sim/benchmarks/decompose/{setting}/{chunk}.tsv"
    script:
        "../scripts/simulate_decompose.py"


rule simulate_optimum:
    input:
        lambda w: sim_optimum_chunks(w.setting),
    output:
        "data/sim/optimum/{setting}.parquet",
    params:
        simulate=config["simulate"],
        improve=config["decomposition"]["improve"],
    log:
        "data/sim/logs/optimum/{setting}.log",
    benchmark:
        "data/sim/benchmarks/optimum/{setting}.tsv"
    script:
        "../scripts/simulate_optimum.py"


rule simulate_gather:
    input:
        chunks=[f"data/sim/decompositions/{s}/{c}.parquet" for s in SIM_SETTINGS for c in sim_chunks()],
        optimum=[f"data/sim/optimum/{s}.parquet" for s in SIM_SETTINGS],
    output:
        "data/sim/decompositions.parquet",
    params:
        simulate=config["simulate"],
        improve=config["decomposition"]["improve"],
    log:
        "data/sim/logs/gather.log",
    script:
        "../scripts/simulate_gather.py"


rule simulate_report:
    input:
        "data/sim/decompositions.parquet",
    output:
        tables="reports/sim/tables.md",
        metrics="reports/sim/metrics.json",
    params:
        simulate=config["simulate"],
        improve=config["decomposition"]["improve"],
    log:
        "data/sim/logs/report.log",
    script:
        "../scripts/simulate_report.py"


rule simulate_plot:
    output:
        "reports/sim/world.png",
    params:
        simulate=config["simulate"],
        improve=config["decomposition"]["improve"],
    log:
        "data/sim/logs/plot.log",
    script:
        "../scripts/simulate_plot.py"


# reports/sim/metrics.json would also match the image pipeline's reports/{dataset}/metrics.json.
ruleorder: simulate_report > metrics
