"""Retaining only good features (thesis §6.2.2 and §8.3.2; SPEC §3.9).

A class whose visibility area is small, fragmented or ragged passes those defects on to every
region built from it. Per class c with area A_c (poses on the floor grid):

1. drop c if |A_c| < min_poses;
2. keep only the largest connected component K of A_c (``component_connectivity``, SPEC U1);
3. drop c unless K contains a complete ``block`` x ``block`` square of grid poses (SPEC R20);
4. convexity trimming (SPEC R21): remove every pose of K that has no 8-neighbour q with at least
   ``trim_min_neighbours`` of q's own 8 neighbours in K, counted against the untrimmed K in one
   pass. ``trim_include_self`` lets p itself serve as q (SPEC's alternative reading, our default):
   read literally, the rule removes the centre of a lone 3 x 3 block, whose neighbours have at most
   5 of 8 neighbours inside, and so punches holes into the convex shapes it is meant to produce;
5. drop c if nothing is left.

All classes are processed at once as a stack of boolean grid images with scipy.ndimage, whose
structuring elements never connect two classes. Datasets without a grid (a pose graph built from
positions) take the graph-native rules at the end of this module, which reduce to these on a grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import scipy.sparse as sp
from scipy import ndimage
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError

from .pose_graph import PositionGraph, pose_adjacency
from .thesis import LAB_FILTERING

# filter_stats.parquet: per class its visibility area's size, components and holes before and
# after filtering, whether it is kept, and else why not
_COUNTS = ("area_before", "components_before", "holes_before", "area_after", "components_after",
           "holes_after")
FILTER_STATS_SCHEMA = pa.schema([("class", pa.int32()), *[(c, pa.int32()) for c in _COUNTS],
                                 ("kept", pa.bool_()), ("reason", pa.string())])

_EIGHT = np.ones((3, 3), bool)
_FOUR = ndimage.generate_binary_structure(2, 1)


@dataclass(frozen=True)
class FilterParams:
    min_poses: int = 16
    component_connectivity: int = 8
    block: int = 3
    trim_min_neighbours: int = 7
    trim_include_self: bool = True


def _planar(structure2d: np.ndarray) -> np.ndarray:
    """A 3-D structuring element acting only within each class's grid image (axis 0 = class)."""
    out = np.zeros((3, *structure2d.shape), bool)
    out[1] = structure2d
    return out


def area_grids(grid_i: np.ndarray, grid_j: np.ndarray, pose_index: np.ndarray, class_index: np.ndarray,
               n_classes: int) -> np.ndarray:
    """(n_classes, ni, nj) boolean images of the visibility areas, from long-form (pose, class)."""
    gi, gj = np.asarray(grid_i) - np.min(grid_i), np.asarray(grid_j) - np.min(grid_j)
    grids = np.zeros((n_classes, gi.max() + 1, gj.max() + 1), bool)
    grids[class_index, gi[pose_index], gj[pose_index]] = True
    return grids


