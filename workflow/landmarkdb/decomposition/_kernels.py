"""numba kernels on CSR arrays shared by every algorithm: set tests, feature areas, graph search.

Conventions: a CSR structure is ``(ptr int64[n+1], idx int32[nnz])`` with each row sorted. Scratch
"mark" arrays are int64 and compared with a caller-supplied stamp, so that a kernel called once per
iteration never clears an array of size n.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def contains(idx, lo, hi, f):
    """Whether sorted ``idx[lo:hi]`` holds ``f`` (binary search)."""
    while lo < hi:
        mid = (lo + hi) >> 1
        x = idx[mid]
        if x < f:
            lo = mid + 1
        elif x > f:
            hi = mid
        else:
            return True
    return False


@njit(cache=True)
def intersect_into(buf, n, idx, lo, hi):
    """Keep in sorted ``buf[:n]`` the values also in sorted ``idx[lo:hi]``; return the new n."""
    i = 0
    j = lo
    out = 0
    while i < n and j < hi:  # neighbouring poses share most features: "equal" is predictable
        a = buf[i]
        b = idx[j]
        if a < b:
            i += 1
        elif a > b:
            j += 1
        else:
            buf[out] = a
            out += 1
            i += 1
            j += 1
    return out


@njit(cache=True)
def area_of(features, feat_ptr, feat_idx, vis_ptr, vis_idx):
    """Sorted poses that see every feature of ``features`` (the intersection of their areas)."""
    best = features[0]
    for f in features:
        if feat_ptr[f + 1] - feat_ptr[f] < feat_ptr[best + 1] - feat_ptr[best]:
            best = f
    col = feat_idx[feat_ptr[best]:feat_ptr[best + 1]]
    out = np.empty(len(col), dtype=np.int32)
    n = 0
    for v in col:
        ok = True
        for f in features:
            if f != best and not contains(vis_idx, vis_ptr[v], vis_ptr[v + 1], f):
                ok = False
                break
        if ok:
            out[n] = v
            n += 1
    return out[:n]


@njit(cache=True)
def common_of(poses, vis_ptr, vis_idx):
    """Sorted features seen from every pose of ``poses`` (non-empty)."""
    v0 = poses[0]
    buf = vis_idx[vis_ptr[v0]:vis_ptr[v0 + 1]].copy()
    n = len(buf)
    for v in poses[1:]:
        if n == 0:
            break
        n = intersect_into(buf, n, vis_idx, vis_ptr[v], vis_ptr[v + 1])
    return buf[:n]


@njit(cache=True)
def label_components(members, adj_ptr, adj_idx, mark, stamp, queue):
    """Connected components of G[members].

    ``members`` must be sorted. Fills ``queue[:len(members)]`` with the members grouped by
    component (components in order of their smallest pose) and returns the component start
    offsets into ``queue`` (length n_components + 1). ``mark`` is set to ``stamp`` on members and
    to ``stamp + 1`` once a member has been reached, so callers must advance their stamp by 2.
    """
    for v in members:
        mark[v] = stamp
    starts = np.empty(len(members) + 1, dtype=np.int64)
    n_comp = 0
    tail = 0
    for s in members:
        if mark[s] != stamp:
            continue
        starts[n_comp] = tail
        n_comp += 1
        mark[s] = stamp + 1
        queue[tail] = s
        head = tail
        tail += 1
        while head < tail:
            v = queue[head]
            head += 1
            for e in range(adj_ptr[v], adj_ptr[v + 1]):
                w = adj_idx[e]
                if mark[w] == stamp:
                    mark[w] = stamp + 1
                    queue[tail] = w
                    tail += 1
    starts[n_comp] = tail
    return starts[: n_comp + 1]


@njit(cache=True)
def connected_part(members, in_u, adj_ptr, adj_idx, mark, stamp, queue):
    """CONNECTED_PART (SPEC §2.8): the component of G[members] holding the most poses of U.

    ``members`` must be sorted. Ties go to the larger component, then to the component with the
    smallest pose. Returns the sorted component and the number of components of G[members].
    ``mark`` uses ``stamp`` .. ``stamp + 2``: callers advance their stamp by 3.
    """
    starts = label_components(members, adj_ptr, adj_idx, mark, stamp, queue)
    n_comp = len(starts) - 1
    if n_comp == 1:
        return members.copy(), 1
    best = 0
    best_u = -1
    best_size = -1
    for c in range(n_comp):  # components come in order of smallest pose: strict > keeps the first
        n_u = 0
        for i in range(starts[c], starts[c + 1]):
            if in_u[queue[i]]:
                n_u += 1
        size = starts[c + 1] - starts[c]
        if n_u > best_u or (n_u == best_u and size > best_size):
            best, best_u, best_size = c, n_u, size
    for i in range(starts[best], starts[best + 1]):
        mark[queue[i]] = stamp + 2
    out = np.empty(best_size, dtype=np.int32)
    j = 0
    for v in members:  # members are sorted, so the component comes out sorted
        if mark[v] == stamp + 2:
            out[j] = v
            j += 1
    return out, n_comp


@njit(cache=True)
def ball_into(v, radius, adj_ptr, adj_idx, mark, stamp, queue):
    """N_radius(v) by BFS into ``queue``; returns its size. Marks the ball with ``stamp``."""
    mark[v] = stamp
    queue[0] = v
    head = 0
    tail = 1
    level_end = 1
    depth = 0
    while head < tail and depth < radius:
        while head < level_end:
            u = queue[head]
            head += 1
            for e in range(adj_ptr[u], adj_ptr[u + 1]):
                w = adj_idx[e]
                if mark[w] != stamp:
                    mark[w] = stamp
                    queue[tail] = w
                    tail += 1
        level_end = tail
        depth += 1
    return tail


@njit(cache=True)
def shrink_once(vis_ptr, vis_idx, adj_ptr, adj_idx):
    """One step of SHRINK_VIS: F'_v = F_v ∩ (∩ over neighbours u of F_u), as a new CSR."""
    n = len(vis_ptr) - 1
    out_ptr = np.zeros(n + 1, dtype=np.int64)
    out_idx = np.empty(len(vis_idx), dtype=np.int32)
    pos = 0
    for v in range(n):
        lo, hi = vis_ptr[v], vis_ptr[v + 1]
        cnt = hi - lo
        out_idx[pos:pos + cnt] = vis_idx[lo:hi]  # F'_v ⊆ F_v: the output never overtakes the input
        buf = out_idx[pos:pos + cnt]
        for e in range(adj_ptr[v], adj_ptr[v + 1]):
            if cnt == 0:
                break
            u = adj_idx[e]
            cnt = intersect_into(buf, cnt, vis_idx, vis_ptr[u], vis_ptr[u + 1])
        pos += cnt
        out_ptr[v + 1] = pos
    return out_ptr, out_idx[:pos]


