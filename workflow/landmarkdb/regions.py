"""Region decomposition of an image dataset: its filtered visibility as a World, and back.

The features of the world are the retained (filtered) classes; column c of the visibility matrix
is ``classes[c]``. Decompositions are reported in long form, one row per (region, pose), each row
carrying the region's k landmark classes.

View-level settings decompose the database images instead of the poses: the nodes are the views
(pose x heading) and the graph is the Cartesian product of the pose graph and each pose's
heading cycle (:func:`view_adjacency`), so that every view of a region sees the region's k
features, as a single query image must.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import scipy.sparse as sp

from .capture_scale import ScaledCounts, dataset_counts
from .dataset import line_numbers, pose_rows
from .decomposition import check_decomposition, coverage, decompose, largest_hole, shrink_visibility
from .decomposition.incidence import canonical_visibility
from .decomposition.colgen import ColgenParams
from .errors import InputError
from .logs import log
from .pose_graph import PositionGraph, pose_adjacency
from .world import Decomposition, World

REGIONS_SCHEMA = pa.schema([
    ("region", pa.int32()),
    ("pose", pa.int32()),
    ("features", pa.list_(pa.int32())),  # the region's k landmark classes
])

# regions/<setting>_views.parquet: one row per (region, view); rows by region, pose, heading
VIEW_REGIONS_SCHEMA = pa.schema([
    ("region", pa.int32()),
    ("pose", pa.int32()),
    ("image", pa.string()),
    ("features", pa.list_(pa.int32())),  # the region's k landmark classes
])
HEADING_DECIMALS = 6  # nominal headings (yaw_deg) are matched after rounding to 1e-6 degrees


def visibility_world(adjacency: sp.csr_array, positions: np.ndarray, pose_index: np.ndarray,
                     class_id: np.ndarray) -> tuple[World, np.ndarray]:
    """(World over all poses of the pose graph ``adjacency``, class id of each feature column)."""
    classes, column = np.unique(np.asarray(class_id), return_inverse=True)
    n = adjacency.shape[0]
    vis = sp.csr_array((np.ones(len(column), bool), (np.asarray(pose_index), column)),
                       shape=(n, len(classes)), dtype=bool)
    return World(adjacency, vis, positions), classes


def regions_table(dec: Decomposition, pose_ids: np.ndarray, classes: np.ndarray) -> pa.Table:
    """Long-form table of a decomposition in dataset ids (pose ids and class ids)."""
    region = np.repeat(np.arange(len(dec.regions)), [len(r) for r in dec.regions])
    poses = np.concatenate(dec.regions) if dec.regions else np.zeros(0, np.int64)
    feats = [classes[f].astype(np.int32).tolist() for f in dec.features]
    return pa.table({
        "region": pa.array(region.astype(np.int32)),
        "pose": pa.array(pose_ids[poses].astype(np.int32)),
        "features": pa.array([feats[r] for r in region], pa.list_(pa.int32())),
    }, schema=REGIONS_SCHEMA)


def regions_summary(world: World, dec: Decomposition, algorithm: str, k: int, eps: int, delta: int,
                    holes: str = "bounded", nodes: str = "poses") -> dict:
    """The decomposition's entry of metrics.json (``holes``: the hole mode; "holes" counts the
    listed holes, "largest_hole" the nodes of the largest connected uncovered patch; ``nodes``:
    what the world's nodes are, "poses" or "views", which the counts then are)."""
    sizes = [len(r) for r in dec.regions]
    used = np.unique(np.concatenate(dec.features)) if dec.features else np.zeros(0)
    return {
        "algorithm": algorithm, "k": k, "eps": eps, "delta": delta, "nodes": nodes,
        "regions": len(dec.regions),
        "coverage": coverage(world, dec, k, eps),
        "mean_region_poses": float(np.mean(sizes)) if sizes else None,
        "features_used": int(len(used)),
        "holes": len(dec.holes),
        "hole_mode": holes,
        "largest_hole": largest_hole(world, dec, k, eps),
    }


def shared_features(world: World, eps: int) -> np.ndarray:
    """Per pose: how many features every pose of its eps-neighbourhood sees (the largest k for
    which the pose is k-coverable)."""
    return np.diff(canonical_visibility(shrink_visibility(world, eps)).indptr)


