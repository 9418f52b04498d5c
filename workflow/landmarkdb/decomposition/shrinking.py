"""Algorithms B.1, B.2 and C: shrink a region until k features are visible ([D0] Figs. 5.2–5.3,
SPEC §2.2–2.5).

Greedy landmark (SPEC §2.4): starting from S = U, add k times the candidate feature seen by most
poses of S and restrict S to the poses that see it. Ties (SPEC [U4]) go to the feature with the
lower random priority, drawn once per run from the Generator (a uniformly random order of the
features): random, reproducible, and free of RNG calls inside the kernels. B.x draws
candidates from all features; C from the features common to the unassigned poses of an r-ball.
The region is then every pose that sees the landmark L.

Disconnected intersections (SPEC §2.8, implementation choice): {v : L ⊆ F_v} need not be
connected in G. We keep its component holding the most unassigned poses (ties: larger, then
smallest pose id). That component contains S ≠ ∅ ⊆ U, so every iteration still removes at least
one pose from U; unassigned poses of the other components stay in U for later iterations. The run
counts how often an intersection was split and logs it.

B.2 follows each accepted region with the Altgreedy purge (SPEC §2.3). C's radius r is the largest
ρ such that at least half of the k-coverable poses u have |∩_{w ∈ N_ρ(u) ∩ U0} F_w| ≥ k (SPEC
[R8]); it is capped where those intersections stop changing for every pose (beyond that ρ the
test cannot change, and the SPEC's cap, the graph diameter, is costly to compute). C visits poses
in id order (row-major for grid worlds, SPEC [U5]), uses the graph ball N_r (SPEC [U6]) and the
test |N_r(v) ∩ U| ≥ φ·|N_r(v)| (SPEC [R9]), then covers what is left with a B.1 pass.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..logs import log
from ..world import Decomposition, World
from . import _cover, _kernels
from .incidence import Incidence
from .result import from_state


@njit(cache=True)
def _pick_max(values, cand, n_cand, key):
    """The candidate in ``cand[:n_cand]`` with the largest ``values``; ties: smallest ``key``."""
    best = cand[0]
    for i in range(1, n_cand):
        f = cand[i]
        if values[f] > values[best] or (values[f] == values[best] and key[f] < key[best]):
            best = f
    return best


@njit(cache=True)
def _greedy_landmark(k, cand, n_cand, c_mark, c_stamp, inc_arrays, in_u, cnt_u, scratch, key):
    """SPEC §2.4 with S = U: k features, each the candidate most seen in S, S shrinking to its area.

    ``cand[:n_cand]`` lists the candidate features, each with ``c_mark == c_stamp``.
    """
    adj_ptr, adj_idx, vis_ptr, vis_idx, feat_ptr, feat_idx = inc_arrays
    s_buf, cnt_s, touched = scratch
    landmark = np.empty(k, dtype=np.int32)
    f = _pick_max(cnt_u, cand, n_cand, key)
    landmark[0] = f
    c_mark[f] = c_stamp - 1  # taken: no longer a candidate
    n_s = 0
    for q in range(feat_ptr[f], feat_ptr[f + 1]):
        v = feat_idx[q]
        if in_u[v]:
            s_buf[n_s] = v
            n_s += 1
    for i in range(1, k):
        n_t = 0
        for j in range(n_s):
            v = s_buf[j]
            for q in range(vis_ptr[v], vis_ptr[v + 1]):
                g = vis_idx[q]
                if c_mark[g] == c_stamp:
                    if cnt_s[g] == 0:
                        touched[n_t] = g
                        n_t += 1
                    cnt_s[g] += 1
        f = _pick_max(cnt_s, touched, n_t, key)
        for j in range(n_t):
            cnt_s[touched[j]] = 0
        landmark[i] = f
        c_mark[f] = c_stamp - 1
        keep = 0
        for j in range(n_s):
            v = s_buf[j]
            if _kernels.contains(vis_idx, vis_ptr[v], vis_ptr[v + 1], f):
                s_buf[keep] = v
                keep += 1
        n_s = keep
    for f in landmark:
        c_mark[f] = c_stamp
    return landmark


@njit(cache=True)
def _region_of(landmark, inc_arrays, in_u, mark, stamp, queue):
    """R = CONNECTED_PART({v ∈ V : L ⊆ F_v}, U); also returns the number of components."""
    adj_ptr, adj_idx, vis_ptr, vis_idx, feat_ptr, feat_idx = inc_arrays
    members = _kernels.area_of(landmark, feat_ptr, feat_idx, vis_ptr, vis_idx)
    return _kernels.connected_part(members, in_u, adj_ptr, adj_idx, mark, stamp, queue)


@njit(cache=True)
def _b_loop(inc_arrays, k, delta, purge, state, key, stats):
    """B.x lines 2–13 from the current state (also C's final B.1 pass)."""
    vis_ptr, vis_idx, feat_ptr = inc_arrays[2], inc_arrays[3], inc_arrays[4]
    n = len(vis_ptr) - 1
    m = len(feat_ptr) - 1
    in_u, n_u, cnt_u = state[0], state[1], state[2]
    cand = np.arange(m).astype(np.int32)
    c_mark = np.zeros(m, dtype=np.int64)  # every feature is a candidate: stamp 0
    scratch = _scratch(n, m)
    mark = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int32)
    stamp = 0
    while n_u[0] > 0:
        landmark = _greedy_landmark(k, cand, m, c_mark, 0, inc_arrays, in_u, cnt_u, scratch, key)
        stamp += 3
        region, n_comp = _region_of(landmark, inc_arrays, in_u, mark, stamp, queue)
        stats[0] += 1
        if n_comp > 1:
            stats[1] += 1
        r, newly = _cover.accept(region, landmark, delta, vis_ptr, vis_idx, state)
        if r < 0:
            stats[2] += 1
        elif purge:
            stats[3] += _cover.purge(r, len(newly), vis_ptr, vis_idx, state)