def component_stats(grids: np.ndarray, connectivity: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per class: area (poses), number of connected components, number of holes.

    A hole is a connected set of non-visible grid cells (4-connected, the dual of 8) that does
    not reach the border of the grid.
    """
    area = grids.sum(axis=(1, 2))
    structure = _planar(_EIGHT if connectivity == 8 else _FOUR)
    labels, _ = ndimage.label(grids, structure=structure)
    comps = np.array([len(np.unique(lab[lab > 0])) for lab in labels])
    padded = np.pad(~grids, ((0, 0), (1, 1), (1, 1)), constant_values=True)
    bg, _ = ndimage.label(padded, structure=_planar(_FOUR if connectivity == 8 else _EIGHT))
    holes = np.array([len(np.unique(b[b > 0])) - 1 for b in bg])  # minus the outside
    return area, comps, holes


def largest_grid_component(grids: np.ndarray, connectivity: int) -> np.ndarray:
    """Each class's largest connected component (ties: the one met first in row-major order)."""
    labels, n = ndimage.label(grids, structure=_planar(_EIGHT if connectivity == 8 else _FOUR))
    if n == 0:
        return np.zeros_like(grids)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    sizes[0] = 0
    flat = labels.reshape(len(grids), -1)
    best = np.zeros(len(grids), np.int64)
    for c in range(len(grids)):
        ids = np.unique(flat[c][flat[c] > 0])
        if len(ids):
            best[c] = ids[np.argmax(sizes[ids])]  # argmax keeps the first (lowest label) on ties
    return (labels == best[:, None, None]) & (best[:, None, None] > 0)


def has_block(grids: np.ndarray, block: int) -> np.ndarray:
    """Whether each class's image contains a complete block x block square."""
    square = np.zeros((1, block, block), bool)
    square[0] = True
    return ndimage.binary_erosion(grids, structure=square, border_value=0).any(axis=(1, 2))


def convexity_trim(grids: np.ndarray, min_neighbours: int, include_self: bool) -> np.ndarray:
    """Remove poses with no (8-)neighbour q having >= min_neighbours of its 8 neighbours inside."""
    ring = _EIGHT.copy()
    ring[1, 1] = False
    kernel = np.zeros((1, 3, 3), np.int32)
    kernel[0] = ring
    count = ndimage.convolve(grids.astype(np.int32), kernel, mode="constant", cval=0)
    good = count >= min_neighbours
    reach = _EIGHT if include_self else ring
    near_good = ndimage.binary_dilation(good, structure=_planar(reach))
    return grids & near_good


def filter_areas(grids: np.ndarray, params: FilterParams) -> tuple[np.ndarray, np.ndarray]:
    """Filtered area images and the reason each class was dropped ('' when kept)."""
    reason = np.full(len(grids), "", dtype=object)
    small = grids.sum(axis=(1, 2)) < params.min_poses
    reason[small] = "fewer_poses"
    comp = largest_grid_component(grids & ~small[:, None, None], params.component_connectivity)
    no_block = ~small & ~has_block(comp, params.block)
    reason[no_block] = "no_block"
    comp[no_block] = False
    trimmed = convexity_trim(comp, params.trim_min_neighbours, params.trim_include_self)
    empty = (reason == "") & ~trimmed.any(axis=(1, 2))
    reason[empty] = "trimmed_away"
    return trimmed, reason


def filter_visibility(grid_i: np.ndarray, grid_j: np.ndarray, pose_index: np.ndarray,
                      class_id: np.ndarray, params: FilterParams) -> dict[str, np.ndarray]:
    """Filter long-form visibility (pose_index into the grid arrays, class id per row).

    Returns the kept rows as ``pose_index``/``class`` arrays and per-class statistics before and
    after (area, components, holes) with the drop reason.
    """
    classes, class_index = np.unique(np.asarray(class_id), return_inverse=True)
    grids = area_grids(grid_i, grid_j, pose_index, class_index, len(classes))
    before = component_stats(grids, params.component_connectivity)
    kept, reason = filter_areas(grids, params)
    after = component_stats(kept, params.component_connectivity)
    gi, gj = np.asarray(grid_i) - np.min(grid_i), np.asarray(grid_j) - np.min(grid_j)
    cell_pose = np.full(grids.shape[1:], -1, np.int64)
    cell_pose[gi, gj] = np.arange(len(gi))
    c, i, j = np.nonzero(kept)
    order = np.lexsort((classes[c], cell_pose[i, j]))  # by pose, then class
    return {
        "pose_index": cell_pose[i, j][order],
        "class": classes[c][order],
        "stats_class": classes,
        "area_before": before[0], "components_before": before[1], "holes_before": before[2],
        "area_after": after[0], "components_after": after[1], "holes_after": after[2],
        "reason": reason.astype(str),
    }


# --- The same rules on a general pose graph (captures without grid indices) ----------
# A class's area K is a set of graph vertices. Step 2 takes the largest connected component of the
# subgraph K induces (ties: the component holding the lowest pose index). Step 3's block becomes a
# pose v of K whose closed ``block // 2``-hop ball lies inside K and holds >= ``block_poses`` poses
# (on the 8-connected grid with block_poses = block^2 that is exactly a block x block square centred
# at v). Step 4 keeps a pose p of K if p (with trim_include_self) or a neighbour q has at least
# ``trim_counts[q]`` of its graph neighbours in K (on the 8-grid with 7 everywhere: the grid rule).
# Defaults for a position graph: block_poses = 1 + the median degree (a pose with a typical number
# of neighbours, all of them seeing the class: three consecutive poses on a chain; 1 for block 1) and trim_counts =
# ceil(trim_min_neighbours / 8 x degree) (the grid's fraction 7 of 8 of each pose's own neighbours).


def block_poses(adjacency: sp.csr_array, block: int) -> int:
    """Poses of a position graph's block: a typical pose and its neighbours (comment above)."""
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    return 1 + int(np.median(degree)) if len(degree) and block > 1 else 1


def graph_defaults(adjacency: sp.csr_array, params: FilterParams) -> tuple[int, np.ndarray]:
    """(block_poses, trim_counts) of a position graph (see the comment above)."""
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    return (block_poses(adjacency, params.block),
            np.ceil(params.trim_min_neighbours / 8 * degree - 1e-9).astype(np.int64))


def _label_areas(areas: np.ndarray, adjacency: sp.csr_array) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Connected components of every class's area at once: one graph whose vertices are the
    (class, pose) cells of the areas, joined where their poses are adjacent (never across
    classes). Returns (class, pose, label) per cell, cells in (class, pose) order, and the count;
    labels are numbered in order of their first cell, so within a class by their lowest pose."""
    cls, pose = np.nonzero(areas)
    n = len(cls)
    if n == 0:
        return cls, pose, np.zeros(0, np.int64), 0
    cell = np.full(areas.shape, -1, np.int64)
    cell[cls, pose] = np.arange(n)
    a = sp.csr_array(adjacency)
    degree = np.diff(a.indptr)[pose]
    rows = np.repeat(np.arange(n), degree)
    starts = a.indptr[pose]
    offsets = np.arange(len(rows)) - np.repeat(np.cumsum(degree) - degree, degree)
    cols = cell[cls[rows], a.indices[np.repeat(starts, degree) + offsets]]
    keep = cols >= 0
    graph = sp.csr_array((np.ones(keep.sum(), bool), (rows[keep], cols[keep])), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    return cls, pose, labels, count


def _largest_components(areas: np.ndarray, adjacency: sp.csr_array) -> tuple[np.ndarray, np.ndarray]:
    """(each class's largest connected component (ties: the one holding the lowest pose index),
    its number of components), on the graph."""
    out = np.zeros_like(areas)
    count = np.zeros(len(areas), np.int64)
    cls, pose, labels, n = _label_areas(areas, adjacency)
    if n == 0:
        return out, count
    label_class = np.zeros(n, np.int64)
    label_class[labels] = cls
    np.add.at(count, label_class, 1)
    size = np.bincount(labels, minlength=n)
    order = np.lexsort((np.arange(n), -size, label_class))  # per class: largest, then first label
    first = order[np.r_[True, label_class[order][1:] != label_class[order][:-1]]]
    best = np.zeros(n, bool)
    best[first] = True
    keep = best[labels]
    out[cls[keep], pose[keep]] = True
    return out, count


def graph_holes(areas: np.ndarray, adjacency: sp.csr_array, boundary: np.ndarray) -> np.ndarray:
    """Per class: connected sets of poses outside its area that hold no ``boundary`` pose."""
    holes = np.zeros(len(areas), np.int64)
    outside = ~areas & areas.any(axis=1)[:, None]
    cls, pose, labels, n = _label_areas(outside, adjacency)
    if n == 0:
        return holes
    touches = np.bincount(labels, weights=boundary[pose], minlength=n) > 0
    label_class = np.zeros(n, np.int64)
    label_class[labels] = cls
    np.add.at(holes, label_class[~touches], 1)
    return holes


def capture_boundary(xy: np.ndarray) -> np.ndarray:
    """Poses on the convex hull of the positions (vertices and edges); all of them when the
    positions are collinear (a chain has no inside, so no holes)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    try:
        eq = ConvexHull(xy).equations
    except (QhullError, ValueError):
        return np.ones(len(xy), bool)
    extent = np.ptp(xy, axis=0).max()
    return (xy @ eq[:, :2].T + eq[:, 2]).max(axis=1) >= -1e-9 * extent


def filter_graph_areas(areas: np.ndarray, adjacency: sp.csr_array, params: FilterParams,
                       block_poses: int, trim_counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Filtered areas (classes x poses, bool) and drop reasons on a pose graph (comment above)."""
    a = sp.csr_array(adjacency, dtype=np.int64)
    n = a.shape[0]
    reason = np.full(len(areas), "", dtype=object)
    small = areas.sum(axis=1) < params.min_poses
    reason[small] = "fewer_poses"
    comp, _ = _largest_components(areas & ~small[:, None], adjacency)
    ball = sp.eye_array(n, dtype=np.int64, format="csr")
    for _ in range(params.block // 2):
        ball = ((ball + ball @ a) > 0).astype(np.int64)
    size = np.asarray(ball.sum(axis=0)).ravel()
    inside = (ball.T @ comp.T.astype(np.int64)).T  # poses of each ball inside K
    block = comp & (inside == size) & (size >= block_poses)
    no_block = ~small & ~block.any(axis=1)
    reason[no_block] = "no_block"
    comp[no_block] = False
    count = (a @ comp.T.astype(np.int64)).T
    good = (count >= np.asarray(trim_counts)[None, :]) & (np.asarray(trim_counts)[None, :] > 0)
    reach = a + sp.eye_array(n, dtype=np.int64, format="csr") if params.trim_include_self else a
    trimmed = comp & ((reach @ good.T.astype(np.int64)).T > 0)
    empty = (reason == "") & ~trimmed.any(axis=1)
    reason[empty] = "trimmed_away"
    return trimmed, reason


def filter_visibility_graph(adjacency: sp.csr_array, xy: np.ndarray, pose_index: np.ndarray,
                            class_id: np.ndarray, params: FilterParams) -> dict[str, np.ndarray]:
    """:func:`filter_visibility` on a position pose graph (``adjacency`` over the poses at ``xy``;
    holes: complement components away from the capture's convex hull)."""
    classes, class_index = np.unique(np.asarray(class_id), return_inverse=True)
    n = adjacency.shape[0]
    areas = np.zeros((len(classes), n), bool)
    areas[class_index, np.asarray(pose_index)] = True
    block_poses, trim_counts = graph_defaults(adjacency, params)
    kept, reason = filter_graph_areas(areas, adjacency, params, block_poses, trim_counts)
    boundary = capture_boundary(xy)
    stats = {}
    for when, grid in (("before", areas), ("after", kept)):
        stats[f"area_{when}"] = grid.sum(axis=1)
        stats[f"components_{when}"] = _largest_components(grid, adjacency)[1]
        stats[f"holes_{when}"] = graph_holes(grid, adjacency, boundary)
    c, p = np.nonzero(kept)
    order = np.lexsort((classes[c], p))
    return {"pose_index": p[order], "class": classes[c][order], "stats_class": classes, **stats,
            "reason": reason.astype(str)}


def nothing_left_message(reason: np.ndarray, area_before: np.ndarray, params: FilterParams,
                         n_poses: int, scaled_from: int | None = None) -> str:
    """One line for a filter that kept no class: which rule removed them, the setting to change
    and its current value (``scaled_from``: the config's min_poses where ``params`` holds its
    value scaled to the capture)."""
    reasons, counts = np.unique(np.asarray(reason), return_counts=True)
    worst = dict(zip(reasons.tolist(), counts.tolist()))
    few = np.asarray(reason) == "fewer_poses"
    largest = int(np.max(area_before[few])) if few.any() else 0
    hints = {
        "fewer_poses": f"filter.min_poses is {params.min_poses}"
                       + (f" (scaled from {scaled_from})" if scaled_from is not None else "")
                       + " but the largest class is seen from "
                       f"{largest} of the capture's {n_poses} poses: lower filter.min_poses",
        "no_block": f"no class's area holds a complete block (filter.block is {params.block}): lower "
                    "filter.block (1 switches the rule off)",
        "trimmed_away": f"convexity trimming removed every area (filter.trim_min_neighbours is "
                        f"{params.trim_min_neighbours}): lower it",
    }
    main = max(worst, key=worst.get)
    done = ", ".join(f"{n} {r}" for r, n in worst.items())
    return f"filtering kept no class of {len(reason)} ({done}); {hints.get(main, '')}"


def stats_table(res: dict) -> pa.Table:
    """filter_stats.parquet from a result of :func:`filter_visibility` or :func:`filter_visibility_graph`."""
    return pa.table({
        "class": res["stats_class"].astype(np.int32),
        **{k: res[k].astype(np.int32) for k in _COUNTS},
        "kept": pa.array(res["reason"] == ""),
        "reason": pa.array([r or None for r in res["reason"]], pa.string()),
    }, schema=FILTER_STATS_SCHEMA)


def filter_poses(poses: dict[str, np.ndarray], pose_index: np.ndarray, class_id: np.ndarray,
                 params: FilterParams, graph: PositionGraph | None) -> dict:
    """The filter stage on one dataset: ``poses`` as ``dataset.unique_poses`` gives them,
    ``pose_index``/``class_id`` the visibility rows; the grid rules, or with ``graph`` (a dataset
    without a grid) the graph-native ones on the position graph."""
    if graph is not None:
        xy = np.c_[poses["x"], poses["y"]]
        adjacency = pose_adjacency(None, None, xy, 4, graph)
        return filter_visibility_graph(adjacency, xy, pose_index, class_id, params)
    return filter_visibility(poses["grid_i"], poses["grid_j"], pose_index, class_id, params)


def filtering_metrics(res: dict, params: FilterParams, n_poses: int, scaled_from: int | None = None) -> dict:
    """The "filtering" metrics of a result of :func:`filter_poses`: classes before and after, why
    the others were dropped, area sizes, the thesis's numbers, and ``nothing_left`` (one line for
    the report) when no class is kept."""
    kept = res["reason"] == ""
    area = res["area_after"][kept]
    reasons, counts = np.unique(res["reason"][~kept], return_counts=True)
    metrics = {
        "classes_before": int(len(kept)),
        "classes_after": int(kept.sum()),
        "dropped": {str(r): int(n) for r, n in zip(reasons, counts)},
        "region_poses_mean_before": float(res["area_before"].mean()) if len(kept) else None,
        "region_poses_median_before": float(np.median(res["area_before"])) if len(kept) else None,
        "region_poses_mean": float(area.mean()) if len(area) else None,
        "region_poses_median": float(np.median(area)) if len(area) else None,
        "thesis": dict(LAB_FILTERING),
    }
    if len(kept) and not kept.any():
        metrics["nothing_left"] = nothing_left_message(res["reason"], res["area_before"], params, n_poses,
                                                         scaled_from)
    return metrics
