# Stage "tracking" (issue 16): trajectories of a moving robot (rendered for a preset, or a user's own
# under data/<d>/trajectories/<name>/), their SIFT features, and every tracker on every configured
# database: sigma-MCL, EKF (active, all), the single-frame localizer, each with the rig and with the
# forward camera alone, and dead reckoning; metrics fragment and report section.

TRK = config["tracking"]
TRACKERS = ["mcl", "ekf-active", "ekf-all", "single"]
TRACK_CAMERAS = ["rig", "forward"]


def trajectories(dataset):
    """Trajectory names: a preset's from the config, a user's dataset's folders that hold frames.csv."""
    if is_preset(dataset):
        return list(TRK["trajectories"].get(dataset, {}).get("frames", {}))
    root = Path(f"data/{dataset}/trajectories")
    return sorted(p.name for p in root.iterdir() if (p / "frames.csv").is_file()) if root.is_dir() else []


def tracking_outputs(dataset):
    """Every per-frame table of the tracking stage."""
    root = f"data/{dataset}/tracking"
    out = []
    for t in trajectories(dataset):
        out.append(f"{root}/odometry_{t}.parquet")
        out += [f"{root}/{m}-{c}-{d}_{t}.parquet" for d in TRK["databases"] for m in TRACKERS
                for c in TRACK_CAMERAS]
    return out


def tracking_seconds(dataset):
    """The timing sidecars of those tables (per-frame seconds: no part of the Parquet bytes)."""
    return [t.replace(".parquet", ".seconds.json") for t in tracking_outputs(dataset)]


def tracking_metric_fragments(dataset):
    return [f"data/{dataset}/metrics/tracking.json"] if trajectories(dataset) else []


def trajectory_files(wildcards):
    root = f"data/{wildcards.dataset}/trajectories/{wildcards.trajectory}"
    return {"frames": f"{root}/frames.csv", "image_list": f"{root}/images.csv", "rig": f"{root}/rig.yaml",
            "camera": f"{root}/camera.yaml", "images": f"{root}/images"}


def tracking_database_inputs(wildcards):
    root = f"data/{wildcards.dataset}"
    inputs = {**trajectory_files(wildcards),
              "features": f"{root}/tracking/features/{wildcards.trajectory}.parquet",
              "members": f"{root}/localization/members.parquet", "points": f"{root}/points.parquet",
              "fitted": f"{root}/poses.parquet", "poses": f"{root}/poses.csv"}
    if wildcards.database != "full":
        inputs["landmarks"] = f"{root}/landmarks/{wildcards.database}.parquet"
        inputs["regions"] = f"{root}/regions/{wildcards.database}.parquet"
    return inputs


wildcard_constraints:
    trajectory=r"[A-Za-z0-9-]+",
    database=r"full|[A-Za-z0-9.+\-]+_k\d+_e\d+",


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
        tracking=TRK,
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
        **{f"{m}_{c}": f"data/{{dataset}}/tracking/{m}-{c}-{{database}}_{{trajectory}}.parquet"
           for m in TRACKERS for c in TRACK_CAMERAS},
        **{f"{m}_{c}_seconds": f"data/{{dataset}}/tracking/{m}-{c}-{{database}}_{{trajectory}}.seconds.json"
           for m in TRACKERS for c in TRACK_CAMERAS},
    params:
        tracking=TRK,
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


rule tracking_odometry:
    input:
        unpack(trajectory_files),
    output:
        "data/{dataset}/tracking/odometry_{trajectory}.parquet",
        "data/{dataset}/tracking/odometry_{trajectory}.seconds.json",
    params:
        tracking=TRK,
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
        tracking=TRK,
    log:
        "data/{dataset}/logs/tracking/metrics.log",
    script:
        "../scripts/tracking_metrics.py"
