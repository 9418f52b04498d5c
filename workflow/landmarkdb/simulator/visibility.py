"""Which features each grid pose sees (SPEC §5.1, [R31]) and which grid moves a wall blocks.

Feature f at P_f is visible from pose g iff (1) the segment g–P_f crosses no boundary edge other
than f's own edge, (2) the angle between g − P_f and f's wedge axis is at most extent/2, and
(3) d_min <= |g − P_f| <= d_max. Conditions 2–3, cheap and rejecting nearly every pair, first
select candidate pairs in a compiled numba loop over (feature, pose), and condition 1 runs in
another over (candidate pair, edge) with early exit.
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp


@numba.njit(cache=True, parallel=True)
def _blocked(a: np.ndarray, b: np.ndarray, skip: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """For each segment a[i]–b[i]: does it touch or cross any of ``segs`` except segs[skip[i]]?"""
    n, m = a.shape[0], segs.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for i in numba.prange(n):
        ax, ay, bx, by = a[i, 0], a[i, 1], b[i, 0], b[i, 1]
        dx, dy = bx - ax, by - ay
        for e in range(m):
            if e == skip[i]:
                continue
            cx, cy, ex, ey = segs[e, 0], segs[e, 1], segs[e, 2], segs[e, 3]
            o1 = dx * (cy - ay) - dy * (cx - ax)
            o2 = dx * (ey - ay) - dy * (ex - ax)
            if o1 * o2 > 0:
                continue
            fx, fy = ex - cx, ey - cy
            o3 = fx * (ay - cy) - fy * (ax - cx)
            o4 = fx * (by - cy) - fy * (bx - cx)
            if o3 * o4 <= 0:
                out[i] = True
                break
    return out


@numba.njit(cache=True, inline="always")
def _sees(px: float, py: float, q: np.ndarray, axis: np.ndarray, cos_half: float,
          d_min: float, d_max: float) -> bool:
    """Conditions 2 and 3 for pose (px, py) and one feature (wedge extent at most 180°)."""
    dx, dy = px - q[0], py - q[1]
    d2 = dx * dx + dy * dy
    if d2 < d_min * d_min or d2 > d_max * d_max:
        return False
    along = dx * axis[0] + dy * axis[1]
    return along >= 0 and along * along >= d2 * cos_half * cos_half


@numba.njit(cache=True, parallel=True)
def _wedge_counts(p, q, axis, cos_half, d_min, d_max) -> np.ndarray:
    """Number of poses in each feature's wedge and range."""
    count = np.zeros(q.shape[0], dtype=np.int64)
    for f in numba.prange(q.shape[0]):
        for v in range(p.shape[0]):
            if _sees(p[v, 0], p[v, 1], q[f], axis[f], cos_half[f], d_min[f], d_max[f]):
                count[f] += 1
    return count


@numba.njit(cache=True, parallel=True)
def _wedge_poses(p, q, axis, cos_half, d_min, d_max, start) -> np.ndarray:
    """The poses counted by :func:`_wedge_counts`, feature f's in out[start[f]:start[f + 1]]."""
    out = np.empty(start[-1], dtype=np.int64)
    for f in numba.prange(q.shape[0]):
        k = start[f]
        for v in range(p.shape[0]):
            if _sees(p[v, 0], p[v, 1], q[f], axis[f], cos_half[f], d_min[f], d_max[f]):
                out[k] = v
                k += 1
    return out


def blocked_segments(a: np.ndarray, b: np.ndarray, segs: np.ndarray,
                     skip: np.ndarray | None = None) -> np.ndarray:
    """Mask of segments a[i]–b[i] that touch or cross a boundary segment (except segs[skip[i]])."""
    a = np.ascontiguousarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.ascontiguousarray(b, dtype=np.float64).reshape(-1, 2)
    skip = np.full(len(a), -1, dtype=np.int64) if skip is None else np.ascontiguousarray(skip, dtype=np.int64)
    return _blocked(a, b, skip, np.ascontiguousarray(segs, dtype=np.float64))


def visibility_matrix(
    poses: np.ndarray,
    feature_xy: np.ndarray,
    feature_axis: np.ndarray,
    extent_deg: np.ndarray,
    range_m: np.ndarray,
    feature_edge: np.ndarray,
    segs: np.ndarray,
) -> sp.csr_array:
    """(n_poses, n_features) boolean visibility under the three-part test of [R31].

    feature_axis: unit wedge axes (the free-space normal of each feature's edge);
    range_m: (n_features, 2) [d_min, d_max]; feature_edge: index into ``segs`` of each feature's edge.
    """
    n, m = len(poses), len(feature_xy)
    if n == 0 or m == 0:
        return sp.csr_array((n, m), dtype=bool)
    args = [np.ascontiguousarray(x, dtype=np.float64) for x in (
        poses, feature_xy, feature_axis, np.cos(np.radians(extent_deg) / 2), range_m[:, 0], range_m[:, 1])]
    count = _wedge_counts(*args)
    p = _wedge_poses(*args, np.r_[0, np.cumsum(count)])
    f = np.repeat(np.arange(m), count)
    clear = ~blocked_segments(poses[p], feature_xy[f], segs, skip=feature_edge[f])
    f, p = f[clear], p[clear]
    return sp.csr_array((np.ones(len(p), dtype=bool), (p, f)), shape=(n, m), dtype=bool)
