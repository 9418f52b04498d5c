"""Feature equivalence classes: which image features are one scene feature (SPEC §3.8, Alg. 6.3).

Image features of one pose are the union over its images (the thesis's panorama). For every pose
pair (v, w) within graph distance eps, each feature f of v is related to its nearest neighbour f'
among the features of w when their descriptor distance is at most tau. A match that holds in
both directions (mutual nearest neighbours) joins f and f' into one class; the classes are the
transitive closure of these joins. A class is excluded, as ambiguous, when one of its features
took part in a one-directional tau-match (as f or as f'), or when it holds two features of one
pose (local uniqueness, Eq. 6.3). This is the order-independent form of Algorithm 6.3: the
thesis's union-find with an "excluded" flag that survives merges gives exactly these classes
(tests/test_equivalence.py checks it against a line-by-line transcription on scipy's
DisjointSet). The closure itself is scipy.sparse.csgraph.connected_components: ~2 s for the
4.5 M mutual matches of the room preset, where DisjointSet.merge (~6 us each) would take ~30 s.

The nearest-neighbour search is an exact brute force: the squared distances
|a|^2 + |b|^2 - 2 a.b come from one BLAS product per pose pair, and a compiled scan keeps only the
entries within tau; the nearest neighbour within tau is the nearest among those. For uint8
descriptors every term is an integer below 2^24, so float32 arithmetic is exact and the result
does not depend on the BLAS or the tiling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

ASYMMETRIC = 1  # a member took part in a one-directional tau-match
SAME_POSE = 2  # two members are features of the same pose (Eq. 6.3)
INCONSISTENT = 4  # not one scene point under the nominal poses (classes_geometry; not the thesis's)
REASONS = {
    ASYMMETRIC: "asymmetric_match",
    SAME_POSE: "two_features_one_pose",
    ASYMMETRIC | SAME_POSE: "asymmetric_match+two_features_one_pose",
    INCONSISTENT: "inconsistent_geometry",
}
_TILE_ENTRIES = 1 << 24  # distance-matrix entries computed per BLAS call (64 MB of float32);
# one large product is ~1.7x faster than cache-sized tiles with OpenBLAS, so tile only for memory


@dataclass(frozen=True)
class Matches:
    """Nearest-neighbour tau-matches between image features (indices into the feature arrays).

    mutual:  (E, 2) int64, f < g: f and g are each other's nearest neighbour within tau.
    one_way: (A, 2) int64, (f, f'): f' is f's nearest neighbour within tau, but f is not f''s.
    mutual_sqdist, one_way_sqdist: squared descriptor distances (float64, exact for uint8
    descriptors), so that the matches for any smaller tau are a filter away (:meth:`within`).
    """

    mutual: np.ndarray
    one_way: np.ndarray
    mutual_sqdist: np.ndarray
    one_way_sqdist: np.ndarray

    @staticmethod
    def concatenate(parts: list[Matches]) -> Matches:
        """All matches of several blocks of pose pairs, sorted by feature pair."""
        def cat(name: str, shape: tuple, dtype) -> np.ndarray:
            return np.concatenate([getattr(p, name) for p in parts] or [np.empty(shape, dtype)])
        return Matches.sorted(cat("mutual", (0, 2), np.int64), cat("one_way", (0, 2), np.int64),
                              cat("mutual_sqdist", (0,), np.float64),
                              cat("one_way_sqdist", (0,), np.float64))

    @staticmethod
    def sorted(mutual: np.ndarray, one_way: np.ndarray, mutual_sqdist: np.ndarray,
               one_way_sqdist: np.ndarray) -> Matches:
        """Matches with rows in lexicographic order (a canonical form for comparison and storage)."""
        m = np.lexsort((mutual[:, 1], mutual[:, 0]))
        o = np.lexsort((one_way[:, 1], one_way[:, 0]))
        return Matches(mutual[m].astype(np.int64), one_way[o].astype(np.int64),
                       mutual_sqdist[m].astype(np.float64), one_way_sqdist[o].astype(np.float64))

    def within(self, tau: float) -> Matches:
        """The matches a run with the smaller threshold ``tau`` would have found.

        Nearest neighbours do not depend on tau; tau only drops matches farther than it.
        """
        tau2 = float(tau) ** 2
        m, o = self.mutual_sqdist <= tau2, self.one_way_sqdist <= tau2
        return Matches(self.mutual[m], self.one_way[o], self.mutual_sqdist[m], self.one_way_sqdist[o])


@dataclass(frozen=True)
class Classes:
    """Equivalence classes of image features.

    component: (N,) int64, the connected component of the mutual-match graph (every feature has
               one; numbered by smallest member).
    reason:    (N,) uint8, bit flags ASYMMETRIC | SAME_POSE of the feature's component, or
               INCONSISTENT (a member classes_geometry removed from a kept class), 0 if kept.
    class_id:  (N,) int64, the retained class (0..n_classes-1, numbered by smallest member), -1 if
               the component is excluded.
    """

    component: np.ndarray
    reason: np.ndarray
    class_id: np.ndarray

    @property
    def n_classes(self) -> int:
        return int(self.class_id.max(initial=-1)) + 1


def sorted_unique(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted unique values of a 1-D array and their counts.

    ``np.unique`` of numpy 2.3+ hashes integer arrays, which is ~80x slower than sorting on tens
    of millions of int64 values (measured: 73 s vs 0.9 s for 3e7), so sort explicitly.
    """
    s = np.sort(np.asarray(x))
    first = np.flatnonzero(np.r_[True, s[1:] != s[:-1]]) if len(s) else np.zeros(0, np.int64)
    return s[first], np.diff(np.r_[first, len(s)])


def unique_pairs(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sorted unique rows of the non-negative integer pairs (a, b), and how often each occurs.

    Same result as ``np.unique(np.c_[a, b], axis=0, return_counts=True)``, via 1-D int64 keys
    (orders of magnitude faster on millions of rows).
    """
    a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
    base = int(b.max(initial=0)) + 1
    keys, counts = sorted_unique(a * base + b)
    return keys // base, keys % base, counts


def pose_offsets(feature_pose: np.ndarray, n_poses: int) -> tuple[np.ndarray, np.ndarray]:
    """(order, offsets): features of pose p are ``order[offsets[p]:offsets[p + 1]]``."""
    feature_pose = np.asarray(feature_pose, dtype=np.int64)
    if len(feature_pose) and (feature_pose.min() < 0 or feature_pose.max() >= n_poses):
        raise ValueError(f"feature poses must lie in [0, {n_poses})")
    order = np.argsort(feature_pose, kind="stable")
    offsets = np.zeros(n_poses + 1, dtype=np.int64)
    np.cumsum(np.bincount(feature_pose, minlength=n_poses), out=offsets[1:])
    return order, offsets


def split_pairs(pairs: np.ndarray, cost: np.ndarray, n_blocks: int) -> list[np.ndarray]:
    """Split the pair list into ``n_blocks`` contiguous slices of roughly equal total cost."""
    if n_blocks < 1:
        raise ValueError("n_blocks must be >= 1")
    cum = np.cumsum(np.asarray(cost, dtype=np.float64))
    total = cum[-1] if len(cum) else 0.0
    bounds = np.searchsorted(cum, total * np.arange(1, n_blocks) / n_blocks, side="left")
    edges = np.r_[0, bounds, len(pairs)]
    return [np.arange(edges[b], edges[b + 1]) for b in range(n_blocks)]


def pair_cost(pairs: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Work of comparing each pose pair: the product of the two poses' feature counts."""
    counts = np.diff(offsets)
    return counts[pairs[:, 0]].astype(np.float64) * counts[pairs[:, 1]]


@numba.njit(cache=True, nogil=True)
def _close_entries(gram, norm_a, norm_b, r0, tau2, rows, cols, d2s, k):
    """Append (row, col, d^2) of tile entries with d^2 <= tau2; return the new count, -1 if full."""
    n, m = gram.shape
    for i in range(n):
        ai = np.float64(norm_a[r0 + i])
        for j in range(m):
            d2 = ai + norm_b[j] - 2.0 * gram[i, j]
            if d2 <= tau2:
                if k == len(rows):
                    return -1
                rows[k] = r0 + i
                cols[k] = j
                d2s[k] = d2
                k += 1
    return k


def close_pairs(a: np.ndarray, b: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All (i, j, d^2) with |a_i - b_j| <= tau, row-major order; a, b are (n, D) float32 arrays."""
    norm_a = np.einsum("ij,ij->i", a, a, dtype=np.float64)
    norm_b = np.einsum("ij,ij->i", b, b, dtype=np.float64)
    cap = max(1024, 8 * (len(a) + len(b)))
    rows = np.empty(cap, np.int64)
    cols = np.empty(cap, np.int64)
    d2s = np.empty(cap, np.float64)
    k, r0, tau2 = 0, 0, float(tau) ** 2
    tile = max(1, _TILE_ENTRIES // max(1, len(b)))
    while r0 < len(a):
        gram = a[r0:r0 + tile] @ b.T
        while (k_new := _close_entries(gram, norm_a, norm_b, r0, tau2, rows, cols, d2s, k)) < 0:
            cap *= 2  # buffer full: grow it and scan this tile again
            rows, cols, d2s = (np.resize(x, cap) for x in (rows, cols, d2s))
        k, r0 = k_new, r0 + tile
    return rows[:k], cols[:k], d2s[:k]


@numba.njit(cache=True, nogil=True)
def _nearest(key, other, d2, size):
    """For each key value, the ``other`` with the smallest d2 (ties: smallest other), -1 if none;
    and that d2."""
    best = np.full(size, -1, dtype=np.int64)
    best_d2 = np.full(size, np.inf)
    for e in range(len(key)):
        k = key[e]
        if d2[e] < best_d2[k] or (d2[e] == best_d2[k] and other[e] < best[k]):
            best[k] = other[e]
            best_d2[k] = d2[e]
    return best, best_d2


def match_pose_pair(a: np.ndarray, b: np.ndarray, tau: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Nearest-neighbour tau-matches between the features a (pose v) and b (pose w).

    Returns local index pairs mutual (i, j), one-way v->w (i, j) and one-way w->v (j, i), each
    row being (f, f'), and the squared distance of every row as a 4th array aligned with
    ``np.r_[mutual, v->w, w->v]``. Exact: the nearest neighbour of a feature, if it lies within
    tau, is the nearest among the entries within tau.
    """
    i, j, d2 = close_pairs(a, b, tau)
    nn_ab, d_ab = _nearest(i, j, d2, len(a))  # for each a_i: nearest b_j within tau
    nn_ba, d_ba = _nearest(j, i, d2, len(b))
    src_a = np.flatnonzero(nn_ab >= 0)
    fwd = np.c_[src_a, nn_ab[src_a]]
    mutual = nn_ba[fwd[:, 1]] == fwd[:, 0]
    src_b = np.flatnonzero(nn_ba >= 0)
    bwd = np.c_[src_b, nn_ba[src_b]]
    one_way_b = nn_ab[bwd[:, 1]] != bwd[:, 0]
    d2_rows = np.r_[d_ab[src_a][mutual], d_ab[src_a][~mutual], d_ba[src_b][one_way_b]]
    return fwd[mutual], fwd[~mutual], bwd[one_way_b], d2_rows


def match_class_pairs(descriptors: np.ndarray, feature_pose: np.ndarray, n_poses: int,
                      pairs: np.ndarray, tau: float, progress=None) -> Matches:
    """Tau-matches over the pose pairs ``pairs`` ((P, 2), v != w), in global feature indices.

    descriptors: (N, D) uint8; feature_pose: (N,) pose index of each feature. Each unordered
    pair should appear once: one comparison serves both directions. ``progress`` optionally
    wraps the pair iterator (e.g. ``logs.progress``).
    """
    if descriptors.dtype != np.uint8:
        raise ValueError(f"descriptors must be uint8 (exact float32 arithmetic), got {descriptors.dtype}")
    order, offsets = pose_offsets(feature_pose, n_poses)
    mutual, one_way, d_mutual, d_one_way = [], [], [], []
    cached_v, a = -1, None
    rows = range(len(pairs)) if progress is None else progress(range(len(pairs)))
    for r in rows:
        v, w = int(pairs[r, 0]), int(pairs[r, 1])
        fv = order[offsets[v]:offsets[v + 1]]
        fw = order[offsets[w]:offsets[w + 1]]
        if len(fv) == 0 or len(fw) == 0:
            continue
        if v != cached_v:
            a, cached_v = descriptors[fv].astype(np.float32), v
        m, ab, ba, d2 = match_pose_pair(a, descriptors[fw].astype(np.float32), tau)
        mutual.append(np.sort(np.c_[fv[m[:, 0]], fw[m[:, 1]]], axis=1))
        one_way += [np.c_[fv[ab[:, 0]], fw[ab[:, 1]]], np.c_[fw[ba[:, 0]], fv[ba[:, 1]]]]
        d_mutual.append(d2[:len(m)])
        d_one_way.append(d2[len(m):])
    return Matches.concatenate([Matches(np.concatenate(mutual), np.concatenate(one_way),
                                        np.concatenate(d_mutual), np.concatenate(d_one_way))]
                               if mutual else [])


def equivalence_classes(feature_pose: np.ndarray, matches: Matches) -> Classes:
    """Classes = connected components of the mutual matches; exclude the ambiguous ones."""
    feature_pose = np.asarray(feature_pose, dtype=np.int64)
    n = len(feature_pose)
    e = matches.mutual
    graph = sp.coo_array((np.ones(len(e), dtype=np.int8), (e[:, 0], e[:, 1])), shape=(n, n))
    n_comp, component = connected_components(graph, directed=False)
    component = component.astype(np.int64)
    flags = np.zeros(n_comp, dtype=np.uint8)
    flags[component[matches.one_way.ravel()]] |= ASYMMETRIC
    comp, _, count = unique_pairs(component, feature_pose)
    flags[comp[count > 1]] |= SAME_POSE
    kept = flags == 0
    new_id = np.where(kept, np.cumsum(kept) - 1, -1)
    return Classes(component, flags[component], new_id[component])


def visibility_pairs(feature_pose: np.ndarray, class_id: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The visibility sets F_v in long form: sorted unique (pose, class) of retained classes."""
    keep = class_id >= 0
    pose, cls, _ = unique_pairs(np.asarray(feature_pose)[keep], class_id[keep])
    return pose, cls


def classes_summary(classes: Classes, feature_pose: np.ndarray, n_poses: int,
                    size_bins: tuple[int, ...] = (1, 2, 3, 5, 9, 16, 33, 65, 129)) -> dict:
    """Counts for the log and the metrics: classes retained and excluded, poses per class."""
    comp_reason = np.zeros(int(classes.component.max(initial=-1)) + 1, dtype=np.uint8)
    thesis = classes.reason != INCONSISTENT  # removed members leave their class retained
    comp_reason[classes.component[thesis]] = classes.reason[thesis]
    excl_feat = np.bincount(classes.reason, minlength=max(REASONS) + 1)
    excl_comp = np.bincount(comp_reason, minlength=max(REASONS) + 1)
    pose_idx, cls = visibility_pairs(feature_pose, classes.class_id)
    poses_per_class = np.bincount(cls, minlength=classes.n_classes)
    edges = [*size_bins, np.iinfo(np.int64).max]
    hist = np.histogram(poses_per_class, bins=edges)[0] if classes.n_classes else np.zeros(len(size_bins))
    labels = [f"{lo}" if hi - lo == 1 else (f"{lo}-{hi - 1}" if hi < edges[-1] else f">={lo}")
              for lo, hi in zip(edges[:-1], edges[1:])]
    per_pose = np.bincount(pose_idx, minlength=n_poses)
    multi = poses_per_class[cls] >= 2
    per_pose_multi = np.bincount(pose_idx[multi], minlength=n_poses)
    return {
        "image_features": int(len(feature_pose)),
        "image_features_retained": int(np.count_nonzero(classes.class_id >= 0)),
        "classes_retained": int(classes.n_classes),
        "classes_retained_min2_poses": int(np.count_nonzero(poses_per_class >= 2)),
        "classes_retained_min16_poses": int(np.count_nonzero(poses_per_class >= 16)),
        "classes_excluded": {REASONS[r]: int(excl_comp[r]) for r in sorted(REASONS) if r != INCONSISTENT},
        "image_features_excluded": {REASONS[r]: int(excl_feat[r]) for r in sorted(REASONS)},
        "largest_component_features": int(np.bincount(classes.component).max(initial=0)),
        "mean_classes_per_pose": float(per_pose.mean()) if n_poses else 0.0,
        "mean_classes_per_pose_min2_poses": float(per_pose_multi.mean()) if n_poses else 0.0,
        "poses_per_class_histogram": dict(zip(labels, (int(h) for h in hist))),
    }
