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
