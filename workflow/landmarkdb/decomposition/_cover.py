"""numba coverage bookkeeping shared by all algorithms: the unassigned set U, ACCEPT with the δ
hole rule (SPEC §2, §2.7), B.2's Altgreedy purge (SPEC §2.3) and redundancy elimination (§2.6).

State arrays (allocated by :func:`new_state`):

* ``in_u[v]``: v is an unassigned k-coverable pose; ``n_u[0]`` = |U|.
* ``cnt_u[f]``: number of poses of U that see f (B.x/C's first greedy step is an argmax of it).
* ``cover[v]``: number of accepted, not removed regions that contain v; ``cover_xor[v]`` the XOR
  of their ids, so that when ``cover[v] == 1`` it *is* the id of the only region covering v.
* ``uniq[r]``: poses only region r covers; ``size[r]``, ``alive[r]``.
* ``hole_of[v]``: the last rejected candidate (hole group) v belonged to, or -1.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.typed import List

I32_ARRAY = types.int32[::1]


def new_state(n: int, m: int, in_u: np.ndarray, vis_ptr: np.ndarray, vis_idx: np.ndarray):
    """Fresh bookkeeping for a run whose initial U is the mask ``in_u``."""
    cnt_u = _count_features(in_u, vis_ptr, vis_idx, m)
    cap = int(in_u.sum()) + 1  # every accepted region newly covers >= 1 pose: ids < |V_k| + 1
    return (
        in_u.copy(),
        np.array([in_u.sum()], dtype=np.int64),
        cnt_u,
        np.zeros(n, dtype=np.int32),
        np.zeros(n, dtype=np.int64),
        np.zeros(cap, dtype=np.int64),
        np.zeros(cap, dtype=np.int64),
        np.zeros(cap, dtype=np.bool_),
        np.full(n, -1, dtype=np.int64),
        List.empty_list(I32_ARRAY),
        List.empty_list(I32_ARRAY),
        List.empty_list(I32_ARRAY),
    )


@njit(cache=True)
def _count_features(in_u, vis_ptr, vis_idx, m):
    cnt = np.zeros(m, dtype=np.int32)
    for v in range(len(in_u)):
        if in_u[v]:
            for e in range(vis_ptr[v], vis_ptr[v + 1]):
                cnt[vis_idx[e]] += 1
    return cnt


@njit(cache=True)
def leave_u(v, in_u, n_u, cnt_u, vis_ptr, vis_idx):
    in_u[v] = False
    n_u[0] -= 1
    for e in range(vis_ptr[v], vis_ptr[v + 1]):
        cnt_u[vis_idx[e]] -= 1


@njit(cache=True)
def enter_u(v, in_u, n_u, cnt_u, vis_ptr, vis_idx):
    in_u[v] = True
    n_u[0] += 1
    for e in range(vis_ptr[v], vis_ptr[v + 1]):
        cnt_u[vis_idx[e]] += 1


@njit(cache=True)
def accept(region, landmark, delta, vis_ptr, vis_idx, state):
    """ACCEPT(R, L): remove R ∩ U from U; keep R only if it newly covers more than δ poses.

    Returns (region id or -1, newly covered poses). A rejected region's newly covered poses form
    one hole group, recorded with the landmark that would have covered them.
    """
    in_u, n_u, cnt_u, cover, cover_xor, uniq, size, alive, hole_of = state[:9]
    regions, landmarks, hole_lm = state[9:]
    newly = np.empty(len(region), dtype=np.int32)
    n_new = 0
    for v in region:
        if in_u[v]:
            newly[n_new] = v
            n_new += 1
            leave_u(v, in_u, n_u, cnt_u, vis_ptr, vis_idx)
    newly = newly[:n_new]
    if n_new <= delta:
        g = len(hole_lm)
        hole_lm.append(landmark)
        for v in newly:
            hole_of[v] = g
        return -1, newly
    r = len(regions)
    regions.append(region)
    landmarks.append(landmark)
    size[r] = len(region)
    alive[r] = True
    for v in region:
        if cover[v] == 1:
            uniq[cover_xor[v]] -= 1
        cover[v] += 1
        cover_xor[v] ^= r
        if cover[v] == 1:
            uniq[r] += 1
    return r, newly


@njit(cache=True)
def purge(r_new, n_new, vis_ptr, vis_idx, state):
    """B.2's Altgreedy removal: drop earlier regions, fewest uniquely covered poses first (ties:
    smaller, then older), while the poses left uncovered stay fewer than ``n_new``; they re-enter U.
    Returns the number of regions removed."""
    in_u, n_u, cnt_u, cover, cover_xor, uniq, size, alive, hole_of = state[:9]
    regions, landmarks, hole_lm = state[9:]
    lost = 0
    removed = 0
    n_reg = len(regions)
    while True:
        best = -1
        for r in range(n_reg):
            if not alive[r] or r == r_new:
                continue
            if best < 0 or uniq[r] < uniq[best] or (uniq[r] == uniq[best] and size[r] < size[best]):
                best = r
        if best < 0 or lost + uniq[best] >= n_new:
            return removed
        alive[best] = False
        removed += 1
        for v in regions[best]:
            cover[v] -= 1
            cover_xor[v] ^= best
            if cover[v] == 0:
                lost += 1
                enter_u(v, in_u, n_u, cnt_u, vis_ptr, vis_idx)
            elif cover[v] == 1:
                uniq[cover_xor[v]] += 1


@njit(cache=True)
def eliminate(reg_ptr, reg_poses, n):
    """ELIMINATE_REDUNDANT (SPEC §2.6): keep-mask over the regions of a flat list.

    Repeatedly drops the region with the largest minimum overlap count ℓ(R) (ties: smaller, then
    later-added) while ℓ ≥ 2, i.e. while every pose of it is covered by another region.
    """
    d = len(reg_ptr) - 1
    cover = np.zeros(n, dtype=np.int64)
    for v in reg_poses:
        cover[v] += 1
    inc_ptr = np.zeros(n + 1, dtype=np.int64)
    for v in reg_poses:
        inc_ptr[v + 1] += 1
    for v in range(n):
        inc_ptr[v + 1] += inc_ptr[v]
    fill = inc_ptr[:-1].copy()
    inc_reg = np.empty(len(reg_poses), dtype=np.int64)
    for r in range(d):
        for i in range(reg_ptr[r], reg_ptr[r + 1]):
            v = reg_poses[i]
            inc_reg[fill[v]] = r
            fill[v] += 1
    ell = np.empty(d, dtype=np.int64)
    for r in range(d):
        lo = reg_ptr[r]
        mn = cover[reg_poses[lo]]
        for i in range(lo, reg_ptr[r + 1]):
            mn = min(mn, cover[reg_poses[i]])
        ell[r] = mn
    alive = np.ones(d, dtype=np.bool_)
    seen = np.full(d, -1, dtype=np.int64)
    for it in range(d):
        best = -1
        for r in range(d):
            if not alive[r]:
                continue
            if best < 0 or ell[r] > ell[best]:
                best = r
            elif ell[r] == ell[best]:  # ties: smaller region, then later-added (r > best)
                if reg_ptr[r + 1] - reg_ptr[r] <= reg_ptr[best + 1] - reg_ptr[best]:
                    best = r
        if best < 0 or ell[best] <= 1:
            break
        alive[best] = False
        for i in range(reg_ptr[best], reg_ptr[best + 1]):
            cover[reg_poses[i]] -= 1
        for i in range(reg_ptr[best], reg_ptr[best + 1]):
            v = reg_poses[i]
            for j in range(inc_ptr[v], inc_ptr[v + 1]):
                r2 = inc_reg[j]
                if alive[r2] and seen[r2] != it:
                    seen[r2] = it
                    lo = reg_ptr[r2]
                    mn = cover[reg_poses[lo]]
                    for q in range(lo, reg_ptr[r2 + 1]):
                        mn = min(mn, cover[reg_poses[q]])
                    ell[r2] = mn
    return alive
