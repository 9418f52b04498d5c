# Stage "report": metrics of every stage in one file (the HTML report builds on it).


rule metrics:
    input:
        lambda w: metric_fragments(w.dataset),
    output:
        "reports/{dataset}/metrics.json",
    log:
        "data/{dataset}/logs/metrics.log",
    params:
        # stage_times: the job DAG up to this file (Snakemake's own) and the jobs' benchmark files
        snakefile=os.path.relpath(workflow.main_snakefile),
        benchmarks=lambda w: f"data/{w.dataset}/benchmarks",
        workers=config["report"]["stage_times"]["workers"],
    script:
        "../scripts/metrics.py"


# The HTML page: every stage's numbers, tables and figures in one self-contained file (figures
# embedded), and the figures that matter also as files for `snakemake --report report.html`
# (their list and captions: REPORT_FIGURES in common.smk).
rule report_html:
    input:
        unpack(report_html_inputs),
    output:
        html=report("reports/{dataset}/index.html", caption="../report/index.rst", category="0 Overview"),
        figures=report_figures(),
    params:
        connectivity=config["pose_graph"]["connectivity"],
        snap=pose_snap,
        graph=pose_graph_param,
        benchmarks=lambda w: f"data/{w.dataset}/benchmarks",
    log:
        "data/{dataset}/logs/report.log",
    script:
        "../scripts/report.py"


# The simulator's page (part of target "simulate"): Tables 8.2-8.4 beside the thesis's, the example
# world and the simulator jobs' times. reports/sim/index.html also matches rule report_html.
rule report_sim_html:
    input:
        metrics="reports/sim/metrics.json",
        world="reports/sim/world.png",
    output:
        html=report("reports/sim/index.html", caption="../report/sim_index.rst", category="7 Simulator"),
        figures=[
            report(
                f"reports/sim/figures/{name}.png",
                caption=f"../report/sim_{name}.rst",
                category="7 Simulator",
            )
            for name in ("regions", "poses_per_region")
        ],
    params:
        benchmarks="data/sim/benchmarks",
    log:
        "data/sim/logs/report_html.log",
    script:
        "../scripts/report_sim.py"


ruleorder: report_sim_html > report_html