def no_region_message(world: World, n_classes: int, k: int, eps: int, section: str = "regions",
                      nodes: str = "pose") -> str:
    """One line for a setting with no region: why, and which setting would change that and to what
    (``section``: the config section of k and eps; ``nodes``: what the world's nodes are)."""
    if n_classes == 0:
        return "no region can be formed: the filter kept no class (filter.log names the setting to change)"
    ball = f" over its whole {eps}-neighbourhood" if eps else ""
    most = int(shared_features(world, eps).max(initial=0))
    if most >= k:
        return (f"no region was needed: every patch of {nodes}s seeing {k} filtered features{ball} is a "
                f"hole of at most delta {nodes}s: lower regions.delta")
    fixes = [f"{section}.k to {most}" if most > 0 else None]
    fixes += [f"{section}.eps to {e}" for e in range(eps - 1, -1, -1)
              if int(shared_features(world, e).max(initial=0)) >= k][:1]
    fixes = [f for f in fixes if f]
    change = (" or ".join(fixes) if fixes else
              "filter.min_poses lower (more classes), or a capture whose views overlap more")
    return (f"no region can be formed: no {nodes} sees {k} of the {n_classes} filtered features{ball} "
            f"(at most {most}): set {change}")


@dataclass(frozen=True)
class RegionParams:
    """What a setting's decomposition reads besides its algorithm, k and eps (config.yaml
    ``regions`` and the pose graph)."""

    delta: int
    holes: str
    seed: int
    phi: float
    connectivity: int
    graph: PositionGraph | None  # a dataset without a grid: the position graph
    improve: ColgenParams | None  # our algorithm's improvement phase (config.yaml decomposition.improve)


def rule_params(p, poses: dict[str, np.ndarray]) -> tuple[RegionParams, ScaledCounts | None]:
    """(RegionParams, scaled counts or None) of a decompose rule's params ``p`` on a dataset
    (``poses`` as ``dataset.unique_poses`` gives them): regions.delta scaled to a capture without a
    grid (``capture_scale``), stated in the job's log."""
    graph = PositionGraph(**p.graph) if p.graph else None
    counts = dataset_counts(poses, graph, p.counts)
    if counts is not None:
        log.info("%s", counts.why())
    delta = p.delta if counts is None else counts.delta
    return (RegionParams(delta, p.holes, p.seed, p.phi, p.connectivity, graph, ColgenParams.from_config(p.improve)),
            counts)


def dataset_world(poses: dict[str, np.ndarray], pose_index: np.ndarray, class_id: np.ndarray,
                  connectivity: int, graph: PositionGraph | None = None) -> tuple[World, np.ndarray]:
    """:func:`visibility_world` of a dataset: ``poses`` as ``dataset.unique_poses`` gives them
    (their graph: the grid of ``connectivity``, or the position graph ``graph``),
    ``pose_index``/``class_id`` the visibility rows."""
    xy = np.c_[poses["x"], poses["y"]]
    adjacency = pose_adjacency(poses["grid_i"], poses["grid_j"], xy, connectivity, graph)
    return visibility_world(adjacency, xy, pose_index, class_id)


def checked_decomposition(world: World, algorithm: str, k: int, eps: int, params: RegionParams,
                          what: str) -> Decomposition:
    """One setting's decomposition of ``world``, checked; an invalid one is a RuntimeError."""
    dec = decompose(world, algorithm, k, eps, params.delta, np.random.default_rng(params.seed), params.phi,
                    params.holes, params.improve)
    problems = check_decomposition(world, dec, k, eps, params.delta, params.holes)
    if problems:
        raise RuntimeError(f"{algorithm} produced an invalid {what}: {problems[:3]}")
    return dec


def decompose_dataset(poses: dict[str, np.ndarray], pose_index: np.ndarray, class_id: np.ndarray,
                      algorithm: str, k: int, eps: int, params: RegionParams
                      ) -> tuple[World, np.ndarray, Decomposition]:
    """The decomposition of one setting of a dataset's filtered visibility: ``poses`` as
    ``dataset.unique_poses`` gives them, ``pose_index``/``class_id`` the visibility rows. Returns
    the world, the class id of each of its feature columns and the checked decomposition; an
    invalid one is a RuntimeError."""
    world, classes = dataset_world(poses, pose_index, class_id, params.connectivity, params.graph)
    return world, classes, checked_decomposition(world, algorithm, k, eps, params, "decomposition")


# --- View-level regions: the nodes are the database images ---------------------------------------

@dataclass(frozen=True)
class Views:
    """The views (database images) of a dataset as nodes, sorted by pose and heading.

    image:   image file name of each view.
    pose:    row of the view's pose in ``dataset.unique_poses`` (sorted pose ids).
    heading: nominal heading in degrees, in [0, 360), rounded to ``HEADING_DECIMALS``.
    """

    image: np.ndarray
    pose: np.ndarray
    heading: np.ndarray

    def __len__(self) -> int:
        return len(self.image)