@njit(cache=True)
def regions_connected(reg_ptr, reg_poses, adj_ptr, adj_idx, n):
    """For each region of a flat list (rows sorted), whether it induces a connected subgraph."""
    d = len(reg_ptr) - 1
    mark = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int32)
    ok = np.zeros(d, dtype=np.bool_)
    for r in range(d):
        members = reg_poses[reg_ptr[r]:reg_ptr[r + 1]]
        if len(members) > 0:
            ok[r] = len(label_components(members, adj_ptr, adj_idx, mark, 2 * r, queue)) == 2
    return ok


@njit(cache=True)
def regions_see(reg_ptr, reg_poses, lm_ptr, lm_features, vis_ptr, vis_idx):
    """For each region, how many of its poses fail to see one of the region's landmark features."""
    d = len(reg_ptr) - 1
    bad = np.zeros(d, dtype=np.int64)
    for r in range(d):
        feats = lm_features[lm_ptr[r]:lm_ptr[r + 1]]
        for i in range(reg_ptr[r], reg_ptr[r + 1]):
            v = reg_poses[i]
            for f in feats:
                if not contains(vis_idx, vis_ptr[v], vis_ptr[v + 1], f):
                    bad[r] += 1
                    break
    return bad


@njit(cache=True)
def transpose(ptr, idx, n_cols):
    """Transpose of a pattern-only CSR (no data array); output rows come out sorted."""
    n = len(ptr) - 1
    out_ptr = np.zeros(n_cols + 1, dtype=np.int64)
    for c in idx:
        out_ptr[c + 1] += 1
    for c in range(n_cols):
        out_ptr[c + 1] += out_ptr[c]
    fill = out_ptr[:-1].copy()
    out_idx = np.empty(len(idx), dtype=np.int32)
    for r in range(n):
        for q in range(ptr[r], ptr[r + 1]):
            c = idx[q]
            out_idx[fill[c]] = r
            fill[c] += 1
    return out_ptr, out_idx


