# Stage "classes": feature equivalence classes (thesis Algorithm 6.3). The pose pairs within eps
# are split into blocks of equal work, matched as separate single-threaded jobs (scatter), and
# one job joins the matches into classes and visibility sets (gather).


rule classes_match:
    input:
        features="data/{dataset}/features.parquet",
        poses="data/{dataset}/poses.csv",
    output:
        temp("data/{dataset}/classes/block_{block}.parquet"),
    wildcard_constraints:
        block=r"\d+",
    params:
        eps=config["classes"]["eps"],
        tau=config["classes"]["tau"],
        blocks=config["classes"]["blocks"],
        connectivity=config["pose_graph"]["connectivity"],
        snap=pose_snap,
        graph=pose_graph_param,
    threads: 1
    resources:
        mem_mb=2000,  # measured ~1 GB peak RSS on room (374k features)
    log:
        "data/{dataset}/logs/classes/match_{block}.log",
    benchmark:
        "data/{dataset}/benchmarks/classes/match_{block}.tsv"
    script:
        "../scripts/classes_match.py"


rule classes_gather:
    input:
        blocks=expand(
            "data/{{dataset}}/classes/block_{block}.parquet", block=range(config["classes"]["blocks"])
        ),
        features="data/{dataset}/features.parquet",
        poses="data/{dataset}/poses.csv",
        camera="data/{dataset}/camera.yaml",
    output:
        classes="data/{dataset}/classes.parquet",
        visibility="data/{dataset}/visibility.parquet",
        metrics="data/{dataset}/metrics/classes.json",
    params:
        eps=config["classes"]["eps"],
        tau=config["classes"]["tau"],
        blocks=config["classes"]["blocks"],
        connectivity=config["pose_graph"]["connectivity"],
        snap=pose_snap,
        graph=pose_graph_param,
        geometry=config["classes"]["geometry"],
    log:
        "data/{dataset}/logs/classes/gather.log",
    benchmark:
        "data/{dataset}/benchmarks/classes/gather.tsv"
    script:
        "../scripts/classes_gather.py"


rule classes_truth:
    input:
        classes="data/{dataset}/classes.parquet",
        features="data/{dataset}/features.parquet",
        poses="data/{dataset}/poses.csv",
        camera="data/{dataset}/camera.yaml",
        scene="data/{dataset}/gt/scene.json",
        cameras="data/{dataset}/gt/cameras.parquet",
    output:
        metrics="data/{dataset}/metrics/classes_truth.json",
    wildcard_constraints:
        dataset="|".join(re.escape(p) for p in PRESETS) or "^$",
    params:
        eps=config["classes"]["eps"],
        connectivity=config["pose_graph"]["connectivity"],
        snap=pose_snap,
        graph=pose_graph_param,
        truth=config["classes"]["truth"],
    log:
        "data/{dataset}/logs/classes/truth.log",
    benchmark:
        "data/{dataset}/benchmarks/classes/truth.tsv"
    script:
        "../scripts/classes_truth.py"
