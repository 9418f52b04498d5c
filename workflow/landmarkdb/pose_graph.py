"""The pose graph G of a dataset: grid adjacency and graph distances (SPEC §0)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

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
