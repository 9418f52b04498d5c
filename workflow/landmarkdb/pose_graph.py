"""The pose graph G of a dataset (SPEC §0): grid adjacency, position graphs and graph distances.

A dataset whose poses.csv gives grid indices has the grid graph of ``pose_graph.connectivity``;
one without them has a graph built from the poses' positions (:class:`PositionGraph`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import Delaunay, QhullError, cKDTree

_OFFSETS = {
    4: [(1, 0), (0, 1)],
    8: [(1, 0), (0, 1), (1, 1), (1, -1)],
}


def grid_adjacency(grid_i: np.ndarray, grid_j: np.ndarray, connectivity: int = 4) -> sp.csr_array:
    """Adjacency of poses that are grid neighbours (4- or 8-connectivity); pose p is row p."""
    if connectivity not in _OFFSETS:
        raise ValueError(f"connectivity must be 4 or 8, got {connectivity}")
    gi = np.asarray(grid_i, dtype=np.int64)
    gj = np.asarray(grid_j, dtype=np.int64)
    n = len(gi)
    if n == 0:
        return sp.csr_array((0, 0), dtype=bool)
    gi, gj = gi - gi.min(), gj - gj.min()
    cell = np.full((gi.max() + 2, gj.max() + 2), -1, dtype=np.int64)  # one spare row/col of -1
    cell[gi, gj] = np.arange(n)
    if np.count_nonzero(cell >= 0) != n:
        raise ValueError("two poses share the same grid cell")
    rows, cols = [], []
    for di, dj in _OFFSETS[connectivity]:
        q = cell[gi + di, gj + dj]  # index -1 wraps onto the spare row/col, which holds -1
        ok = q >= 0
        rows += [np.flatnonzero(ok), q[ok]]
        cols += [q[ok], np.flatnonzero(ok)]
    r, c = np.concatenate(rows), np.concatenate(cols)
    return sp.csr_array((np.ones(len(r), dtype=bool), (r, c)), shape=(n, n), dtype=bool)


def snap_to_grid(xy: np.ndarray, spacing: float) -> np.ndarray:
    """Grid cells (n, 2) int64 of positions (n, 2) rounded to a square grid of ``spacing``.

    The grid's origin is the minimum x and the minimum y, so cell indices start at 0; for datasets
    whose poses.csv gives positions but no grid indices. Two positions may land in one cell.
    """
    if not spacing > 0:
        raise ValueError(f"spacing must be positive, got {spacing}")
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    return np.rint((xy - xy.min(axis=0)) / spacing).astype(np.int64)


def graph_distances(adjacency: sp.csr_array, limit: int | None = None) -> np.ndarray:
    """All-pairs hop distances (int32, -1 where farther than ``limit`` or unreachable)."""
    d = dijkstra(adjacency.astype(np.float64), unweighted=True, directed=False,
                      limit=np.inf if limit is None else limit)
    out = np.where(np.isfinite(d), d, -1).astype(np.int32)
    return out


def ball(adjacency: sp.csr_array, v: int, eps: int) -> np.ndarray:
    """N_eps(v): sorted poses within eps hops of v (BFS truncated at depth eps)."""
    d = dijkstra(adjacency.astype(np.float64), unweighted=True, directed=False,
                      indices=[v], limit=eps)[0]
    return np.flatnonzero(np.isfinite(d))



def pairs_within(adjacency: sp.csr_array, eps: int, chunk: int = 1024) -> np.ndarray:
    """Unordered pose pairs (v, w), v < w, with 1 <= dist_G(v, w) <= eps; (P, 2) int64, sorted.

    Truncated BFS from blocks of sources, so memory stays O(chunk * n) on large graphs.
    """
    n = adjacency.shape[0]
    a = adjacency.astype(np.float64)
    out = []
    for s in range(0, n, chunk):
        src = np.arange(s, min(n, s + chunk))
        d = dijkstra(a, unweighted=True, directed=False, indices=src, limit=eps)
        r, c = np.nonzero(np.isfinite(d))
        v = src[r]
        keep = c > v
        out.append(np.c_[v[keep], c[keep]])
    if not out:
        return np.empty((0, 2), dtype=np.int64)
    return np.concatenate(out).astype(np.int64)


# --- Position graphs: a pose graph for captures without grid indices ----------------
POSITION_GRAPHS = ("rng", "knn", "radius")


@dataclass(frozen=True)
class PositionGraph:
    """How to join poses by their positions: ``kind`` rng (relative neighbourhood graph), knn
    (each pose to its ``k`` nearest, symmetrised) or radius (poses within ``radius`` times the
    median neighbour spacing)."""

    kind: str = "rng"
    k: int = 4
    radius: float = 1.5

    def __post_init__(self):
        if self.kind not in POSITION_GRAPHS:
            raise ValueError(f"position graph must be one of {POSITION_GRAPHS}, got {self.kind!r}")


def position_graph_settings(pose_graph: dict, gridded: bool) -> dict | None:
    """The position graph config ``pose_graph`` (graph, knn, radius) asks for, as PositionGraph
    keyword arguments, or None where the pose graph is the grid: ``graph`` grid, or auto on a
    ``gridded`` dataset (grid indices given or snapped)."""
    kind = pose_graph["graph"]
    if kind == "grid" or (kind == "auto" and gridded):
        return None
    kind = "rng" if kind == "auto" else kind
    extra = {"knn": {"k": pose_graph["knn"]}, "radius": {"radius": pose_graph["radius"]}}.get(kind, {})
    return {"kind": kind, **extra}


def median_spacing(xy: np.ndarray) -> float:
    """Median distance of a pose to its nearest other pose (m); NaN for fewer than two poses."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if len(xy) < 2:
        return float("nan")
    d, _ = cKDTree(xy).query(xy, k=2)
    return float(np.median(d[:, 1]))


