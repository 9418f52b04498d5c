# Glue shared by all stages: config validation, dataset paths, wildcard constraints.
import json
import re
from pathlib import Path

from snakemake.utils import validate

from landmarkdb.config import validate_config
from landmarkdb.dataset import has_grid_indices
from landmarkdb.errors import InputError
from landmarkdb.pose_graph import position_graph_settings
from landmarkdb.render.presets import preset_problems
from landmarkdb.tracking.databases import region_setting

# Our check first: it names every offending key in one line each (and checks preset geometry);
# snakemake's validate then applies the same schema as the workflow's formal contract.
validate_config(config, workflow.source_path("../schemas/config.schema.yaml"), checks=[preset_problems])
validate(config, "../schemas/config.schema.yaml")

DATASET = config["dataset"]
PRESETS = config["render"]["presets"]


wildcard_constraints:
    dataset=r"[A-Za-z0-9_][A-Za-z0-9_.\-]*",  # one plain folder name (not . or ..), as in the schema
    chunk=r"\d+",


def is_preset(dataset):
    """A synthetic preset is rendered by the pipeline; any other dataset must already exist."""
    return dataset in PRESETS


def pose_snap(wildcards):
    """Param `snap` of the rules whose outputs depend on the pose grid: pose_graph.snap_spacing when
    the dataset's poses.csv has no grid indices (they are then snapped from x, y), else None, so
    that changing the spacing reruns exactly what it shapes, and only for such datasets."""
    poses = Path(f"data/{wildcards.dataset}/poses.csv")
    if is_preset(wildcards.dataset) or not poses.is_file() or has_grid_indices(poses):
        return None
    return config["pose_graph"]["snap_spacing"]


def pose_graph_param(wildcards):
    """Param `graph` of the rules whose outputs depend on the pose graph: None where it is the grid
    (a preset, grid indices in poses.csv, or pose_graph.snap_spacing set), else the position
    graph's settings, so that they rerun exactly the datasets they shape."""
    poses = Path(f"data/{wildcards.dataset}/poses.csv")
    gridded = (
        is_preset(wildcards.dataset)
        or not poses.is_file()
        or has_grid_indices(poses)
        or config["pose_graph"]["snap_spacing"] is not None
    )
    return position_graph_settings(config["pose_graph"], gridded)


def pose_counts_param(wildcards):
    """Param `counts` of the filter and decompose rules: what scales the thesis's pose counts on a
    position graph (landmarkdb/capture_scale.py), or None where the config's values hold (a grid,
    or pose_graph.scale_counts off), so that grids are untouched."""
    if pose_graph_param(wildcards) is None or not config["pose_graph"]["scale_counts"]:
        return None
    return {
        "block": config["filter"]["block"],
        "min_poses": config["filter"]["min_poses"],
        "delta": config["regions"]["delta"],
    }


def dataset_inputs(dataset):
    """The dataset-format files every stage reads (images/, poses.csv, camera.yaml)."""
    root = f"data/{dataset}"
    return {
        "images": f"{root}/images",
        "poses": f"{root}/poses.csv",
        "camera": f"{root}/camera.yaml",
    }


REGION_SETTINGS = [
    f"{a}_k{k}_e{e}"
    for a in config["regions"]["algorithms"]
    for k in config["regions"]["k"]
    for e in config["regions"]["eps"]
]

VIEWS = config["regions"]["views"]
# view-level settings, decomposed by decompose_views: the nodes are the database images
VIEW_SETTINGS = [
    f"{a}_k{k}_e{e}_views" for a in VIEWS["algorithms"] for k in VIEWS["k"] for e in VIEWS["eps"]
]


def region_outputs(dataset):
    """Decompositions and landmark databases of every configured setting, pose- and view-level."""
    return [
        f"data/{dataset}/{kind}/{s}.parquet"
        for kind in ("regions", "landmarks")
        for s in REGION_SETTINGS + VIEW_SETTINGS
    ]


def metric_fragments(dataset):
    """The metrics fragments (data/<d>/metrics/...json) merged into reports/<d>/metrics.json."""
    names = ["classes", "poses", "filtering"]
    if is_preset(dataset):
        names.insert(1, "classes_truth")
    names += [f"{kind}/{s}" for kind in ("regions", "landmarks") for s in REGION_SETTINGS + VIEW_SETTINGS]
    return (
        [f"data/{dataset}/metrics/{name}.json" for name in names]
        + localize_metric_fragments(dataset)
        + tracking_metric_fragments(dataset)
    )


