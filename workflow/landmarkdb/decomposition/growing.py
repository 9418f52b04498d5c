"""Algorithms A.1, A.2, A.3: grow regions from seeds ([D0] Fig. 5.1, SPEC §2.1).

While unassigned k-coverable poses remain, pick a seed v ∈ U (A.1: fewest visible features, A.2:
most, A.3: any; ties uniformly at random), then grow R = {v} one boundary pose at a time: among the
poses adjacent to R whose addition keeps |common(R)| ≥ k, prefer unassigned ones and take the one
sharing most features with common(R) (ties uniformly at random); stop when none qualifies. The
stored landmark is the k features of common(R) with the largest visibility areas, ties by smallest
id (SPEC [U3]). Regions are connected by construction. Each region then goes through ACCEPT with
the δ hole rule.

Random ties use priorities drawn once per run from the Generator (a uniformly random order of the
poses): a seed is the first pose of U in (|F_v|, priority) order, which by exchangeability is a
uniform draw among the tied poses of U at every step; growth ties go to the lower priority.

Growth keeps, for every boundary pose u, the count |F_u ∩ common(R)| and decrements it over the
area of each feature that leaves common(R), so a region costs about Σ_{f ∈ F_seed} |A_f|.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..world import Decomposition, World
from . import _cover
from .incidence import Incidence
from .result import from_state


@njit(cache=True)
def _grow_all(inc_arrays, k, delta, seeds, pose_key, lm_rank, state):
    """A.x main loop; ``seeds`` lists the k-coverable poses in seed-preference order."""
    adj_ptr, adj_idx, vis_ptr, vis_idx, feat_ptr, feat_idx = inc_arrays
    n = len(adj_ptr) - 1
    m = len(feat_ptr) - 1
    in_u, n_u = state[0], state[1]
    r_mark = np.full(n, -1, dtype=np.int64)
    b_mark = np.full(n, -1, dtype=np.int64)
    c_mark = np.full(m, -1, dtype=np.int64)
    u_mark = np.full(m, -1, dtype=np.int64)
    cnt = np.zeros(n, dtype=np.int64)
    blist = np.empty(n, dtype=np.int32)
    bpos = np.zeros(n, dtype=np.int64)
    rlist = np.empty(n, dtype=np.int32)
    next_seed = 0
    epoch = -1
    step = -1
    while n_u[0] > 0:
        while not in_u[seeds[next_seed]]:
            next_seed += 1
        v = seeds[next_seed]
        epoch += 1
        r_mark[v] = epoch
        rlist[0] = v
        n_r = 1
        clist = vis_idx[vis_ptr[v]:vis_ptr[v + 1]].copy()
        n_c = len(clist)
        for f in clist:
            c_mark[f] = epoch
        n_b = 0
        u = v
        while True:
            # --- boundary poses adjacent to the pose just added, with |F_w ∩ C|
            for e in range(adj_ptr[u], adj_ptr[u + 1]):
                w = adj_idx[e]
                if r_mark[w] == epoch or b_mark[w] == epoch:
                    continue
                b_mark[w] = epoch
                c = 0
                for q in range(vis_ptr[w], vis_ptr[w + 1]):
                    if c_mark[vis_idx[q]] == epoch:
                        c += 1
                cnt[w] = c
                if c >= k:
                    blist[n_b] = w
                    bpos[w] = n_b
                    n_b += 1
            # --- W: boundary poses keeping >= k common features; prefer U, then most common
            # features, then the random priority
            u = -1
            best_u = -1
            best_c = -1
            i = 0
            while i < n_b:
                w = blist[i]
                c = cnt[w]
                if c < k:  # counts only fall: drop it for good (b_mark keeps it from returning)
                    n_b -= 1
                    blist[i] = blist[n_b]
                    bpos[blist[i]] = i
                    continue
                iu = 1 if in_u[w] else 0
                if (iu > best_u or (iu == best_u and c > best_c)
                        or (iu == best_u and c == best_c and pose_key[w] < pose_key[u])):
                    u, best_u, best_c = w, iu, c
                i += 1
            if u < 0:
                break
            j = bpos[u]
            n_b -= 1
            blist[j] = blist[n_b]
            bpos[blist[j]] = j
            r_mark[u] = epoch
            rlist[n_r] = u
            n_r += 1
            # --- C ← C ∩ F_u; features leaving C lower the counts of boundary poses seeing them
            step += 1
            for q in range(vis_ptr[u], vis_ptr[u + 1]):
                u_mark[vis_idx[q]] = step
            keep = 0
            for i in range(n_c):
                f = clist[i]
                if u_mark[f] == step:
                    clist[keep] = f
                    keep += 1
                else:
                    c_mark[f] = -1
                    for q in range(feat_ptr[f], feat_ptr[f + 1]):
                        w = feat_idx[q]
                        if b_mark[w] == epoch and r_mark[w] != epoch:
                            cnt[w] -= 1
            n_c = keep
        # --- landmark: the k features of C with the smallest lm_rank (largest areas)
        landmark = np.empty(k, dtype=np.int32)
        for i in range(k):
            best = -1
            for q in range(n_c):
                f = clist[q]
                if c_mark[f] == epoch and (best < 0 or lm_rank[f] < lm_rank[best]):
                    best = f
            landmark[i] = best
            c_mark[best] = -1
        for q in range(n_c):
            c_mark[clist[q]] = -1
        _cover.accept(rlist[:n_r].copy(), landmark, delta, vis_ptr, vis_idx, state)


def grow(world: World, k: int, delta: int, rng: np.random.Generator, rule: str) -> Decomposition:
    """Run A.1/A.2/A.3 (``rule``) on a 0-instance; see the module docstring."""
    inc = Incidence.from_world(world)
    deg = inc.degrees
    in_u = deg >= k
    pose_key = rng.permutation(inc.n_poses)
    u0 = np.flatnonzero(in_u)
    primary = {"A.1": deg[u0], "A.2": -deg[u0], "A.3": np.zeros(len(u0), dtype=np.int64)}[rule]
    seeds = u0[np.lexsort((pose_key[u0], primary))].astype(np.int32)
    area = inc.area_sizes
    lm_rank = np.empty(inc.n_features, dtype=np.int64)
    lm_rank[np.lexsort((np.arange(inc.n_features), -area))] = np.arange(inc.n_features)
    state = _cover.new_state(inc.n_poses, inc.n_features, in_u, inc.vis_ptr, inc.vis_idx)
    if len(seeds):
        arrays = (inc.adj_ptr, inc.adj_idx, inc.vis_ptr, inc.vis_idx, inc.feat_ptr, inc.feat_idx)
        _grow_all(arrays, k, delta, seeds, pose_key, lm_rank, state)
    return from_state(state, in_u)