def heading_keys(yaw_deg: np.ndarray) -> np.ndarray:
    """Nominal headings as comparable keys: degrees in [0, 360), rounded to ``HEADING_DECIMALS``
    (so that -90, 270 and 270.0000001 are one heading)."""
    h = np.round(np.mod(np.asarray(yaw_deg, np.float64), 360.0), HEADING_DECIMALS)
    return np.mod(h, 360.0) + 0.0  # 359.9999999 rounds to 360; + 0.0 turns -0.0 into 0.0


def dataset_views(poses: pa.Table, pose_ids: np.ndarray, source: str) -> Views:
    """The views of a poses.csv table (``dataset.read_poses``; ``pose_ids``: its sorted unique
    pose ids). Two images of one pose at one heading are an InputError naming ``source``'s lines."""
    image = np.asarray(poses.column("image").to_pylist(), dtype=object)
    pose = np.searchsorted(pose_ids, np.asarray(poses.column("pose")))
    heading = heading_keys(np.asarray(poses.column("yaw_deg")))
    order = np.lexsort((heading, pose))
    same = (np.diff(pose[order]) == 0) & (np.diff(heading[order]) == 0)
    if same.any():
        a, b = order[np.flatnonzero(same)[0]], order[np.flatnonzero(same)[0] + 1]
        lines = line_numbers(poses)
        raise InputError(source, f"line {lines[b]}: pose {int(pose_ids[pose[b]])} has a second image at "
                                 f"yaw_deg {heading[b]:g} (first on line {lines[a]}): a view-level "
                                 "decomposition needs one image per pose and heading")
    return Views(image[order], pose[order], heading[order])


def view_rows(views: Views, images: np.ndarray, source: str) -> np.ndarray:
    """Row indices into ``views`` of the image names ``images`` read from ``source``."""
    order = np.argsort(views.image)
    names = views.image[order].astype(str)
    images = np.asarray(images, dtype=object).astype(str)
    at = np.searchsorted(names, images)
    if len(images) and (at.max() >= len(names) or (names[np.minimum(at, len(names) - 1)] != images).any()):
        raise InputError(source, "column 'image' holds images that are not in poses.csv")
    return order[at]