# The report page (report_html): its figure files, wrapped for `snakemake --report`, and inputs.
REPORT_FIGURES = {  # figure name -> (caption file under workflow/report/, report category)
    "keypoints": ("keypoints.rst", "1 Dataset"),
    "poses_per_class": ("poses_per_class.rst", "2 Feature classes"),
    "pose_fit": ("pose_fit.rst", "3 Pose fit"),
    "region_sizes": ("region_sizes.rst", "4 Filtering"),
    "visibility_regions": ("visibility_regions.rst", "4 Filtering"),
    "stage_times": ("stage_times.rst", "6 Stage times"),
    "localization_recall": ("localization_recall.rst", "5b Localization"),
    "localization_failures": ("localization_failures.rst", "5b Localization"),
    "tracking_errors": ("tracking_errors.rst", "5c Tracking"),
    "tracking_paths": ("tracking_paths.rst", "5c Tracking"),
}


def report_figures():
    """The figure files of rule report_html, each wrapped for Snakemake's report."""
    wrap = report  # a line that starts with `report(` reads as the directive to Snakemake's parser
    figures = [
        wrap(f"reports/{{dataset}}/figures/{name}.png", caption=f"../report/{caption}", category=category)
        for name, (caption, category) in REPORT_FIGURES.items()
    ]
    figures += [
        wrap(
            f"reports/{{dataset}}/figures/decomposition_{s}.png",
            caption="../report/decomposition.rst",
            category="5 Region decomposition",
            subcategory=s,
        )
        for s in REGION_SETTINGS
    ]
    return figures


def report_html_inputs(wildcards):
    """Every stage output the report page shows (benchmark files are found by the script)."""
    root = f"data/{wildcards.dataset}"
    return {
        "metrics": f"reports/{wildcards.dataset}/metrics.json",
        "poses": f"{root}/poses.csv",
        "features": f"{root}/features.parquet",
        "fitted": f"{root}/poses.parquet",
        "visibility": f"{root}/visibility.parquet",
        "filtered": f"{root}/visibility_filtered.parquet",
        "filter_stats": f"{root}/filter_stats.parquet",
        "regions": [f"{root}/regions/{s}.parquet" for s in REGION_SETTINGS],
        **localize_report_inputs(wildcards.dataset),
        "tracking": tracking_outputs(wildcards.dataset),
    }


# --- Target "simulate": worlds are made and decomposed in chunks -------------------------------
SIM = config["simulate"]
SIM_SETTINGS = list(SIM["settings"])


