"""SC+LS: set cover by hardest-pose-first beam search, improved by large-neighbourhood search.

Our algorithm (not the thesis's) for the same problem on the reduced 0-instance: connected regions
with k common features, the k-coverable poses V_k to cover, the δ hole rule. Three phases:

1. Greedy cover, hardest pose first. The uncovered pose v seeing the fewest features (ties in a
   random order drawn once from the Generator) is the one with fewest regions that could cover
   it, so it is served first, by the best region *containing v*: a beam search over landmarks
   L ⊆ F_v. Level 1 keeps the ``beam`` features of F_v seen by most target poses; each level
   extends every kept L by the ``beam`` features seen by most target poses that see L, keeping
   the ``beam`` best sets. Each final L is scored exactly: the connected component of
   {u : L ⊆ F_u} that contains v (a valid region by construction), by the number of target
   poses it covers. Unlike B.x, which shrinks all of U at once and only then splits the area
   into components, the choice sees connectivity and serves poses that would otherwise need
   small gap-filling regions late.
2. Large-neighbourhood search. For each region r (smallest first): take r and every region that
   shares a pose with r, collect X, the poses that only these regions cover, and cover X again
   with phase 1's greedy restricted to X (new regions may reach outside X). The replacement is
   kept if it needs fewer regions. Passes repeat until one finds no improvement (at most
   ``passes``). Every accepted move lowers the count, so the search terminates; the cover of
   V_k stays complete.
3. Hole rule. With δ > 0 the thesis accepts a region only if it covers more than δ poses that
   nothing else covers ([D0] §5.5). Applied to the final cover: repeatedly drop the region that
   uniquely covers fewest poses (ties: smaller, then later) while that number is ≤ δ; its
   uniquely covered poses become one hole group, certified by the dropped region and its
   landmark (a component of the area of k features holding them; see ``check``).

The result is minimal (phase 2 ends with redundancy elimination: no region can be dropped
without uncovering a pose, or, with δ > 0, every region uniquely covers more than δ poses).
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
    poses of ``target``; ``cnt_t[f]`` = |A_f ∩ target|. Returns (landmark, region)."""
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
    best_gain = -1.0
    best_lm = np.sort(lm[0, :k].copy())
    best_region = np.empty(0, dtype=np.int32)
    for b in range(n_keep):
        landmark = np.sort(lm[b, :k].copy())
        region = _component_of(v, landmark, arrays, ws)
        gain = 0.0
        for w in region:
            if target[w]:
                gain += weight[w]
        if gain > best_gain or (gain == best_gain and len(region) > len(best_region)):
            best_gain, best_lm, best_region = gain, landmark, region
    return best_lm, best_region


@njit(cache=True)
def _greedy(k, beam, arrays, target, weight, seeds, key, ws, limit):
    """Phase 1 on the poses of ``target`` (cleared as they get covered): hardest seed first.

    ``seeds`` lists the target poses in seed order. Stops early, returning what it has, once
    ``limit`` regions were made. Returns (landmarks, regions).
    """
    vis_ptr, vis_idx = arrays[2], arrays[3]
    m = len(arrays[4]) - 1
    cnt_t = np.zeros(m, dtype=np.float64)
    left = 0
    for v in seeds:
        left += 1
        for q in range(vis_ptr[v], vis_ptr[v + 1]):
            cnt_t[vis_idx[q]] += weight[v]
    landmarks = List.empty_list(_I32)
    regions = List.empty_list(_I32)
    nxt = 0
    while left > 0 and len(regions) < limit:
        while not target[seeds[nxt]]:
            nxt += 1
        landmark, region = _best_region(seeds[nxt], k, beam, arrays, target, weight, cnt_t, key, ws)
        for w in region:
            if target[w]:
                target[w] = False
                left -= 1
                for q in range(vis_ptr[w], vis_ptr[w + 1]):
                    cnt_t[vis_idx[q]] -= weight[w]
        landmarks.append(landmark.astype(np.int32))
        regions.append(region)
    for v in seeds:  # leave the target mask clear for the caller's next use
        target[v] = False
    return landmarks, regions


