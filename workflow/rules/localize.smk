# Stage "localize": queries that never entered the database, their SIFT features, 3-D
# landmarks from the fitted poses, and every localizer on every database; metrics and report
# section. A preset renders its query set; a user's dataset is localized when it brings
# data/<d>/queries/ (images/, camera.yaml, optionally poses.csv with the truth).


rule render_queries:
    output:
        images=directory("data/{dataset}/queries/images"),
        poses="data/{dataset}/queries/poses.csv",
        camera="data/{dataset}/queries/camera.yaml",
        cameras="data/{dataset}/queries/gt/cameras.parquet",
    wildcard_constraints:
        dataset="|".join(re.escape(p) for p in PRESETS) or "^$",
    params:
        preset=lambda w: PRESETS[w.dataset],
        queries=dataset_queries,
    threads: workflow.cores
    log:
        "data/{dataset}/logs/localize/render_queries.log",
    benchmark:
        "data/{dataset}/benchmarks/localize/render_queries.tsv"
    script:
        "../scripts/localize_queries.py"


rule query_features:
    input:
        images="data/{dataset}/queries/images",
        camera="data/{dataset}/queries/camera.yaml",
        database="data/{dataset}/images",
    output:
        "data/{dataset}/queries/features.parquet",
    params:
        sift=config["features"]["sift"],
    log:
        "data/{dataset}/logs/localize/query_features.log",
    benchmark:
        "data/{dataset}/benchmarks/localize/query_features.tsv"
    script:
        "../scripts/localize_query_features.py"


# The fitted poses of ours (poses/ours.parquet: the "ours" rows of poses.parquet), so that the
# stage does not wait for the COLMAP cross-check.
rule points:
    input:
        classes="data/{dataset}/classes.parquet",
        features="data/{dataset}/features.parquet",
        fitted="data/{dataset}/poses/ours.parquet",
        poses="data/{dataset}/poses.csv",
        camera="data/{dataset}/camera.yaml",
    output:
        points="data/{dataset}/points.parquet",
        metrics="data/{dataset}/metrics/points.json",
    params:
        points=LOC["points"],
        snap=pose_snap,
    log:
        "data/{dataset}/logs/localize/points.log",
    benchmark:
        "data/{dataset}/benchmarks/localize/points.tsv"
    script:
        "../scripts/localize_points.py"


rule points_truth:
    input:
        classes="data/{dataset}/classes.parquet",
        features="data/{dataset}/features.parquet",
        fitted="data/{dataset}/poses/ours.parquet",
        poses="data/{dataset}/poses.csv",
        camera="data/{dataset}/camera.yaml",
        scene="data/{dataset}/gt/scene.json",
        cameras="data/{dataset}/gt/cameras.parquet",
    output:
        metrics="data/{dataset}/metrics/points_truth.json",
    wildcard_constraints:
        dataset="|".join(re.escape(p) for p in PRESETS) or "^$",
    params:
        points=LOC["points"],
        eps=config["classes"]["eps"],
        connectivity=config["pose_graph"]["connectivity"],
        snap=pose_snap,
        truth=config["classes"]["truth"],
    log:
        "data/{dataset}/logs/localize/points_truth.log",
    benchmark:
        "data/{dataset}/benchmarks/localize/points_truth.tsv"
    script:
        "../scripts/localize_points_truth.py"


rule localize_members:
    input:
        classes="data/{dataset}/classes.parquet",
        features="data/{dataset}/features.parquet",
    output:
        "data/{dataset}/localization/members.parquet",
    log:
        "data/{dataset}/logs/localize/members.log",
    script:
        "../scripts/localize_members.py"


rule localize_full:
    input:
        unpack(localize_inputs),
    output:
        full="data/{dataset}/localization/full.parquet",
        nearest="data/{dataset}/localization/nearest.parquet",
        full_seconds="data/{dataset}/localization/full.seconds.json",
        nearest_seconds="data/{dataset}/localization/nearest.seconds.json",
    params:
        localize=LOCALIZER,
        snap=pose_snap,
        queries=lambda w: f"data/{w.dataset}/queries",
    log:
        "data/{dataset}/logs/localize/full.log",
    benchmark:
        "data/{dataset}/benchmarks/localize/full.tsv"
    script:
        "../scripts/localize_run.py"


# A region database is the setting's regions (their k landmarks each) with the landmarks' 3-D
# points and descriptors; the model views of landmarks/<setting>.parquet are used by no localizer,
# so the job needs only regions/<setting>.parquet (pose-level or view-level).
rule localize_setting:
    input:
        unpack(localize_inputs),
        regions="data/{dataset}/regions/{setting}.parquet",
    output:
        **{
            f"{output_key(m)}_seconds": f"data/{{dataset}}/localization/{m}_{{setting}}.seconds.json"
            for m in SETTING_METHODS
        },
        **{output_key(m): f"data/{{dataset}}/localization/{m}_{{setting}}.parquet" for m in SETTING_METHODS},
    wildcard_constraints:
        setting=r"[A-Za-z0-9.+\-]+_k\d+_e\d+(_views)?",
    params:
        localize=LOCALIZER,
        snap=pose_snap,
        queries=lambda w: f"data/{w.dataset}/queries",
    log:
        "data/{dataset}/logs/localize/{setting}.log",
    benchmark:
        "data/{dataset}/benchmarks/localize/{setting}.tsv"
    script:
        "../scripts/localize_run.py"


rule localize_metrics:
    input:
        unpack(query_inputs),
        tables=lambda w: localization_outputs(w.dataset),
        seconds=lambda w: localization_seconds(w.dataset),
        poses="data/{dataset}/poses.csv",
    output:
        metrics="data/{dataset}/metrics/localization.json",
    params:
        snap=pose_snap,
        graph=pose_graph_param,
        queries=lambda w: f"data/{w.dataset}/queries",
    log:
        "data/{dataset}/logs/localize/metrics.log",
    script:
        "../scripts/localize_metrics.py"