def shrink_b(world: World, k: int, delta: int, rng: np.random.Generator,
             purge: bool) -> Decomposition:
    """Run B.1 (``purge=False``) or B.2 on a 0-instance."""
    inc = Incidence.from_world(world)
    in_u = inc.degrees >= k
    state = _cover.new_state(inc.n_poses, inc.n_features, in_u, inc.vis_ptr, inc.vis_idx)
    stats = np.zeros(4, dtype=np.int64)
    _b_loop(_arrays(inc), k, delta, purge, state, rng.permutation(inc.n_features), stats)
    _log("B.2" if purge else "B.1", stats)
    return from_state(state, in_u)


@njit(cache=True)
def _common_radius(inc_arrays, in_u0, k):
    """C's r (SPEC §2.5 line 2), by one-step intersections G_{ρ+1}(u) = ∩_{x ∈ N_1(u)} G_ρ(x).

    G_ρ(x) = ∩_{w ∈ N_ρ(x) ∩ U0} F_w; an empty index set stands for "all features" (flag).
    """
    adj_ptr, adj_idx, vis_ptr, vis_idx = inc_arrays[:4]
    n = len(adj_ptr) - 1
    n_u0 = 0
    for v in range(n):
        if in_u0[v]:
            n_u0 += 1
    ptr = np.zeros(n + 1, dtype=np.int64)
    everything = ~in_u0
    for v in range(n):
        ptr[v + 1] = ptr[v] + (vis_ptr[v + 1] - vis_ptr[v] if in_u0[v] else 0)
    idx = np.empty(ptr[n], dtype=np.int32)
    for v in range(n):
        if in_u0[v]:
            idx[ptr[v]:ptr[v + 1]] = vis_idx[vis_ptr[v]:vis_ptr[v + 1]]
    rho = 0
    source = np.empty(n, dtype=np.int64)
    while True:
        capacity = 0
        for u in range(n):  # smallest non-"all" set among N_1(u): the intersection starts there
            src = -1
            for e in range(adj_ptr[u], adj_ptr[u + 1] + 1):
                x = u if e == adj_ptr[u + 1] else adj_idx[e]
                if not everything[x] and (src < 0 or ptr[x + 1] - ptr[x] < ptr[src + 1] - ptr[src]):
                    src = x
            source[u] = src
            if src >= 0:
                capacity += ptr[src + 1] - ptr[src]
        new_ptr = np.zeros(n + 1, dtype=np.int64)
        new_idx = np.empty(capacity, dtype=np.int32)
        new_all = np.zeros(n, dtype=np.bool_)
        changed = False
        good = 0
        pos = 0
        for u in range(n):
            src = source[u]
            if src < 0:
                new_all[u] = True
                new_ptr[u + 1] = pos
                continue
            cnt = ptr[src + 1] - ptr[src]
            new_idx[pos:pos + cnt] = idx[ptr[src]:ptr[src + 1]]
            buf = new_idx[pos:pos + cnt]
            for e in range(adj_ptr[u], adj_ptr[u + 1] + 1):
                x = u if e == adj_ptr[u + 1] else adj_idx[e]
                if x != src and not everything[x]:
                    cnt = _kernels.intersect_into(buf, cnt, idx, ptr[x], ptr[x + 1])
            if everything[u] or cnt != ptr[u + 1] - ptr[u]:
                changed = True
            if in_u0[u] and cnt >= k:
                good += 1
            pos += cnt
            new_ptr[u + 1] = pos
        if 2 * good < n_u0:
            return rho
        rho += 1
        if not changed:
            return rho
        ptr, idx, everything = new_ptr, new_idx[:pos].copy(), new_all


