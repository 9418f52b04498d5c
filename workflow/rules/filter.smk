# Stage "filter": keep only classes whose visibility areas are large, compact and nearly convex.


rule filter_visibility:
    input:
        visibility="data/{dataset}/visibility.parquet",
        poses="data/{dataset}/poses.csv",
    output:
        visibility="data/{dataset}/visibility_filtered.parquet",
        stats="data/{dataset}/filter_stats.parquet",
        metrics="data/{dataset}/metrics/filtering.json",
    params:
        filter=config["filter"],
        snap=pose_snap,
        graph=pose_graph_param,
        counts=pose_counts_param,
    log:
        "data/{dataset}/logs/filter.log",
    benchmark:
        "data/{dataset}/benchmarks/filter.tsv"
    script:
        "../scripts/filter.py"
