# Stage "report": metrics of every stage in one file (the HTML report builds on it).


rule metrics:
    input:
        lambda w: metric_fragments(w.dataset),
    output:
        "reports/{dataset}/metrics.json",
    log:
        "data/{dataset}/logs/metrics.log",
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
        benchmarks=lambda w: f"data/{w.dataset}/benchmarks",
    log:
        "data/{dataset}/logs/report.log",
    script:
        "../scripts/report.py"