@njit(cache=True)
def _local_search(k, beam, arrays, landmarks, regions, weight, seed_rank, key, ws, passes):
    """Phase 2 (module docstring) on the alive regions; returns the alive mask."""
    n = len(arrays[0]) - 1
    alive = np.ones(len(regions), dtype=np.bool_)
    cover = np.zeros(n, dtype=np.int64)
    for r in regions:
        for v in r:
            cover[v] += 1
    inside = np.zeros(n, dtype=np.int64)   # how many neighbourhood regions hold a pose
    hood_mark = np.full(n, -1, dtype=np.int64)
    target = np.zeros(n, dtype=np.bool_)
    for p in range(passes):
        improved = False
        sizes = np.array([len(r) for r in regions])
        for r in np.argsort(sizes, kind="mergesort"):
            if r >= len(alive) or not alive[r]:
                continue
            for v in regions[r]:
                hood_mark[v] = r
            hood = List()
            for q in range(len(regions)):
                if alive[q]:
                    for v in regions[q]:
                        if hood_mark[v] == r:
                            hood.append(q)
                            break
            for q in hood:
                for v in regions[q]:
                    inside[v] += 1
            xs = List()
            for q in hood:
                for v in regions[q]:
                    if inside[v] == cover[v] and not target[v]:
                        target[v] = True
                        xs.append(v)
            for q in hood:
                for v in regions[q]:
                    inside[v] = 0
            x = np.empty(len(xs), dtype=np.int32)
            for i in range(len(xs)):
                x[i] = xs[i]
            x = x[np.argsort(seed_rank[x], kind="mergesort")]
            new_lm, new_reg = _greedy(k, beam, arrays, target, weight, x, key, ws, len(hood))
            if len(new_reg) < len(hood):
                improved = True
                for q in hood:
                    alive[q] = False
                    for v in regions[q]:
                        cover[v] -= 1
                for i in range(len(new_reg)):
                    regions.append(new_reg[i])
                    landmarks.append(new_lm[i])
                    for v in new_reg[i]:
                        cover[v] += 1
                grown = np.ones(len(regions), dtype=np.bool_)
                grown[:len(alive)] = alive
                alive = grown
        if not improved:
            break
    return alive


@njit(cache=True)
def _hole_rule(regions, alive, delta, n):
    """Phase 3: drop regions uniquely covering ≤ δ poses, fewest first (ties: smaller, later).

    Returns the ids of the dropped regions in order and, per dropped region, its hole group."""
    cover = np.zeros(n, dtype=np.int64)
    for r in range(len(regions)):
        if alive[r]:
            for v in regions[r]:
                cover[v] += 1
    dropped = List.empty_list(types.int64)
    groups = List.empty_list(_I32)
    while True:
        best, best_u = -1, 0
        for r in range(len(regions)):
            if not alive[r]:
                continue
            u = 0
            for v in regions[r]:
                if cover[v] == 1:
                    u += 1
            if best < 0 or u < best_u or (u == best_u and len(regions[r]) <= len(regions[best])):
                best, best_u = r, u
        if best < 0 or best_u > delta:
            break
        alive[best] = False
        group = np.empty(best_u, dtype=np.int32)
        j = 0
        for v in regions[best]:
            if cover[v] == 1:
                group[j] = v
                j += 1
            cover[v] -= 1
        dropped.append(best)
        groups.append(group)
    return dropped, groups


def _minimal(regions: list[np.ndarray], alive: np.ndarray, n: int) -> np.ndarray:
    """Redundancy elimination (SPEC §2.6) among the alive regions; returns the new alive mask."""
    ids = np.flatnonzero(alive)
    ptr, flat = flatten([regions[i] for i in ids])
    out = np.zeros(len(alive), dtype=bool)
    out[ids[_cover.eliminate(ptr, flat, n)]] = True
    return out


def sc_ls(world: World, k: int, delta: int, rng: np.random.Generator, beam: int = 3,
          passes: int = 4, power: float = 0.0) -> Decomposition:
    """Run SC+LS on a 0-instance (module docstring)."""
    inc = Incidence.from_world(world)
    n, m = inc.n_poses, inc.n_features
    arrays = (inc.adj_ptr, inc.adj_idx, inc.vis_ptr, inc.vis_idx, inc.feat_ptr, inc.feat_idx)
    deg = inc.degrees
    pose_key = rng.permutation(n)
    key = rng.permutation(m)
    seed_rank = np.empty(n, dtype=np.int64)
    seed_rank[np.lexsort((pose_key, deg))] = np.arange(n)
    need = np.flatnonzero(deg >= k).astype(np.int32)
    if len(need) == 0:
        return Decomposition([], [])
    seeds = need[np.argsort(seed_rank[need], kind="stable")]
    ws = _workspace(n, m, k, beam)
    target = np.zeros(n, dtype=bool)
    target[seeds] = True
    weight = 1.0 / np.maximum(deg - k + 1, 1).astype(np.float64) ** power
    landmarks, regions = _greedy(k, beam, arrays, target, weight, seeds, key, ws, len(seeds) + 1)
    alive = _local_search(k, beam, arrays, landmarks, regions, weight, seed_rank, key, ws, passes)
    regions = [np.asarray(r, dtype=np.int64) for r in regions]
    landmarks = [np.asarray(f, dtype=np.int64) for f in landmarks]
    alive = _minimal(regions, alive, n)
    holes, hole_features = [], []
    if delta > 0:
        typed = List([r.astype(np.int32) for r in regions])
        dropped, groups = _hole_rule(typed, alive, delta, n)
        for r, g in zip(dropped, groups):
            if len(g):
                holes.append(np.sort(np.asarray(g, dtype=np.int64)))
                hole_features.append(landmarks[r])
    keep = np.flatnonzero(alive)
    return Decomposition([regions[i] for i in keep], [landmarks[i] for i in keep], holes, hole_features)