def _symmetric(n: int, i: np.ndarray, j: np.ndarray) -> sp.csr_array:
    keep = i != j
    i, j = i[keep], j[keep]
    a = sp.csr_array((np.ones(2 * len(i), dtype=bool), (np.r_[i, j], np.r_[j, i])), shape=(n, n),
                     dtype=bool)
    a.sum_duplicates()
    return a


def relative_neighbourhood(xy: np.ndarray) -> sp.csr_array:
    """The relative neighbourhood graph: p, q are joined unless some r is nearer to both than they
    are to each other. It contains the Euclidean minimum spanning tree (so it is connected), is
    planar, and on a square grid it is exactly the 4-connected grid (a diagonal's lune holds the
    two other corners). Candidate edges are Delaunay's (joggled, so collinear or coincident
    positions are fine; where all positions coincide, every pair is joined)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    n = len(xy)
    if n < 2:
        return sp.csr_array((n, n), dtype=bool)
    if n == 2:
        return _symmetric(2, np.array([0]), np.array([1]))
    try:
        simplices = Delaunay(xy, qhull_options="QJ Qbb").simplices
        edges = np.concatenate([simplices[:, [0, 1]], simplices[:, [1, 2]], simplices[:, [0, 2]]])
    except QhullError:  # all positions coincide: every pair is a candidate
        edges = np.array(np.triu_indices(n, 1)).T
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    tree = cKDTree(xy)
    keep = np.zeros(len(edges), dtype=bool)
    for e, (p, q) in enumerate(edges):
        d = np.linalg.norm(xy[p] - xy[q])
        near = np.asarray(tree.query_ball_point(xy[p], d), dtype=np.int64)
        near = near[(near != p) & (near != q)]
        tol = d * (1 - 1e-9)
        keep[e] = not np.any((np.linalg.norm(xy[near] - xy[p], axis=1) < tol)
                             & (np.linalg.norm(xy[near] - xy[q], axis=1) < tol))
    return _symmetric(n, edges[keep, 0], edges[keep, 1])


def position_adjacency(xy: np.ndarray, graph: PositionGraph) -> sp.csr_array:
    """Adjacency of the poses at positions ``xy`` (n, 2) by ``graph``'s rule; pose p is row p."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    n = len(xy)
    if graph.kind == "rng":
        return relative_neighbourhood(xy)
    if n < 2:
        return sp.csr_array((n, n), dtype=bool)
    tree = cKDTree(xy)
    if graph.kind == "knn":
        k = min(graph.k, n - 1)
        _, nearest = tree.query(xy, k=k + 1)
        return _symmetric(n, np.repeat(np.arange(n), k), nearest[:, 1:].ravel())
    pairs = tree.query_pairs(graph.radius * median_spacing(xy), output_type="ndarray")
    return _symmetric(n, pairs[:, 0], pairs[:, 1])


def pose_adjacency(grid_i: np.ndarray | None, grid_j: np.ndarray | None, xy: np.ndarray,
                   connectivity: int, graph: PositionGraph | None) -> sp.csr_array:
    """The pose graph: the grid of ``connectivity`` when ``graph`` is None, else the position
    graph of ``xy``."""
    if graph is None:
        if grid_i is None or grid_j is None:
            raise ValueError("a grid pose graph needs grid indices")
        return grid_adjacency(grid_i, grid_j, connectivity)
    return position_adjacency(xy, graph)


def graph_provenance(settings: dict | None) -> dict:
    """The provenance entry of a position graph's settings; none for the grid, so that grid
    datasets keep the provenance (and bytes) they had before position graphs existed."""
    return {"pose_graph": settings} if settings else {}