def sim_chunks():
    """Chunk ids 0..c-1 covering the simulate.worlds worlds of each setting."""
    return list(range(-(-SIM["worlds"] // SIM["worlds_per_chunk"])))


def sim_chunk_worlds(chunk):
    """The world indices of one chunk (from simulate.first_world on)."""
    size, first = SIM["worlds_per_chunk"], SIM["first_world"]
    return list(range(first + chunk * size, first + min((chunk + 1) * size, SIM["worlds"])))


def sim_optimum_chunks(setting):
    """The world chunks holding the first simulate.optimum.worlds worlds of a setting."""
    n = min(SIM["optimum"]["worlds"], SIM["worlds"])
    last = -(-n // SIM["worlds_per_chunk"])
    return [f"data/sim/worlds/{setting}/{c}.parquet" for c in range(last)]


def colmap_merge_inputs(wildcards):
    """Inputs of poses_colmap_merge: the component list (checkpoint poses_colmap_database)
    and, per component, the mapper's poses and summary."""
    root = f"data/{wildcards.dataset}"
    components = checkpoints.poses_colmap_database.get(dataset=wildcards.dataset).output.components
    n = len(json.loads(Path(components).read_text())["components"])
    mapper = f"{root}/poses/colmap_{wildcards.mapper}"
    return {
        "components": components,
        "poses": f"{root}/poses.csv",
        "models": [f"{mapper}/{c}.parquet" for c in range(n)],
        "summaries": [f"{mapper}/{c}.json" for c in range(n)],
    }


def poses_gather_inputs(wildcards):
    """Inputs of poses_gather: every method's poses and timings, and ground truth for a
    preset or for any dataset that brings its own gt/cameras.parquet (then scored the same way)."""
    root = f"data/{wildcards.dataset}"
    inputs = {
        "poses": f"{root}/poses.csv",
        "pairs": f"{root}/poses/pairs.json",
        "database": f"{root}/poses/colmap_database.json",
        "ours": f"{root}/poses/ours.parquet",
        "ours_summary": f"{root}/poses/ours.json",
    }
    if config["poses"]["refine"]["enabled"]:
        inputs["ours_refined"] = f"{root}/poses/ours_refined.parquet"
        inputs["ours_refined_summary"] = f"{root}/poses/ours_refined.json"
    for mapper in config["poses"]["colmap"]["mappers"]:
        inputs[f"colmap_{mapper}"] = f"{root}/poses/colmap_{mapper}.parquet"
        inputs[f"colmap_{mapper}_summary"] = f"{root}/poses/colmap_{mapper}.json"
    truth = f"{root}/gt/cameras.parquet"
    if is_preset(wildcards.dataset) or Path(truth).exists():
        inputs["truth"] = truth
    return inputs


# Stage "localize" (rules/localize.smk): its parameters, outputs and inputs. The rule files hold
# rules only (snakemake --lint: no functions next to rules).

LOC = config["localize"]
LOCALIZER = {
    k: LOC[k] for k in ("descriptors", "seed", "ilp_node_limit", "localizer")
}  # what shapes an estimate


def dataset_queries(wildcards):
    """The query section with only this dataset's counts: adding another preset must not
    re-render this dataset's queries."""
    q = LOC["queries"]
    return {**q, "counts": {wildcards.dataset: q["counts"][wildcards.dataset]}}


SETTING_METHODS = (  # the per-query tables of one localize_setting job (landmarkdb.localize.runs)
    "regions",
    "online",
    "flat",
    "kcover",
    "random",
    "ilp",
    "kcover-online",
    "full-online",
)


def output_key(method):
    """The output name of a method's table in its job (an identifier: kcover-online -> kcover_online)."""
    return method.replace("-", "_")


LOCALIZED_SETTINGS = (
    REGION_SETTINGS + VIEW_SETTINGS
    if LOC["settings"] == "all"
    else [s for s in REGION_SETTINGS + VIEW_SETTINGS if s in LOC["settings"]]
)


def has_queries(dataset):
    """A preset, or a user's dataset with a queries/images folder."""
    return is_preset(dataset) or Path(f"data/{dataset}/queries/images").is_dir()


def localization_outputs(dataset):
    """Every per-query table of the localize stage (none without queries)."""
    if not has_queries(dataset):
        return []
    root = f"data/{dataset}/localization"
    methods = ["full", "nearest"] + [f"{m}_{s}" for s in LOCALIZED_SETTINGS for m in SETTING_METHODS]
    return [f"{root}/{m}.parquet" for m in methods]


def localization_seconds(dataset):
    """The timing sidecars of those tables (per-query seconds: no part of the Parquet bytes)."""
    return [t.replace(".parquet", ".seconds.json") for t in localization_outputs(dataset)]


def localize_metric_fragments(dataset):
    """The localize stage's metrics fragments (merged into metrics.json by rule metrics)."""
    root = f"data/{dataset}/metrics"
    names = ["points"] + (["points_truth"] if is_preset(dataset) else [])
    names += ["localization"] if has_queries(dataset) else []
    return [f"{root}/{n}.json" for n in names]


def query_inputs(wildcards):
    """The query set's files: poses.csv only where it exists (a user's may lack the truth)."""
    root = f"data/{wildcards.dataset}/queries"
    inputs = {
        "images": f"{root}/images",
        "query_camera": f"{root}/camera.yaml",
        "query_features": f"{root}/features.parquet",
    }
    if is_preset(wildcards.dataset) or Path(f"{root}/poses.csv").exists():
        inputs["query_poses"] = f"{root}/poses.csv"
    return inputs


def localize_inputs(wildcards):
    root = f"data/{wildcards.dataset}"
    return {
        **query_inputs(wildcards),
        "members": f"{root}/localization/members.parquet",
        "points": f"{root}/points.parquet",
        "fitted": f"{root}/poses/ours.parquet",
        "poses": f"{root}/poses.csv",
    }


def localize_report_inputs(dataset):
    """Inputs of report_html from this stage: the per-query tables and the query truth."""
    if not has_queries(dataset):
        return {}
    inputs = {"localization": localization_outputs(dataset)}
    poses = f"data/{dataset}/queries/poses.csv"
    if is_preset(dataset) or Path(poses).exists():
        inputs["query_poses"] = poses
    return inputs


# Stage "tracking" (rules/tracking.smk): its parameters, outputs and inputs.

TRK = config["tracking"]


def dataset_tracking(wildcards):
    """The tracking section with only this dataset's trajectories: adding another preset's
    trajectories must not rerun this dataset's jobs."""
    own = TRK["trajectories"].get(wildcards.dataset)
    return {**TRK, "trajectories": {wildcards.dataset: own} if own is not None else {}}


def tracker_tracking(wildcards):
    """The tracking section of the trackers that match each frame once (the tracking_database
    jobs): without region switching's settings, so tuning those reruns only the switching jobs."""
    return {k: v for k, v in dataset_tracking(wildcards).items() if k != "switching"}


TRAJECTORY_SHAPE = ("seed", "floor", "path", "odometry")  # the tracking keys a rendered trajectory depends on


def trajectory_tracking(wildcards):
    """What shapes a rendered trajectory (its path, odometry and images): tuning a tracker must not
    re-render the trajectories."""
    return {
        **{k: TRK[k] for k in TRAJECTORY_SHAPE},
        "trajectories": dataset_tracking(wildcards)["trajectories"],
    }


TRAJECTORY_NAME = r"[A-Za-z0-9-]+"  # the wildcard `trajectory` of rules/tracking.smk
TRACKERS = ["mcl", "ekf-active", "ekf-all", "single"]
TRACK_CAMERAS = ["rig", "forward"]


def trajectories(dataset):
    """Trajectory names: a preset's from the config, a user's dataset's folders that hold frames.csv."""
    if is_preset(dataset):
        return list(TRK["trajectories"].get(dataset, {}).get("frames", {}))
    root = Path(f"data/{dataset}/trajectories")
    names = sorted(p.name for p in root.iterdir() if (p / "frames.csv").is_file()) if root.is_dir() else []
    for name in names:
        if not re.fullmatch(TRAJECTORY_NAME, name):
            fixed = re.sub(r"[^A-Za-z0-9-]", "-", name)
            raise InputError(
                root / name,
                "a trajectory folder's name may hold only letters, digits and '-' (its tables are "
                f"named <method>_<trajectory>): rename it, e.g. to {fixed}",
            )
    return names


def tracking_outputs(dataset):
    """Every per-frame table of the tracking stage."""
    root = f"data/{dataset}/tracking"
    out = []
    for t in trajectories(dataset):
        out.append(f"{root}/odometry_{t}.parquet")
        for d in TRK["databases"]:
            regional = d != "full" and region_setting(d) == d  # region switching needs regions
            out += [
                f"{root}/{m}-{c}-{d}_{t}.parquet"
                for m in TRACKERS + (["mcl-switch"] if regional else [])
                for c in TRACK_CAMERAS
            ]
    return out


def tracking_seconds(dataset):
    """The timing sidecars of those tables (per-frame seconds: no part of the Parquet bytes)."""
    return [t.replace(".parquet", ".seconds.json") for t in tracking_outputs(dataset)]


def tracking_metric_fragments(dataset):
    return [f"data/{dataset}/metrics/tracking.json"] if trajectories(dataset) else []


def trajectory_files(wildcards):
    root = f"data/{wildcards.dataset}/trajectories/{wildcards.trajectory}"
    return {
        "frames": f"{root}/frames.csv",
        "image_list": f"{root}/images.csv",
        "rig": f"{root}/rig.yaml",
        "camera": f"{root}/camera.yaml",
        "images": f"{root}/images",
    }


def tracking_database_inputs(wildcards):
    """A tracking job's inputs: the trajectory, its features and what builds the named database
    (landmarkdb.tracking.databases: a region setting's or a same-size baseline's regions table).
    The fitted poses are ours (poses/ours.parquet, only the cameras' height is read), so tracking
    does not wait for the COLMAP cross-check, and no landmarks table: no tracker uses model views."""
    root = f"data/{wildcards.dataset}"
    inputs = {
        **trajectory_files(wildcards),
        "features": f"{root}/tracking/features/{wildcards.trajectory}.parquet",
        "members": f"{root}/localization/members.parquet",
        "points": f"{root}/points.parquet",
        "fitted": f"{root}/poses/ours.parquet",
        "poses": f"{root}/poses.csv",
    }
    setting = region_setting(wildcards.database)
    if setting is not None:
        inputs["regions"] = f"{root}/regions/{setting}.parquet"
    return inputs
