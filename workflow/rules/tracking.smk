# Stage "tracking": trajectories of a moving robot (rendered for a preset, or a user's own
# under data/<d>/trajectories/<name>/), their SIFT features, and every tracker on every configured
# database (full, region settings, same-size baselines): sigma-MCL, EKF (active, all), the
# single-frame localizer, each with the rig and with the forward camera alone, sigma-MCL with region
# switching on the region databases, and dead reckoning; metrics fragment and report section.


wildcard_constraints:
    trajectory=TRAJECTORY_NAME,
    database=r"full|((kcover|random|ilp)_)?[A-Za-z0-9.+\-]+_k\d+_e\d+(_views)?",


rule render_trajectory:
    output:
        images=directory("data/{dataset}/trajectories/{trajectory}/images"),
        poses="data/{dataset}/trajectories/{trajectory}/poses.csv",
        camera="data/{dataset}/trajectories/{trajectory}/camera.yaml",
        cameras="data/{dataset}/trajectories/{trajectory}/gt/cameras.parquet",
        frames="data/{dataset}/trajectories/{trajectory}/frames.csv",
        image_list="data/{dataset}/trajectories/{trajectory}/images.csv",
        rig="data/{dataset}/trajectories/{trajectory}/rig.yaml",
    wildcard_constraints:
        dataset="|".join(re.escape(p) for p in PRESETS) or "^$",
    params:
        preset=lambda w: PRESETS[w.dataset],
        tracking=trajectory_tracking,
        frames=lambda w: TRK["trajectories"][w.dataset]["frames"][w.trajectory],
    threads: workflow.cores
    log:
        "data/{dataset}/logs/tracking/render_{trajectory}.log",
    benchmark:
        "data/{dataset}/benchmarks/tracking/render_{trajectory}.tsv"
    script:
        "../scripts/tracking_render.py"


rule trajectory_features:
    input:
        images="data/{dataset}/trajectories/{trajectory}/images",
        camera="data/{dataset}/trajectories/{trajectory}/camera.yaml",
        database="data/{dataset}/images",
    output:
        "data/{dataset}/tracking/features/{trajectory}.parquet",
    params:
        sift=config["features"]["sift"],
    log:
        "data/{dataset}/logs/tracking/features_{trajectory}.log",
    benchmark:
        "data/{dataset}/benchmarks/tracking/features_{trajectory}.tsv"
    script:
        "../scripts/localize_query_features.py"


rule tracking_database:
    input:
        unpack(tracking_database_inputs),
    output:
        **{
            f"{output_key(m)}_{c}": f"data/{{dataset}}/tracking/{m}-{c}-{{database}}_{{trajectory}}.parquet"
            for m in TRACKERS
            for c in TRACK_CAMERAS
        },
        **{
            f"{output_key(m)}_{c}_seconds": f"data/{{dataset}}/tracking/{m}-{c}-{{database}}_{{trajectory}}.seconds.json"
            for m in TRACKERS
            for c in TRACK_CAMERAS
        },
    params:
        tracking=tracker_tracking,
        localize=LOC,
        folder=lambda w: f"data/{w.dataset}/trajectories/{w.trajectory}",
        floor_preset=lambda w: PRESETS.get(w.dataset),
        snap=pose_snap,
    log:
        "data/{dataset}/logs/tracking/{database}_{trajectory}.log",
    benchmark:
        "data/{dataset}/benchmarks/tracking/{database}_{trajectory}.tsv"
    script:
        "../scripts/tracking_run.py"


# Region switching matches each frame against the landmarks its particle cloud's regions hold, so
# it cannot share the other trackers' one matching per frame: a job of its own, region databases only.
rule tracking_switching:
    input:
        unpack(tracking_database_inputs),
    output:
        **{
            f"mcl_switch_{c}": f"data/{{dataset}}/tracking/mcl-switch-{c}-{{database}}_{{trajectory}}.parquet"
            for c in TRACK_CAMERAS
        },
        **{
            f"mcl_switch_{c}_seconds": f"data/{{dataset}}/tracking/mcl-switch-{c}-{{database}}_{{trajectory}}.seconds.json"
            for c in TRACK_CAMERAS
        },
    wildcard_constraints:
        database=r"[A-Za-z0-9.+\-]+_k\d+_e\d+(_views)?",
    params:
        tracking=dataset_tracking,
        localize=LOC,
        folder=lambda w: f"data/{w.dataset}/trajectories/{w.trajectory}",
        floor_preset=lambda w: PRESETS.get(w.dataset),
        snap=pose_snap,
    log:
        "data/{dataset}/logs/tracking/switch_{database}_{trajectory}.log",
    benchmark:
        "data/{dataset}/benchmarks/tracking/switch_{database}_{trajectory}.tsv"
    script:
        "../scripts/tracking_run.py"


rule tracking_odometry:
    input:
        unpack(trajectory_files),
    output:
        "data/{dataset}/tracking/odometry_{trajectory}.parquet",
        "data/{dataset}/tracking/odometry_{trajectory}.seconds.json",
    params:
        tracking=dataset_tracking,
        folder=lambda w: f"data/{w.dataset}/trajectories/{w.trajectory}",
    log:
        "data/{dataset}/logs/tracking/odometry_{trajectory}.log",
    script:
        "../scripts/tracking_run.py"


rule tracking_metrics:
    input:
        tables=lambda w: tracking_outputs(w.dataset),
        seconds=lambda w: tracking_seconds(w.dataset),
    output:
        metrics="data/{dataset}/metrics/tracking.json",
    params:
        tracking=dataset_tracking,
    log:
        "data/{dataset}/logs/tracking/metrics.log",
    script:
        "../scripts/tracking_metrics.py"