@njit(cache=True)
def _c_main(inc_arrays, k, delta, phi, r, state, key, stats):
    """C lines 3–12: visit every pose, seed a region from its r-ball when U is dense there."""
    adj_ptr, adj_idx, vis_ptr, vis_idx, feat_ptr, feat_idx = inc_arrays
    n = len(adj_ptr) - 1
    m = len(feat_ptr) - 1
    in_u, n_u, cnt_u = state[0], state[1], state[2]
    ball_mark = np.full(n, -1, dtype=np.int64)
    ball = np.empty(n, dtype=np.int32)
    c_buf = np.empty(n, dtype=np.int32)
    c_mark = np.full(m, -1, dtype=np.int64)
    scratch = _scratch(n, m)
    mark = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int32)
    stamp = 0
    for v in range(n):
        if n_u[0] == 0:
            return
        n_ball = _kernels.ball_into(v, r, adj_ptr, adj_idx, ball_mark, v, ball)
        n_c = 0
        for i in range(n_ball):
            if in_u[ball[i]]:
                c_buf[n_c] = ball[i]
                n_c += 1
        if n_c == 0 or n_c < phi * n_ball:
            continue
        fc = _kernels.common_of(c_buf[:n_c], vis_ptr, vis_idx)
        if len(fc) < k:
            continue
        for f in fc:
            c_mark[f] = 2 * v + 1
        landmark = _greedy_landmark(k, fc, len(fc), c_mark, 2 * v + 1, inc_arrays, in_u, cnt_u,
                                    scratch, key)
        stamp += 3
        region, n_comp = _region_of(landmark, inc_arrays, in_u, mark, stamp, queue)
        stats[0] += 1
        if n_comp > 1:
            stats[1] += 1
        r_id, _ = _cover.accept(region, landmark, delta, vis_ptr, vis_idx, state)
        if r_id < 0:
            stats[2] += 1


def shrink_c(world: World, k: int, delta: int, rng: np.random.Generator,
             phi: float) -> Decomposition:
    """Run Algorithm C on a 0-instance."""
    inc = Incidence.from_world(world)
    in_u = inc.degrees >= k
    state = _cover.new_state(inc.n_poses, inc.n_features, in_u, inc.vis_ptr, inc.vis_idx)
    stats = np.zeros(4, dtype=np.int64)
    arrays = _arrays(inc)
    r = int(_common_radius(arrays, in_u, k)) if in_u.any() else 0
    key = rng.permutation(inc.n_features)
    _c_main(arrays, k, delta, float(phi), r, state, key, stats)
    _b_loop(arrays, k, delta, False, state, key, stats)
    _log(f"C (r={r})", stats)
    return from_state(state, in_u)


@njit(cache=True)
def _scratch(n, m):
    """Buffers of :func:`_greedy_landmark`: S, per-feature counts over S, touched features."""
    return np.empty(n, dtype=np.int32), np.zeros(m, dtype=np.int64), np.empty(m, dtype=np.int32)


def _arrays(inc: Incidence) -> tuple:
    return (inc.adj_ptr, inc.adj_idx, inc.vis_ptr, inc.vis_idx, inc.feat_ptr, inc.feat_idx)


def _log(name: str, stats: np.ndarray) -> None:
    log.info("%s: %d candidate regions, %d from a disconnected feature intersection (kept the "
             "component with most unassigned poses), %d rejected by the hole rule, %d purged",
             name, *(int(x) for x in stats))
