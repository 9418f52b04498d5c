"""SC+LS: set cover by hardest-pose-first beam search, then local search over the region pool.

Our algorithm (not the thesis's) for the same problem on the reduced 0-instance: connected regions
with k common features, the k-coverable poses V_k to cover, and the δ hole rule. Three phases:

1. Greedy cover, hardest pose first, run once per hardness exponent p in ``powers``. The uncovered
   pose v seeing the fewest features (ties in a random order drawn from the Generator) has the
   fewest regions that could cover it, so it is served first, by the best region *containing v*:
   a beam search over landmarks L ⊆ F_v. Level 1 keeps the ``beam`` features of F_v with the
   most target weight; each level extends every kept L by the ``beam`` features with the most
   weight among the target poses that see L and keeps the ``beam`` best sets. Each final L is
   scored exactly on the connected component of {u : L ⊆ F_u} containing v (a valid region by
   construction). Poses weigh 1 / (|F_u| - k + 1)^p: covering a pose that few regions can cover
   is worth more than covering one that any later region will. Unlike B.x, which shrinks all of
   U at once and only then splits the area into components, the choice sees connectivity, and
   fringe poses do not end up needing many small gap-filling regions late. Every finalist of
   every search goes into a pool of valid regions; each run's cover is made minimal (SPEC §2.6)
   and the smallest one is kept.
2. Pool search: add a pool region to the cover when it makes at least two cover regions
   redundant, and drop those (smallest first), until a sweep finds no such move (at most
   ``passes`` sweeps). Each move saves at least one region and never uncovers a pose. Pooling the
   alternatives of several runs lets the cover combine their best parts.
3. Hole rule. The thesis accepts a region only if it covers more than δ poses that nothing else
   covers ([D0] §5.5). Applied to the final cover: repeatedly drop the region that uniquely covers
   fewest poses (ties: smaller, then later pool id) while that number is ≤ δ; its uniquely covered
   poses become one hole group, certified by the dropped region and its landmark (a component of
   the area of k features that holds them, as ``check`` requires). A second pool search follows.
   With δ = 0 the cover of V_k is complete.

The whole run is deterministic given the Generator (no time limits).
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.typed import List

from ..world import Decomposition, World
from . import _cover, _kernels
from .incidence import Incidence, flatten

_I32 = types.int32[::1]


def _workspace(n: int, m: int, k: int, beam: int) -> tuple:
    """Scratch arrays of :func:`_best_region`, allocated once per run."""
    return (
        np.full(m, -1, dtype=np.int64),           # 0 candidate-feature stamp
        np.zeros(m, dtype=np.float64),            # 1 per-feature target weight
        np.empty(m, dtype=np.int32),              # 2 touched features
        np.empty((beam, n), dtype=np.int32),      # 3 target poses of each kept landmark
        np.empty((beam, n), dtype=np.int32),      # 4 ... of the next level
        np.zeros(beam, dtype=np.int64),           # 5 their sizes
        np.zeros(beam, dtype=np.int64),           # 6 ... of the next level
        np.empty((beam, k), dtype=np.int32),      # 7 kept landmarks
        np.empty((beam, k), dtype=np.int32),      # 8 ... of the next level
        np.empty((beam * beam, 3), dtype=np.float64),  # 9 children: (score, parent, feature)
        np.full(n, -1, dtype=np.int64),           # 10 pose stamp
        np.empty(n, dtype=np.int32),              # 11 BFS queue
        np.zeros(2, dtype=np.int64),              # 12 running stamps (features, poses)
    )


@njit(cache=True)
def _component_of(v, landmark, arrays, ws):
    """The component containing v of {u : landmark ⊆ F_u} (v must see the landmark), sorted."""
    adj_ptr, adj_idx, vis_ptr, vis_idx = arrays[0], arrays[1], arrays[2], arrays[3]
    mark, queue, stamps = ws[10], ws[11], ws[12]
    stamps[1] += 2
    seen = stamps[1]
    mark[v] = seen
    queue[0] = v
    head, tail = 0, 1
    while head < tail:
        u = queue[head]
        head += 1
        for e in range(adj_ptr[u], adj_ptr[u + 1]):
            w = adj_idx[e]
            if mark[w] == seen or mark[w] == seen + 1:
                continue
            ok = True
            for f in landmark:
                if not _kernels.contains(vis_idx, vis_ptr[w], vis_ptr[w + 1], f):
                    ok = False
                    break
            if ok:
                mark[w] = seen
                queue[tail] = w
                tail += 1
            else:
                mark[w] = seen + 1  # tested, outside
    return np.sort(queue[:tail])


@njit(cache=True)
def _better(score, key, best_score, best_key):
    return score > best_score or (score == best_score and key < best_key)


@njit(cache=True)
def _best_region(v, k, beam, arrays, target, weight, cnt_t, key, ws):
    """Beam search (module docstring, phase 1) for the region containing v that covers most
    target weight; ``cnt_t[f]`` = weight of A_f ∩ target.

    Returns (index of the best finalist, the finalists' landmarks, their regions).
    """
    vis_ptr, vis_idx = arrays[2], arrays[3]
    fmark, cnt, touched = ws[0], ws[1], ws[2]
    s_buf, s_next, s_len, s_len_next, lm, lm_next, children = ws[3:10]
    stamps = ws[12]
    stamps[0] += 1
    fs = stamps[0]
    cand = vis_idx[vis_ptr[v]:vis_ptr[v + 1]]
    for f in cand:
        fmark[f] = fs
    n_keep = min(beam, len(cand))
    for b in range(n_keep):  # level 1: the n_keep features most seen in the target
        best = -1
        for f in cand:
            if fmark[f] == fs and (best < 0 or _better(cnt_t[f], key[f], cnt_t[best], key[best])):
                best = f
        fmark[best] = fs - 1  # taken for now
        lm[b, 0] = best
        size = 0
        for q in range(arrays[4][best], arrays[4][best + 1]):
            w = arrays[5][q]
            if target[w]:
                s_buf[b, size] = w
                size += 1
        s_len[b] = size
    for b in range(n_keep):
        fmark[lm[b, 0]] = fs
    for level in range(1, k):
        n_child = 0
        for b in range(n_keep):
            n_t = 0
            for j in range(s_len[b]):
                w = s_buf[b, j]
                for q in range(vis_ptr[w], vis_ptr[w + 1]):
                    g = vis_idx[q]
                    if fmark[g] == fs:
                        if cnt[g] == 0:
                            touched[n_t] = g
                            n_t += 1
                        cnt[g] += weight[w]
            for i in range(level):
                cnt[lm[b, i]] = 0
            for _ in range(beam):
                best = -1
                for i in range(n_t):
                    g = touched[i]
                    if cnt[g] > 0 and (best < 0 or _better(cnt[g], key[g], cnt[best], key[best])):
                        best = g
                if best < 0:
                    break
                children[n_child, 0] = cnt[best]
                children[n_child, 1] = b
                children[n_child, 2] = best
                n_child += 1
                cnt[best] = 0
            for i in range(n_t):
                cnt[touched[i]] = 0
        order = np.argsort(-children[:n_child, 0], kind="mergesort")
        n_next = 0
        for c in order:
            b, g = int(children[c, 1]), int(children[c, 2])
            dup = False
            for j in range(n_next):  # same feature set reached from another parent
                same = 0
                for i in range(level + 1):
                    x = lm_next[j, i]
                    for i2 in range(level):
                        if lm[b, i2] == x:
                            same += 1
                            break
                    if x == g:
                        same += 1
                if same == level + 1:
                    dup = True
                    break
            if dup:
                continue
            lm_next[n_next, :level] = lm[b, :level]
            lm_next[n_next, level] = g
            size = 0
            for j in range(s_len[b]):
                w = s_buf[b, j]
                if _kernels.contains(vis_idx, vis_ptr[w], vis_ptr[w + 1], g):
                    s_next[n_next, size] = w
                    size += 1
            s_len_next[n_next] = size
            n_next += 1
            if n_next == beam:
                break
        s_buf, s_next = s_next, s_buf
        s_len, s_len_next = s_len_next, s_len
        lm, lm_next = lm_next, lm
        n_keep = n_next
    best, best_gain, best_size = 0, -1.0, -1
    landmarks = np.empty((n_keep, k), dtype=np.int32)
    regions = List.empty_list(_I32)
    for b in range(n_keep):
        landmarks[b] = np.sort(lm[b, :k])
        region = _component_of(v, landmarks[b], arrays, ws)
        regions.append(region)
        gain = 0.0
        for w in region:
            if target[w]:
                gain += weight[w]
        if gain > best_gain or (gain == best_gain and len(region) > best_size):
            best, best_gain, best_size = b, gain, len(region)
    return best, landmarks, regions


@njit(cache=True)
def _greedy(k, beam, arrays, target, weight, seeds, key, ws, pool_lm, pool_reg):
    """Phase 1: cover the poses of ``target`` (cleared as they get covered), hardest seed first.

    ``seeds`` lists the target poses in seed order. Every beam finalist is appended to the pool;
    returns the pool ids of the chosen regions.
    """
    vis_ptr, vis_idx = arrays[2], arrays[3]
    m = len(arrays[4]) - 1
    cnt_t = np.zeros(m, dtype=np.float64)
    left = 0
    for v in seeds:
        left += 1
        for q in range(vis_ptr[v], vis_ptr[v + 1]):
            cnt_t[vis_idx[q]] += weight[v]
    chosen = List.empty_list(types.int64)
    nxt = 0
    while left > 0:
        while not target[seeds[nxt]]:
            nxt += 1
        best, landmarks, regions = _best_region(seeds[nxt], k, beam, arrays, target, weight, cnt_t,
                                                key, ws)
        chosen.append(len(pool_reg) + best)
        for b in range(len(regions)):
            pool_lm.append(landmarks[b].copy())
            pool_reg.append(regions[b])
        for w in regions[best]:
            if target[w]:
                target[w] = False
                left -= 1
                for q in range(vis_ptr[w], vis_ptr[w + 1]):
                    cnt_t[vis_idx[q]] -= weight[w]
    return chosen


@njit(cache=True)
def _pool_search(pool_reg, in_sol, n, passes):
    """Phase 2: add one pool region, drop ≥ 2 solution regions it makes redundant; returns the
    number of regions saved. Only poses already covered count, so coverage never shrinks."""
    d = len(pool_reg)
    sizes = np.empty(d, dtype=np.int64)
    for c in range(d):
        sizes[c] = len(pool_reg[c])
    ptr = np.zeros(d + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(sizes)
    flat = np.empty(ptr[d], dtype=np.int32)
    for c in range(d):
        flat[ptr[c]:ptr[c + 1]] = pool_reg[c]
    inc_ptr, inc_idx = _kernels.transpose(ptr, flat, n)
    cover = np.zeros(n, dtype=np.int64)
    for c in range(d):
        if in_sol[c]:
            for v in pool_reg[c]:
                cover[v] += 1
    near_mark = np.full(d, -1, dtype=np.int64)
    near = np.empty(d, dtype=np.int64)
    removed = np.empty(d, dtype=np.int64)
    order = np.argsort(-sizes, kind="mergesort")
    saved = 0
    for _ in range(passes):
        improved = False
        for c in order:
            if in_sol[c]:
                continue
            n_near = 0
            for v in pool_reg[c]:
                cover[v] += 1
                for q in range(inc_ptr[v], inc_ptr[v + 1]):
                    r = inc_idx[q]
                    if in_sol[r] and near_mark[r] != c:
                        near_mark[r] = c
                        near[n_near] = r
                        n_near += 1
            cand = near[:n_near][np.argsort(sizes[near[:n_near]], kind="mergesort")]
            n_rem = 0
            for r in cand:
                redundant = True
                for v in pool_reg[r]:
                    if cover[v] < 2:
                        redundant = False
                        break
                if redundant:
                    for v in pool_reg[r]:
                        cover[v] -= 1
                    removed[n_rem] = r
                    n_rem += 1
            if n_rem >= 2:
                in_sol[c] = True
                for i in range(n_rem):
                    in_sol[removed[i]] = False
                saved += n_rem - 1
                improved = True
            else:
                for i in range(n_rem):
                    for v in pool_reg[removed[i]]:
                        cover[v] += 1
                for v in pool_reg[c]:
                    cover[v] -= 1
        if not improved:
            break
    return saved


@njit(cache=True)
def _hole_rule(pool_reg, in_sol, delta, n, hole_of):
    """Phase 3: drop solution regions uniquely covering ≤ δ poses, fewest first (ties: smaller,
    then the later pool id); ``hole_of[v]`` gets the dropped region that v was unique to."""
    cover = np.zeros(n, dtype=np.int64)
    ids = np.flatnonzero(in_sol)
    for r in ids:
        for v in pool_reg[r]:
            cover[v] += 1
    while True:
        best, best_u = -1, 0
        for r in ids:
            if not in_sol[r]:
                continue
            u = 0
            for v in pool_reg[r]:
                if cover[v] == 1:
                    u += 1
            if (best < 0 or u < best_u
                    or (u == best_u and len(pool_reg[r]) <= len(pool_reg[best]))):
                best, best_u = r, u
        if best < 0 or best_u > delta:
            return
        in_sol[best] = False
        for v in pool_reg[best]:
            if cover[v] == 1:
                hole_of[v] = best
            cover[v] -= 1


def sc_ls(world: World, k: int, delta: int, rng: np.random.Generator, beam: int = 4,
          powers: tuple[float, ...] = (2.0, 3.0), passes: int = 10) -> Decomposition:
    """Run SC+LS on a 0-instance (module docstring).

    beam: landmarks kept per level of the search; powers: one greedy run per hardness exponent;
    passes: cap on the pool-search sweeps (each after the first runs only if one improved).
    """
    inc = Incidence.from_world(world)
    n, m = inc.n_poses, inc.n_features
    arrays = (inc.adj_ptr, inc.adj_idx, inc.vis_ptr, inc.vis_idx, inc.feat_ptr, inc.feat_idx)
    deg = inc.degrees
    need = np.flatnonzero(deg >= k).astype(np.int32)
    if len(need) == 0:
        return Decomposition([], [])
    ws = _workspace(n, m, k, beam)
    target = np.zeros(n, dtype=bool)
    pool_lm, pool_reg = List.empty_list(_I32), List.empty_list(_I32)
    best: np.ndarray | None = None
    for power in powers:
        pose_key, key = rng.permutation(n), rng.permutation(m)
        seeds = need[np.lexsort((pose_key[need], deg[need]))]
        weight = 1.0 / np.maximum(deg - k + 1, 1).astype(np.float64) ** power
        target[seeds] = True
        chosen = np.asarray(_greedy(k, beam, arrays, target, weight, seeds, key, ws, pool_lm, pool_reg))
        ptr, flat = flatten([pool_reg[c] for c in chosen])
        chosen = chosen[_cover.eliminate(ptr, flat, n)]
        if best is None or len(chosen) < len(best):
            best = chosen
    in_sol = np.zeros(len(pool_reg), dtype=bool)
    in_sol[best] = True
    _pool_search(pool_reg, in_sol, n, passes)
    holes, hole_features = [], []
    if delta > 0:
        hole_of = np.full(n, -1, dtype=np.int64)
        _hole_rule(pool_reg, in_sol, delta, n, hole_of)
        _pool_search(pool_reg, in_sol, n, passes)
        uncovered = np.ones(n, dtype=bool)
        for c in np.flatnonzero(in_sol):
            uncovered[pool_reg[c]] = False
        open_ = np.flatnonzero(uncovered & (hole_of >= 0))
        for r in np.unique(hole_of[open_]):
            holes.append(open_[hole_of[open_] == r].astype(np.int64))
            hole_features.append(np.asarray(pool_lm[r], dtype=np.int64))
    keep = np.flatnonzero(in_sol)
    return Decomposition([np.asarray(pool_reg[c], dtype=np.int64) for c in keep],
                         [np.asarray(pool_lm[c], dtype=np.int64) for c in keep], holes, hole_features)
