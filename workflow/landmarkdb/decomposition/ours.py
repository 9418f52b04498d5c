"""SC+LS: greedy set cover by beam search over landmarks, then local search over the pool of regions
the searches produced.

Our algorithm (not the thesis's) for the same problem on the reduced 0-instance: connected regions
with k common features, the k-coverable poses V_k to cover, and the δ hole rule as the thesis's
ACCEPT applies it ([D0] §5.5, SPEC §2.7, [R6]): a region is kept only if it covers more than δ
poses that are neither covered by another region nor already holes, and the poses that only a
rejected region would cover become one hole group, certified by that region and its landmark.

Candidates come from one beam search (``_beam``). Level 1 keeps the ``beam`` features with the most
target weight; each level extends every kept landmark L by the ``beam`` features with the most
weight among the target poses that see L and keeps the ``beam`` best sets; each final L is scored
exactly on a connected component of {u : L ⊆ F_u}, a valid region by construction. Seeded at a
pose v, features come from F_v and the component is v's; unseeded, features come from all of F and
the component is the one with the most target weight. Every finalist goes into a pool.

1. Greedy construction, by δ:
   * δ = 0 (complete cover): hardest pose first, once per hardness exponent p in ``powers``. The
     uncovered pose seeing the fewest features has the fewest regions that could cover it, so it
     is served first, by the seeded search from it; poses weigh 1 / (|F_u| - k + 1)^p, so fringe
     poses do not end up needing many small gap-filling regions late.
   * δ > 0: largest region first (unseeded search, weight 1), every candidate passing ACCEPT. Now
     the bulk decides the count: the fringe poses that only small regions reach are the ones the
     rule rejects, and serving them first would shape regions around future holes.
   Each run's cover is made minimal (SPEC §2.6); the run with the fewest regions is kept.
2. Local search (``_local_search``), two moves: *drop* a region uniquely covering ≤ δ poses
   (fewest first; ties: smaller, then later pool id), its uniquely covered poses becoming a hole
   group it certifies (at δ = 0: only redundant regions); *exchange*: add one pool region, drop the
   regions it meets that now uniquely cover ≤ δ poses (smallest first), and keep the move if it
   drops at least two, or one while covering more poses than that one loses (a swap that only
   raises coverage). A dropped region loses ≤ δ poses, what the rule lets it lose; at δ = 0 no
   move loses a pose. Sweeps over the pool, largest region first, repeat while a move succeeds
   (at most ``passes``).
3. Regeneration (δ > 0): one seeded search per weak region (one uniquely covering ≤ ``weak``·δ
   poses), from its unique pose seeing most features, targeting the poses that weak regions alone
   cover; then the local search again. A region reaching the unique poses of two weak regions lets
   an exchange drop both.

Every kept region uniquely covers more than δ poses. Deterministic given the Generator.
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
    """Scratch arrays of :func:`_beam`, allocated once per run."""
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
        np.arange(m, dtype=np.int32),             # 13 all features (unseeded candidates)
        np.empty(beam, dtype=np.int32),           # 14 level-1 features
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
def _heaviest_component(landmark, arrays, target, weight, ws):
    """The component of {u : landmark ⊆ F_u} with the most target weight (ties: larger, then the
    one with the smallest pose), sorted; the landmark must be seen by some pose."""
    adj_ptr, adj_idx, vis_ptr, vis_idx, feat_ptr, feat_idx = arrays
    mark, queue, stamps = ws[10], ws[11], ws[12]
    members = _kernels.area_of(landmark, feat_ptr, feat_idx, vis_ptr, vis_idx)
    stamps[1] += 2
    starts = _kernels.label_components(members, adj_ptr, adj_idx, mark, stamps[1], queue)
    best, best_w, best_size = 0, -1.0, -1
    for c in range(len(starts) - 1):
        w = 0.0
        for i in range(starts[c], starts[c + 1]):
            if target[queue[i]]:
                w += weight[queue[i]]
        size = starts[c + 1] - starts[c]
        if w > best_w or (w == best_w and size > best_size):
            best, best_w, best_size = c, w, size
    return np.sort(queue[starts[best]:starts[best + 1]])


@njit(cache=True)
def _better(score, key, best_score, best_key):
    return score > best_score or (score == best_score and key < best_key)


@njit(cache=True)
def _top_features(cand, cnt_t, key, beam, top):
    """The (up to) ``beam`` features of ``cand`` with positive ``cnt_t``, best first (ties:
    smaller key), into ``top``; returns how many."""
    n_top = 0
    for f in cand:
        if cnt_t[f] <= 0 or (n_top == beam and not _better(cnt_t[f], key[f], cnt_t[top[n_top - 1]],
                                                             key[top[n_top - 1]])):
            continue
        i = min(n_top, beam - 1)
        while i > 0 and _better(cnt_t[f], key[f], cnt_t[top[i - 1]], key[top[i - 1]]):
            top[i] = top[i - 1]
            i -= 1
        top[i] = f
        n_top = min(n_top + 1, beam)
    return n_top


@njit(cache=True)
def _beam(v, k, beam, arrays, target, weight, cnt_t, key, ws):
    """Beam search (module docstring) for the region that covers most target weight, containing
    pose v (v >= 0) or anywhere (v < 0); ``cnt_t[f]`` = weight of A_f ∩ target.

    Returns (index of the best finalist, the finalists' landmarks, their regions).
    """
    vis_ptr, vis_idx, feat_ptr, feat_idx = arrays[2], arrays[3], arrays[4], arrays[5]
    fmark, cnt, touched = ws[0], ws[1], ws[2]
    s_buf, s_next, s_len, s_len_next, lm, lm_next, children = ws[3:10]
    stamps = ws[12]
    stamps[0] += 1
    fs = stamps[0]  # seeded: fmark == fs marks the candidate features F_v
    seeded = v >= 0
    cand = vis_idx[vis_ptr[v]:vis_ptr[v + 1]] if seeded else ws[13]
    if seeded:
        for f in cand:
            fmark[f] = fs
    top = ws[14]
    n_keep = _top_features(cand, cnt_t, key, beam, top)  # level 1
    for b in range(n_keep):
        lm[b, 0] = top[b]
        size = 0
        for q in range(feat_ptr[top[b]], feat_ptr[top[b] + 1]):
            w = feat_idx[q]
            if target[w]:
                s_buf[b, size] = w
                size += 1
        s_len[b] = size
    for level in range(1, k):
        n_child = 0
        for b in range(n_keep):
            n_t = 0
            for j in range(s_len[b]):
                w = s_buf[b, j]
                for q in range(vis_ptr[w], vis_ptr[w + 1]):
                    g = vis_idx[q]
                    if not seeded or fmark[g] == fs:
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
        if seeded:
            region = _component_of(v, landmarks[b], arrays, ws)
        else:
            region = _heaviest_component(landmarks[b], arrays, target, weight, ws)
        regions.append(region)
        gain = 0.0
        for w in region:
            if target[w]:
                gain += weight[w]
        if gain > best_gain or (gain == best_gain and len(region) > best_size):
            best, best_gain, best_size = b, gain, len(region)
    return best, landmarks, regions


@njit(cache=True)
def _greedy(k, beam, delta, arrays, target, weight, seeds, key, ws, pool_lm, pool_reg, hole_of):
    """Phase 1: offer regions to ACCEPT until no pose of ``target`` is left (cleared as poses get
    covered or become holes).

    ``seeds`` lists the target poses in seed order, or is empty for unseeded searches. Every beam
    finalist is appended to the pool; the target poses of a rejected region get its pool id in
    ``hole_of``. Returns the pool ids of the accepted regions.
    """
    vis_ptr, vis_idx = arrays[2], arrays[3]
    m = len(arrays[4]) - 1
    cnt_t = np.zeros(m, dtype=np.float64)
    left = 0
    for v in seeds.astype(np.int64) if len(seeds) else np.flatnonzero(target):
        left += 1
        for q in range(vis_ptr[v], vis_ptr[v + 1]):
            cnt_t[vis_idx[q]] += weight[v]
    chosen = List.empty_list(types.int64)
    nxt = 0
    while left > 0:
        v = -1
        if len(seeds):
            while not target[seeds[nxt]]:
                nxt += 1
            v = seeds[nxt]
        best, landmarks, regions = _beam(v, k, beam, arrays, target, weight, cnt_t, key, ws)
        r = len(pool_reg) + best
        for b in range(len(regions)):
            pool_lm.append(landmarks[b].copy())
            pool_reg.append(regions[b])
        newly = 0
        for w in regions[best]:
            if target[w]:
                newly += 1
        accepted = newly > delta
        if accepted:
            chosen.append(r)
        for w in regions[best]:
            if target[w]:
                target[w] = False
                left -= 1
                if not accepted:
                    hole_of[w] = r
                for q in range(vis_ptr[w], vis_ptr[w + 1]):
                    cnt_t[vis_idx[q]] -= weight[w]
    return chosen


@njit(cache=True)
def _add(c, pool_reg, cover, owner, uniq):
    """Put pool region c into the cover; ``owner[v]`` (XOR of the covering ids) names the only
    region covering v when ``cover[v] == 1``; ``uniq[r]`` counts the poses only r covers."""
    for v in pool_reg[c]:
        if cover[v] == 1:
            uniq[owner[v]] -= 1
        cover[v] += 1
        owner[v] ^= c
    u = 0
    for v in pool_reg[c]:
        if cover[v] == 1:
            u += 1
    uniq[c] = u


@njit(cache=True)
def _remove(c, pool_reg, cover, owner, uniq, lost, n_lost):
    """Take pool region c out of the cover; appends the poses left uncovered to ``lost``."""
    for v in pool_reg[c]:
        cover[v] -= 1
        owner[v] ^= c
        if cover[v] == 1:
            uniq[owner[v]] += 1
        elif cover[v] == 0:
            lost[n_lost] = v
            n_lost += 1
    uniq[c] = 0
    return n_lost


@njit(cache=True)
def _drop_weak(pool_reg, in_sol, delta, cover, owner, uniq, hole_of, lost):
    """The drop move until no region uniquely covers ≤ δ poses; returns the number dropped."""
    ids = np.flatnonzero(in_sol)
    dropped = 0
    while True:
        best = -1
        for r in ids:
            if in_sol[r] and (best < 0 or uniq[r] < uniq[best] or (
                    uniq[r] == uniq[best] and len(pool_reg[r]) <= len(pool_reg[best]))):
                best = r
        if best < 0 or uniq[best] > delta:
            return dropped
        in_sol[best] = False
        for i in range(_remove(best, pool_reg, cover, owner, uniq, lost, 0)):
            hole_of[lost[i]] = best
        dropped += 1


@njit(cache=True)
def _local_search(pool_reg, in_sol, n, delta, passes, hole_of):
    """Phase 2 (module docstring) on the cover ``in_sol`` over the pool; the poses a move leaves
    uncovered get the dropped region's pool id in ``hole_of``. Returns the regions saved.

    Only regions whose unique poses pool region c covers all but ≤ δ of can drop when c is added
    (dropping others only adds unique poses), so each candidate is screened by counting, per
    unique owner, the unique poses it covers.
    """
    d = len(pool_reg)
    sizes = np.empty(d, dtype=np.int64)
    for c in range(d):
        sizes[c] = len(pool_reg[c])
    cover = np.zeros(n, dtype=np.int64)
    owner = np.zeros(n, dtype=np.int64)
    uniq = np.zeros(d, dtype=np.int64)
    for c in np.flatnonzero(in_sol):
        _add(c, pool_reg, cover, owner, uniq)
    lost = np.empty(n, dtype=np.int32)
    lost_by = np.empty(n, dtype=np.int64)
    hits = np.zeros(d, dtype=np.int64)
    near = np.empty(d, dtype=np.int64)
    removed = np.empty(d, dtype=np.int64)
    order = np.argsort(-sizes, kind="mergesort")
    saved = _drop_weak(pool_reg, in_sol, delta, cover, owner, uniq, hole_of, lost)
    for _ in range(passes):
        improved = False
        for c in order:
            if in_sol[c]:
                continue
            n_near = 0
            gain = 0
            for v in pool_reg[c]:
                if cover[v] == 0:
                    gain += 1
                if cover[v] == 1:
                    r = owner[v]
                    if hits[r] == 0:
                        near[n_near] = r
                        n_near += 1
                    hits[r] += 1
            n_cand = 0
            for i in range(n_near):
                r = near[i]
                if uniq[r] - hits[r] <= delta:
                    near[n_cand] = r
                    n_cand += 1
                hits[r] = 0
            if n_cand < (1 if gain > 0 else 2):
                continue
            _add(c, pool_reg, cover, owner, uniq)
            n_rem, n_lost = 0, 0
            for r in near[:n_cand][np.argsort(sizes[near[:n_cand]], kind="mergesort")]:
                if uniq[r] <= delta:
                    start = n_lost
                    n_lost = _remove(r, pool_reg, cover, owner, uniq, lost, n_lost)
                    lost_by[start:n_lost] = r
                    in_sol[r] = False
                    removed[n_rem] = r
                    n_rem += 1
            if n_rem >= 2 or (n_rem == 1 and gain > n_lost):
                in_sol[c] = True
                for i in range(n_lost):
                    hole_of[lost[i]] = lost_by[i]
                saved += n_rem - 1 + _drop_weak(pool_reg, in_sol, delta, cover, owner, uniq,
                                                hole_of, lost)  # c itself may now be weak
                improved = True
            else:
                for i in range(n_rem - 1, -1, -1):
                    _add(removed[i], pool_reg, cover, owner, uniq)
                    in_sol[removed[i]] = True
                _remove(c, pool_reg, cover, owner, uniq, lost, 0)
        if not improved:
            break
    return saved


@njit(cache=True)
def _regenerate(k, beam, limit, arrays, in_sol, key, ws, pool_lm, pool_reg):
    """Phase 3: append to the pool the finalists of one seeded search per weak region (uniquely
    covering ≤ ``limit`` poses), seeded at its unique pose seeing most features (ties: smaller
    id), targeting the poses weak regions alone cover."""
    n = len(arrays[0]) - 1
    m = len(arrays[4]) - 1
    vis_ptr, vis_idx = arrays[2], arrays[3]
    d = len(pool_reg)
    cover = np.zeros(n, dtype=np.int64)
    owner = np.zeros(n, dtype=np.int64)
    uniq = np.zeros(d, dtype=np.int64)
    sol = np.flatnonzero(in_sol)
    for c in sol:
        _add(c, pool_reg, cover, owner, uniq)
    target = np.zeros(n, dtype=np.bool_)
    seeds = List.empty_list(types.int64)
    for c in sol:
        if uniq[c] > limit:
            continue
        seed, seed_deg = -1, -1
        for v in pool_reg[c]:
            if cover[v] == 1:
                target[v] = True
                if vis_ptr[v + 1] - vis_ptr[v] > seed_deg:
                    seed, seed_deg = v, vis_ptr[v + 1] - vis_ptr[v]
        if seed >= 0:
            seeds.append(seed)
    weight = np.ones(n, dtype=np.float64)
    cnt_t = np.zeros(m, dtype=np.float64)
    for v in np.flatnonzero(target):
        for q in range(vis_ptr[v], vis_ptr[v + 1]):
            cnt_t[vis_idx[q]] += 1.0
    for v in seeds:
        _, landmarks, regions = _beam(v, k, beam, arrays, target, weight, cnt_t, key, ws)
        for b in range(len(regions)):
            pool_lm.append(landmarks[b].copy())
            pool_reg.append(regions[b])


def sc_ls(world: World, k: int, delta: int, rng: np.random.Generator, beam: int = 5,
          powers: tuple[float, ...] = (2.0, 3.0), passes: int = 10, weak: int = 5) -> Decomposition:
    """Run SC+LS on a 0-instance (module docstring).

    beam: landmarks kept per level of the search; powers: one hardest-first run per hardness
    exponent (δ = 0); passes: cap on the local-search sweeps; weak: regions uniquely covering at
    most weak·δ poses get a regeneration search (δ > 0; 0 = none).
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
    best: tuple[np.ndarray, np.ndarray] | None = None
    for power in powers if delta == 0 else (None,):
        if power is None:  # largest region first
            key = rng.permutation(m)
            seeds = np.zeros(0, dtype=np.int32)
            weight = np.ones(n, dtype=np.float64)
        else:  # hardest pose first
            pose_key, key = rng.permutation(n), rng.permutation(m)
            seeds = need[np.lexsort((pose_key[need], deg[need]))]
            weight = 1.0 / np.maximum(deg - k + 1, 1).astype(np.float64) ** power
        target[need] = True
        hole_of = np.full(n, -1, dtype=np.int64)
        chosen = np.asarray(_greedy(k, beam, delta, arrays, target, weight, seeds, key, ws,
                                    pool_lm, pool_reg, hole_of), dtype=np.int64)
        if len(chosen):
            chosen = chosen[_cover.eliminate(*flatten([pool_reg[c] for c in chosen]), n)]
        if best is None or len(chosen) < len(best[0]):
            best = chosen, hole_of
    chosen, hole_of = best
    in_sol = np.zeros(len(pool_reg), dtype=bool)
    in_sol[chosen] = True
    _local_search(pool_reg, in_sol, n, delta, passes, hole_of)
    if delta > 0 and weak > 0:
        _regenerate(k, beam, weak * delta, arrays, in_sol, key, ws, pool_lm, pool_reg)
        in_sol = np.r_[in_sol, np.zeros(len(pool_reg) - len(in_sol), dtype=bool)]
        _local_search(pool_reg, in_sol, n, delta, passes, hole_of)
    return _decomposition(pool_reg, pool_lm, in_sol, hole_of, need)


def _decomposition(pool_reg, pool_lm, in_sol: np.ndarray, hole_of: np.ndarray,
                   need: np.ndarray) -> Decomposition:
    """The kept regions (pool order) and, per certifying pool region, its uncovered poses."""
    keep = np.flatnonzero(in_sol)
    uncovered = np.zeros(len(hole_of), dtype=bool)
    uncovered[need] = True
    for c in keep:
        uncovered[pool_reg[c]] = False
    open_ = np.flatnonzero(uncovered)
    if (hole_of[open_] < 0).any():
        raise RuntimeError("internal: an uncovered k-coverable pose has no certifying region")
    groups = np.unique(hole_of[open_])
    return Decomposition([np.asarray(pool_reg[c], dtype=np.int64) for c in keep],
                         [np.asarray(pool_lm[c], dtype=np.int64) for c in keep],
                         [open_[hole_of[open_] == g].astype(np.int64) for g in groups],
                         [np.asarray(pool_lm[g], dtype=np.int64) for g in groups])