def visible_views(views: Views, member_view: np.ndarray, member_class: np.ndarray,
                  kept_pose: np.ndarray, kept_class: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(view row, class id) of every view that sees a class the filter kept at the view's pose:
    class members (``member_view``, ``member_class``: classes.parquet rows with a class) that
    agree with a filtered visibility row (``kept_pose``: pose row, ``kept_class``). A view sees a
    class where one of its keypoints is a member; the filter's pose-level choice (largest
    component, trimming) applies to the views of each pose alike."""
    member_view, member_class = np.asarray(member_view, np.int64), np.asarray(member_class, np.int64)
    span = int(max(member_class.max(initial=-1), np.max(kept_class, initial=-1))) + 1
    kept = np.asarray(kept_pose, np.int64) * span + np.asarray(kept_class, np.int64)
    keep = np.isin(views.pose[member_view] * span + member_class, kept)
    pairs = np.unique(np.c_[member_view[keep], member_class[keep]], axis=0)
    return pairs[:, 0], pairs[:, 1]


def view_visibility(poses: pa.Table, pose_ids: np.ndarray, members: pa.Table, kept: pa.Table,
                    sources: dict[str, str]) -> tuple[Views, np.ndarray, np.ndarray]:
    """(views, view rows, class ids) of a dataset's visible (view, class) pairs: ``poses`` is
    poses.csv (``dataset.read_poses``), ``members`` classes.parquet (image, class; null class:
    not a member), ``kept`` visibility_filtered.parquet (pose, class); ``sources`` names their
    files (keys poses, classes, visibility) for the messages."""
    views = dataset_views(poses, pose_ids, sources["poses"])
    members = members.filter(pc.is_valid(members.column("class")))
    member_view = view_rows(views, members.column("image").to_numpy(zero_copy_only=False), sources["classes"])
    kept_pose = pose_rows(pose_ids, kept.column("pose"), sources["visibility"])
    view_index, class_id = visible_views(views, member_view, np.asarray(members.column("class")), kept_pose,
                                         np.asarray(kept.column("class")))
    return views, view_index, class_id


def view_adjacency(pose_graph: sp.csr_array, view_pose: np.ndarray, view_heading: np.ndarray) -> sp.csr_array:
    """The view graph: the Cartesian product of the pose graph and each pose's heading cycle.

    Two views are joined when their poses are neighbours in ``pose_graph`` and their headings are
    equal (a translation at a fixed heading), or when they are at one pose and adjacent in its
    headings sorted by yaw, cyclically (a turn in place). These are the robot's one-step moves
    between database views, so eps hops in this graph are a view's eps-neighbourhood. A pose
    without some heading has no view there: its neighbours' views at that heading miss that edge.
    Two neighbouring poses of one view each are joined whatever their headings: a capture of one
    image per pose (a car's frames, hand-held photographs) has no shared nominal heading, and its
    view graph is its pose graph.
    """
    view_pose, view_heading = np.asarray(view_pose, np.int64), np.asarray(view_heading, np.float64)
    n = len(view_pose)
    headings, code = np.unique(view_heading, return_inverse=True)
    lut = np.full((pose_graph.shape[0], len(headings)), -1, np.int64)  # (pose, heading) -> view
    lut[view_pose, code] = np.arange(n)
    edges = sp.triu(pose_graph, k=1, format="coo")
    a, b = lut[edges.row], lut[edges.col]
    moved = (a >= 0) & (b >= 0)
    views_at = np.bincount(view_pose, minlength=pose_graph.shape[0])
    single = (views_at[edges.row] == 1) & (views_at[edges.col] == 1) & ~moved.any(axis=1)
    at = np.full(pose_graph.shape[0], -1, np.int64)
    at[view_pose] = np.arange(n)  # the view of a pose of one view
    a, b = np.r_[a[moved], at[edges.row[single]]], np.r_[b[moved], at[edges.col[single]]]
    order = np.lexsort((view_heading, view_pose))  # each pose's views in yaw order
    _, start, count = np.unique(view_pose[order], return_index=True, return_counts=True)
    first, size = np.repeat(start, count), np.repeat(count, count)
    turned = order[first + (np.arange(n) - first + 1) % size]
    turns = size > 1
    rows = np.concatenate([a, order[turns]])
    cols = np.concatenate([b, turned[turns]])
    adj = sp.csr_array((np.ones(2 * len(rows), bool), (np.r_[rows, cols], np.r_[cols, rows])),
                       shape=(n, n), dtype=bool)
    adj.sum_duplicates()  # a pose of two headings turns both ways along one edge
    return adj


def view_world(pose_graph: sp.csr_array, positions: np.ndarray, views: Views, view_index: np.ndarray,
               class_id: np.ndarray) -> tuple[World, np.ndarray]:
    """(World over the views of the view graph, class id of each feature column); the visibility
    rows are (``view_index``, ``class_id``), e.g. from :func:`visible_views`, and each view's
    position is its pose's."""
    adjacency = view_adjacency(pose_graph, views.pose, views.heading)
    classes, column = np.unique(np.asarray(class_id), return_inverse=True)
    vis = sp.csr_array((np.ones(len(column), bool), (np.asarray(view_index), column)),
                       shape=(len(views), len(classes)), dtype=bool)
    return World(adjacency, vis, np.asarray(positions)[views.pose]), classes


def decompose_views_dataset(poses: dict[str, np.ndarray], views: Views, view_index: np.ndarray,
                            class_id: np.ndarray, algorithm: str, k: int, eps: int, params: RegionParams
                            ) -> tuple[World, np.ndarray, Decomposition]:
    """:func:`decompose_dataset` with views as nodes: ``poses`` as ``dataset.unique_poses`` gives
    them (their pose graph as for the pose-level settings), ``views`` (:func:`dataset_views`) and
    the visible (view, class) rows. delta, holes, seed and phi are the pose settings'; delta then
    counts views."""
    xy = np.c_[poses["x"], poses["y"]]
    pose_graph = pose_adjacency(poses["grid_i"], poses["grid_j"], xy, params.connectivity, params.graph)
    world, classes = view_world(pose_graph, xy, views, view_index, class_id)
    return world, classes, checked_decomposition(world, algorithm, k, eps, params, "view decomposition")


def view_regions_table(dec: Decomposition, views: Views, pose_ids: np.ndarray, classes: np.ndarray) -> pa.Table:
    """Long-form table (VIEW_REGIONS_SCHEMA) of a view decomposition in dataset ids: one row per
    (region, view), by region, then pose, then heading (the views' order)."""
    region = np.repeat(np.arange(len(dec.regions)), [len(r) for r in dec.regions])
    nodes = np.concatenate(dec.regions) if dec.regions else np.zeros(0, np.int64)
    feats = [classes[f].astype(np.int32).tolist() for f in dec.features]
    return pa.table({
        "region": pa.array(region.astype(np.int32)),
        "pose": pa.array(pose_ids[views.pose[nodes]].astype(np.int32)),
        "image": pa.array(views.image[nodes].tolist(), pa.string()),
        "features": pa.array([feats[r] for r in region], pa.list_(pa.int32())),
    }, schema=VIEW_REGIONS_SCHEMA)
