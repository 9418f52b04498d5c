# Stage "regions": region decomposition of the filtered visibility, one job per setting
# (algorithm x k x eps, named in the file), and the landmark database of every setting.
# Pose-level settings are <algorithm>_k<k>_e<eps>, view-level ones (regions.views: the nodes are
# the database images) <algorithm>_k<k>_e<eps>_views; no algorithm name holds "_", so the two
# output patterns can never match one file.


rule decompose:
    input:
        visibility="data/{dataset}/visibility_filtered.parquet",
        poses="data/{dataset}/poses.csv",
    output:
        regions="data/{dataset}/regions/{algorithm}_k{k}_e{eps}.parquet",
        metrics="data/{dataset}/metrics/regions/{algorithm}_k{k}_e{eps}.json",
    wildcard_constraints:
        algorithm=r"[A-Za-z0-9.+\-]+",
        k=r"\d+",
        eps=r"\d+",
    params:
        delta=config["regions"]["delta"],
        holes=config["regions"]["holes"],
        seed=config["regions"]["seed"],
        phi=config["regions"]["phi"],
        improve=config["decomposition"]["improve"],
        connectivity=config["pose_graph"]["connectivity"],
        snap=pose_snap,
        graph=pose_graph_param,
        counts=pose_counts_param,
    log:
        "data/{dataset}/logs/regions/{algorithm}_k{k}_e{eps}.log",
    benchmark:
        "data/{dataset}/benchmarks/regions/{algorithm}_k{k}_e{eps}.tsv"
    script:
        "../scripts/regions.py"


rule decompose_views:
    input:
        visibility="data/{dataset}/visibility_filtered.parquet",
        classes="data/{dataset}/classes.parquet",
        poses="data/{dataset}/poses.csv",
    output:
        regions="data/{dataset}/regions/{algorithm}_k{k}_e{eps}_views.parquet",
        metrics="data/{dataset}/metrics/regions/{algorithm}_k{k}_e{eps}_views.json",
    wildcard_constraints:
        algorithm=r"[A-Za-z0-9.+\-]+",
        k=r"\d+",
        eps=r"\d+",
    params:
        delta=config["regions"]["delta"],
        holes=config["regions"]["holes"],
        seed=config["regions"]["seed"],
        phi=config["regions"]["phi"],
        improve=config["decomposition"]["improve"],
        connectivity=config["pose_graph"]["connectivity"],
        snap=pose_snap,
        graph=pose_graph_param,
        counts=pose_counts_param,
    log:
        "data/{dataset}/logs/regions/{algorithm}_k{k}_e{eps}_views.log",
    benchmark:
        "data/{dataset}/benchmarks/regions/{algorithm}_k{k}_e{eps}_views.tsv"
    script:
        "../scripts/regions_views.py"


rule landmarks:
    input:
        regions="data/{dataset}/regions/{setting}.parquet",
        classes="data/{dataset}/classes.parquet",
        features="data/{dataset}/features.parquet",
        fitted="data/{dataset}/poses.parquet",
        poses="data/{dataset}/poses.csv",
    output:
        landmarks="data/{dataset}/landmarks/{setting}.parquet",
        metrics="data/{dataset}/metrics/landmarks/{setting}.json",
    params:
        downstream=config["poses"]["downstream"],  # whose fitted poses the model views carry
    log:
        "data/{dataset}/logs/landmarks/{setting}.log",
    benchmark:
        "data/{dataset}/benchmarks/landmarks/{setting}.tsv"
    script:
        "../scripts/landmarks.py"
