"""What the report is built from (already read by the script) and the small tables derived from it."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import scipy.sparse as sp

from ..dataset import unique_poses
from ..pose_graph import PositionGraph, pose_adjacency
from .maps import PoseGrid

_SETTING = re.compile(r"^(?P<algorithm>.+)_k(?P<k>\d+)_e(?P<eps>\d+)(?P<views>_views)?$")
VIEWS_SUFFIX = "_views"  # a view-level setting's name: its nodes are the database images
_JOB_NUMBER = re.compile(r"[_/]\d+$")  # chunk_3, match_0, rect-type1/0
STAGE_ORDER = ("render", "features", "classes", "poses", "filter", "regions", "landmarks",
               "worlds", "decompose", "optimum")  # the last three: the simulator's
_PER_SETTING = {"regions": "decompose", "landmarks": "database"}  # stage -> its one job per setting


@dataclass(frozen=True)
class ReportData:
    """The stage outputs of one dataset.

    metrics:   reports/<d>/metrics.json (the merged fragments).
    poses:     poses.csv as read by :func:`landmarkdb.dataset.read_poses`.
    features:  features.parquet, at least its ``image`` column (one row per keypoint).
    fitted:    poses.parquet (every method; "truth" only for rendered presets).
    filter_stats, visibility, visibility_filtered: the filter stage's input and outputs.
    regions:   setting name (``<algorithm>_k<k>_e<eps>``) -> regions/<setting>.parquet.
    benchmarks: benchmark file relative to data/<d>/benchmarks/ -> its ``s`` (wall seconds).
    queries:   the query set's truth per query (x, y, yaw_deg, protocol; localize stage).
    localization: per-query table name (localization/<name>.parquet) -> table.
    tracking:  per-frame table name (tracking/<method>_<trajectory>.parquet) -> table.
    Any table may be None (a stage not run); its section then says so.
    """

    dataset: str
    metrics: dict
    poses: pa.Table
    features: pa.Table | None = None
    fitted: pa.Table | None = None
    filter_stats: pa.Table | None = None
    visibility: pa.Table | None = None
    visibility_filtered: pa.Table | None = None
    regions: Mapping[str, pa.Table] = field(default_factory=dict)
    benchmarks: Mapping[str, float] = field(default_factory=dict)
    connectivity: int = 4
    graph: dict | None = None  # position graph settings (pose_graph.PositionGraph); None: the grid
    queries: pa.Table | None = None
    localization: Mapping[str, pa.Table] = field(default_factory=dict)
    tracking: Mapping[str, pa.Table] = field(default_factory=dict)

    def grid(self) -> PoseGrid:
        """The poses on their grid, or (without grid indices) as single cells of a fine raster of
        their positions, so that the maps become scatter plots of the capture."""
        u = unique_poses(self.poses)
        if u["grid_i"] is None:
            return PoseGrid.from_positions(u["pose"], np.c_[u["x"], u["y"]])
        return PoseGrid.from_arrays(u["pose"], u["grid_i"], u["grid_j"])

    def adjacency(self) -> sp.csr_array:
        """The pose graph the regions stage used (rows in pose id order)."""
        u = unique_poses(self.poses)
        return pose_adjacency(u["grid_i"], u["grid_j"], np.c_[u["x"], u["y"]], self.connectivity,
                              PositionGraph(**self.graph) if self.graph else None)

    def has_truth(self) -> bool:
        """Ground truth exists: a rendered preset (poses.parquet holds the "truth" method)."""
        if self.fitted is not None and "truth" in set(self.fitted.column("method").to_pylist()):
            return True
        return any(isinstance(v, dict) and v.get("reference") == "truth"
                   for v in self.metrics.get("poses", {}).values())


def keypoints_per_image(poses: pa.Table, features: pa.Table) -> np.ndarray:
    """Keypoints of every image of poses.csv, in its order (0 for an image without any)."""
    counts = pc.value_counts(features.column("image"))
    found = dict(zip(counts.field("values").to_pylist(), counts.field("counts").to_pylist()))
    return np.array([found.get(name, 0) for name in poses.column("image").to_pylist()], dtype=np.int64)


def parse_setting(name: str) -> tuple[str, int, int]:
    """(algorithm, k, eps) of a setting name such as ``B.2_k4_e1`` (or view-level ``B.2_k4_e1_views``)."""
    m = _SETTING.match(name)
    if not m:
        raise ValueError(f"not a region setting name (<algorithm>_k<k>_e<eps>[_views]): {name!r}")
    return m["algorithm"], int(m["k"]), int(m["eps"])


def is_view_setting(name: str) -> bool:
    """A view-level setting (regions.views): its regions are sets of database images."""
    return name.endswith(VIEWS_SUFFIX)


def region_poses(table: pa.Table) -> list[np.ndarray]:
    """The pose ids of each region of a regions/<setting>.parquet table, by region number."""
    if table.num_rows == 0:
        return []
    region = np.asarray(table.column("region"))
    pose = np.asarray(table.column("pose"))
    order = np.lexsort((pose, region))
    region, pose = region[order], pose[order]
    _, starts = np.unique(region, return_index=True)
    return np.split(pose, starts[1:])


@dataclass(frozen=True)
class TimeGroup:
    """The benchmarked jobs of one rule: e.g. stage "features", job "chunk", 8 jobs."""

    stage: str
    job: str
    jobs: int
    total_s: float
    max_s: float


def stage_times(benchmarks: Mapping[str, float]) -> list[TimeGroup]:
    """Group benchmark files by stage (their first folder, or the file for top-level ones) and job
    (the rest of the path without a trailing job or chunk number), in pipeline order."""
    groups: dict[tuple[str, str], list[float]] = {}
    for path, seconds in benchmarks.items():
        parts = path.removesuffix(".tsv").split("/")
        stage = parts[0]
        job = _JOB_NUMBER.sub("", "/".join(parts[1:])) if len(parts) > 1 else parts[0]
        if stage in _PER_SETTING:  # one file per setting; the settings are listed with the regions
            job = _PER_SETTING[stage] + (" views" if stage == "regions" and is_view_setting(job) else "")
        groups.setdefault((stage, job), []).append(float(seconds))
    rank = {s: n for n, s in enumerate(STAGE_ORDER)}
    keys = sorted(groups, key=lambda k: (rank.get(k[0], len(rank)), k[0], k[1]))
    return [TimeGroup(s, j, len(groups[s, j]), float(sum(groups[s, j])), float(max(groups[s, j])))
            for s, j in keys]