@njit(cache=True)
def _dilate_into(members, eps, adj_ptr, adj_idx, mark, stamp, queue):
    """Union of N_eps(v) over ``members`` into ``queue`` (unsorted); returns its size."""
    tail = 0
    for v in members:
        if mark[v] != stamp:
            mark[v] = stamp
            queue[tail] = v
            tail += 1
    head = 0
    for _ in range(eps):
        level_end = tail
        while head < level_end:
            u = queue[head]
            head += 1
            for e in range(adj_ptr[u], adj_ptr[u + 1]):
                w = adj_idx[e]
                if mark[w] != stamp:
                    mark[w] = stamp
                    queue[tail] = w
                    tail += 1
    return tail


@njit(cache=True)
def dilate_regions(reg_ptr, reg_poses, eps, adj_ptr, adj_idx, n):
    """EXPAND_REGION of every region of a flat list (each output row unsorted)."""
    d = len(reg_ptr) - 1
    mark = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int32)
    out_ptr = np.zeros(d + 1, dtype=np.int64)
    for r in range(d):  # pass 1: sizes
        size = _dilate_into(reg_poses[reg_ptr[r]:reg_ptr[r + 1]], eps, adj_ptr, adj_idx, mark, r,
                            queue)
        out_ptr[r + 1] = out_ptr[r] + size
    out = np.empty(out_ptr[d], dtype=np.int32)
    for r in range(d):  # pass 2: members
        members = reg_poses[reg_ptr[r]:reg_ptr[r + 1]]
        _dilate_into(members, eps, adj_ptr, adj_idx, mark, d + r, queue)
        out[out_ptr[r]:out_ptr[r + 1]] = queue[:out_ptr[r + 1] - out_ptr[r]]
    return out_ptr, out


@njit(cache=True)
def erode_regions(reg_ptr, reg_poses, eps, adj_ptr, adj_idx, n):
    """SHRINK_REGION of every region: {v in R : N_eps(v) ⊆ R}, by eps one-step erosions.

    Rows keep the order of the input (sorted in, sorted out).
    """
    d = len(reg_ptr) - 1
    mark = np.full(n, -1, dtype=np.int64)
    out_ptr = np.zeros(d + 1, dtype=np.int64)
    out = np.empty(len(reg_poses), dtype=np.int32)
    longest = 0
    for r in range(d):
        longest = max(longest, reg_ptr[r + 1] - reg_ptr[r])
    buf = np.empty(longest, dtype=np.int32)
    stamp = 0
    for r in range(d):
        lo = out_ptr[r]
        size = reg_ptr[r + 1] - reg_ptr[r]
        out[lo:lo + size] = reg_poses[reg_ptr[r]:reg_ptr[r + 1]]
        for _ in range(eps):
            stamp += 1
            for i in range(lo, lo + size):
                mark[out[i]] = stamp
            keep = 0
            for i in range(lo, lo + size):
                v = out[i]
                inside = True
                for e in range(adj_ptr[v], adj_ptr[v + 1]):
                    if mark[adj_idx[e]] != stamp:
                        inside = False
                        break
                if inside:
                    buf[keep] = v
                    keep += 1
            out[lo:lo + keep] = buf[:keep]
            size = keep
        out_ptr[r + 1] = lo + size
    return out_ptr, out[:out_ptr[d]]
