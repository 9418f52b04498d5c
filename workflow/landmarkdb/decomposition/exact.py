"""Exact minimum decompositions for small worlds: set cover over all candidate regions as a MILP.

Candidates. Every valid region R (connected, |common(R)| ≥ k) lies inside one connected component
of area(L) = ∩_{f ∈ L} A_f for any k-subset L ⊆ common(R), and such a component is itself a valid
region. So the components of area(L) over all k-subsets L are a complete candidate family: some
minimum cover uses only them. They are enumerated by a depth-first search over connected pose sets
P, starting from the components of the single areas A_f; a child of P is a component of P ∩ A_f
for a feature f seen somewhere but not everywhere in P. A node with |common(P)| ≥ k is emitted and
not expanded: its descendants are subsets of it. Nodes are memoised by a 128-bit hash of their
pose set (the subtree of P does not depend on the path to P); a hash collision, probability about
N²/2^128 for N nodes, would only drop a subtree. Emitted sets that are strict subsets of another
emitted set are then dropped: a minimum cover never needs a region contained in another candidate.

ε ≥ 1 on the original instance. What a region R contributes to an ε-overlapping decomposition is
its ε-covered set C(R) = {v : N_ε(v) ⊆ R} (SHRINK_REGION), and C is monotone: R ⊆ K implies
C(R) ⊆ C(K). Claim: the candidates above, built on the *original* visibility sets, with C(K) as
their cover columns, contain a minimum ε-overlapping decomposition. Proof: take any optimal
D = {R_1..R_d}; for each R_i pick L_i ⊆ common(R_i), |L_i| = k, and let K_i be the component of
G[area(L_i)] containing the connected R_i (a superset of it), or an emitted candidate containing
K_i (the search emits a superset of every such component, and dominance keeps a superset of every
dropped set). Each K_i is valid (connected, L_i ⊆ common(K_i)), C(K_i) ⊇ C(R_i), so
{K_1..K_d} is ε-overlapping on every pose D was, with d regions. Candidates whose C is a strict
subset of another's C are dropped for the same reason. This is not the ε-reduced instance's
optimum: there a region is connected in the *eroded* sense, and one valid region with a narrow neck
(C(R) disconnected) has to be paid as two, so the reduced optimum can be larger (SPEC [U2]).

MILP. Minimise Σ x_c subject to Σ_{c : v ∈ C(c)} x_c ≥ 1 for every k-coverable pose v (|F̃_v| ≥ k;
such a v is always coverable: N_ε(v) lies in a component of the area of k features of F̃_v), x
binary (``scipy.optimize.milp``, HiGHS) with a time limit; the status says honestly whether the
optimum was proven. At δ = 0 this is a complete cover of V_k, comparable with every algorithm run
at δ = 0.

Bounded holes (δ > 0, ``holes.py``): every connected component of uncovered poses of V_k (in the
pose graph induced on V_k) has ≤ δ poses, i.e. every connected S ⊆ V_k with |S| = δ + 1 has a
covered pose: Σ_{c : C(c) ∩ S ≠ ∅} x_c ≥ 1 for all such S, a set-cover row per S (δ = 0: the
rows above). They are far too many to list (δ = 9 on a grid: ~36 000 per pose), so
they are added lazily (``_hole_cuts``): start with one BFS-grown S per pose, solve, and for every
hole of the solution with > δ poses add one S per pose of it grown by BFS inside the hole (every
pose of such an S is uncovered, so the solution violates it); repeat until no hole exceeds δ. Each
round solves a relaxation of the full problem, so its optimum (or HiGHS's dual bound) is a lower
bound, and a round whose proven optimum has no hole > δ is the optimum. The dominance rules above
still hold: a larger covered set only shrinks holes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit, types
from numba.typed import Dict, List
from scipy.optimize import Bounds, LinearConstraint, milp

from ..errors import InputError
from ..world import Decomposition, World
from . import _kernels
from .incidence import Incidence, canonical_visibility, components, flatten
from .params import check_delta, check_eps, check_k
from .reduction import shrink_regions, shrink_visibility

_KEY = types.UniTuple(types.uint64, 2)


@njit(cache=True)
def _mix(x, salt):
    """splitmix64 of ``x`` xor ``salt``: a fixed, well-spread 64-bit key per pose."""
    z = (np.uint64(x) ^ salt) + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def _hash(poses):
    a = np.uint64(0)
    b = np.uint64(len(poses))
    for v in poses:
        a ^= _mix(v, np.uint64(0x1234567))
        b += _mix(v, np.uint64(0x7654321))
    return (a, b)


@njit(cache=True)
def _subset(a, b):
    """Whether sorted ``a`` is a subset of sorted ``b``."""
    if len(a) > len(b):
        return False
    j = 0
    for x in a:
        while j < len(b) and b[j] < x:
            j += 1
        if j == len(b) or b[j] != x:
            return False
        j += 1
    return True


@njit(cache=True)
def _grow(a, size):
    out = np.empty(max(size, 2 * len(a)), dtype=a.dtype)
    out[:len(a)] = a
    return out


@njit(cache=True)
def _enumerate(k, inc_arrays, node_limit):
    """Candidate components (see module docstring) as a list; and the nodes expanded, or -1 if
    ``node_limit`` nodes were expanded before the search finished.

    A node inside an already emitted set is skipped: everything it could emit lies inside that
    set. The stack is last-in first-out, so large sets are emitted early and prune their siblings.
    """
    adj_ptr, adj_idx, vis_ptr, vis_idx, feat_ptr, feat_idx = inc_arrays
    n = len(adj_ptr) - 1
    m = len(feat_ptr) - 1
    seen = Dict.empty(key_type=_KEY, value_type=types.int64)
    stack = List.empty_list(types.int32[::1])
    out = List.empty_list(types.int32[::1])
    head = np.full(n, -1, dtype=np.int64)  # emitted sets containing each pose, as linked lists
    n_in = np.zeros(n, dtype=np.int64)
    nxt = np.empty(1024, dtype=np.int64)
    owner = np.empty(1024, dtype=np.int64)
    n_ent = 0
    mark = np.full(n, -1, dtype=np.int64)
    in_f = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int32)
    cnt = np.zeros(m, dtype=np.int64)
    touched = np.empty(m, dtype=np.int32)
    stamp = 0
    for f in range(m):  # roots: components of the single areas
        members = feat_idx[feat_ptr[f]:feat_ptr[f + 1]].copy()
        if len(members) == 0:
            continue
        starts = _kernels.label_components(members, adj_ptr, adj_idx, mark, stamp, queue)
        stamp += 2
        for c in range(len(starts) - 1):
            stack.append(np.sort(queue[starts[c]:starts[c + 1]]))
    nodes = 0
    while len(stack) > 0:
        p = stack.pop()
        key = _hash(p)
        if key in seen:
            continue
        seen[key] = 1
        rare = p[0]
        for v in p:
            if n_in[v] < n_in[rare]:
                rare = v
        covered = False
        e = head[rare]
        while e >= 0 and not covered:
            covered = _subset(p, out[owner[e]])
            e = nxt[e]
        if covered:
            continue
        nodes += 1
        if nodes > node_limit:
            return out, -1
        n_t = 0
        for v in p:
            for q in range(vis_ptr[v], vis_ptr[v + 1]):
                g = vis_idx[q]
                if cnt[g] == 0:
                    touched[n_t] = g
                    n_t += 1
                cnt[g] += 1
        n_common = 0
        for i in range(n_t):
            if cnt[touched[i]] == len(p):
                n_common += 1
        if n_common >= k:
            c_id = len(out)
            out.append(p)
            if n_ent + len(p) > len(nxt):
                nxt = _grow(nxt, n_ent + len(p))
                owner = _grow(owner, n_ent + len(p))
            for v in p:
                nxt[n_ent] = head[v]
                owner[n_ent] = c_id
                head[v] = n_ent
                n_in[v] += 1
                n_ent += 1
        else:
            for i in range(n_t):
                f = touched[i]
                if cnt[f] == len(p):
                    continue
                for q in range(feat_ptr[f], feat_ptr[f + 1]):
                    in_f[feat_idx[q]] = f
                sub = np.empty(cnt[f], dtype=np.int32)
                j = 0
                for v in p:
                    if in_f[v] == f:
                        sub[j] = v
                        j += 1
                starts = _kernels.label_components(sub, adj_ptr, adj_idx, mark, stamp, queue)
                stamp += 2
                for c in range(len(starts) - 1):
                    child = np.sort(queue[starts[c]:starts[c + 1]])
                    if _hash(child) not in seen:
                        stack.append(child)
                for q in range(feat_ptr[f], feat_ptr[f + 1]):
                    in_f[feat_idx[q]] = -1
        for i in range(n_t):
            cnt[touched[i]] = 0
    return out, nodes


@njit(cache=True)
def _not_dominated(ptr, flat, n):
    """Keep-mask: drop every set that is a strict subset of another set of the flat list.

    Sets must be distinct. For each set, only the sets containing its rarest pose are tested.
    """
    d = len(ptr) - 1
    inc_ptr, inc_idx = _kernels.transpose(ptr, flat, n)
    size = np.diff(ptr)
    mark = np.full(n, -1, dtype=np.int64)
    keep = np.ones(d, dtype=np.bool_)
    stamp = 0
    for c in range(d):
        rare = flat[ptr[c]]
        for i in range(ptr[c], ptr[c + 1]):
            v = flat[i]
            if inc_ptr[v + 1] - inc_ptr[v] < inc_ptr[rare + 1] - inc_ptr[rare]:
                rare = v
        for q in range(inc_ptr[rare], inc_ptr[rare + 1]):
            e = inc_idx[q]
            if size[e] <= size[c]:
                continue
            stamp += 1
            for i in range(ptr[e], ptr[e + 1]):
                mark[flat[i]] = stamp
            inside = True
            for i in range(ptr[c], ptr[c + 1]):
                if mark[flat[i]] != stamp:
                    inside = False
                    break
            if inside:
                keep[c] = False
                break
    return keep


def not_dominated(regions: list[np.ndarray], n_poses: int) -> np.ndarray:
    """Keep-mask over distinct pose sets: False for a set strictly inside another one."""
    if not regions:
        return np.zeros(0, dtype=bool)
    ptr, flat = flatten(regions)
    return _not_dominated(ptr, flat, n_poses)


def candidate_regions(world: World, k: int, node_limit: int = 2_000_000) -> tuple[list[np.ndarray], bool]:
    """The non-dominated components of k-feature intersections of a world.

    Returns (sorted int64 pose arrays, complete); ``complete`` is False when the search stopped
    after ``node_limit`` nodes, in which case the family may miss candidates.
    """
    k = check_k(k)
    inc = Incidence.from_world(world)
    arrays = (inc.adj_ptr, inc.adj_idx, inc.vis_ptr, inc.vis_idx, inc.feat_ptr, inc.feat_idx)
    found, nodes = _enumerate(k, arrays, node_limit)
    sets = [np.asarray(p, dtype=np.int64) for p in found]
    keep = not_dominated(sets, inc.n_poses)
    return [s for s, kept in zip(sets, keep) if kept], nodes >= 0


@dataclass(frozen=True)
class ExactResult:
    """Outcome of :func:`solve_exact`.

    status: "optimal" (proven), "time limit" (the best cover found in time; ``bound`` is a lower
    bound), "candidate limit" (the candidate search stopped early: nothing proven, no solution)
    or "no solution in time". decomposition is None without a solution.
    regions: the number of regions of the solution; bound: HiGHS's proven lower bound.
    """

    decomposition: Decomposition | None
    status: str
    regions: int | None
    bound: float | None
    candidates: int
    candidate_seconds: float
    milp_seconds: float


def _landmark(common: np.ndarray, area_sizes: np.ndarray, k: int) -> np.ndarray:
    """k features of the common set: largest visibility areas first, ties by smallest id."""
    order = np.lexsort((common, -area_sizes[common]))
    return np.sort(common[order[:k]]).astype(np.int64)


def solve_exact(
    world: World, k: int, eps: int = 0, time_limit: float = 60.0, node_limit: int = 2_000_000,
    delta: int = 0,
) -> ExactResult:
    """A minimum ε-overlapping decomposition of the k-coverable poses, complete (δ = 0) or with
    every hole ≤ δ poses (δ > 0, lazy hole cuts), solved on the original instance (module
    docstring). ``time_limit`` is the MILP budget in seconds over all rounds."""
    k, eps, delta = check_k(k), check_eps(eps), check_delta(delta)
    if not time_limit > 0:
        raise InputError("time_limit", f"must be > 0 seconds, got {time_limit!r}")

    inc = Incidence.from_world(world)
    need = np.diff(canonical_visibility(shrink_visibility(world, eps)).indptr) >= k
    start = time.perf_counter()
    regions, complete = candidate_regions(world, k, node_limit)
    cands, columns = _columns(world, regions, eps, need)
    cand_s = time.perf_counter() - start
    if not complete:
        return ExactResult(None, "candidate limit", None, None, len(cands), cand_s, 0.0)
    if not need.any():
        return ExactResult(Decomposition([], []), "optimal", 0, 0.0, 0, cand_s, 0.0)
    ptr, flat = flatten(columns)
    cover = sp.csr_array((np.ones(len(flat)), flat, ptr), shape=(len(cands), inc.n_poses)).T.tocsr()
    rows = np.flatnonzero(need)
    start = time.perf_counter()
    if delta == 0:
        status, x, bound = _milp_cover(cover[rows], time_limit)
    else:
        status, x, bound = _milp_bounded(inc, cover, rows, delta, time_limit)
    milp_s = time.perf_counter() - start
    if x is None:
        return ExactResult(None, status, None, bound, len(cands), cand_s, milp_s)
    chosen = np.flatnonzero(x > 0.5)
    area_sizes = inc.area_sizes
    regions, features = [], []
    for c in chosen:
        region = cands[c]
        common = np.asarray(
            _kernels.common_of(region.astype(np.int32), inc.vis_ptr, inc.vis_idx), dtype=np.int64)
        regions.append(region)
        features.append(_landmark(common, area_sizes, k))
    return ExactResult(Decomposition(regions, features), status, len(regions), bound, len(cands),
                       cand_s, milp_s)


def _solve(c: np.ndarray, integrality: np.ndarray, constraints: list, time_limit: float):
    res = milp(c, integrality=integrality, bounds=Bounds(0, 1), constraints=constraints,
               options={"time_limit": float(time_limit), "disp": False})
    if res.status not in (0, 1):
        raise RuntimeError(f"HiGHS failed on a feasible set cover: status {res.status}, {res.message}")
    return res


def _milp_cover(a: sp.csr_array, time_limit: float) -> tuple[str, np.ndarray | None, float | None]:
    """(status, x, dual bound) of min Σ x subject to a x ≥ 1, x binary. Without a bound from the
    MILP in time, the bound is the LP relaxation's optimum rounded up (a valid lower bound too)."""
    start = time.perf_counter()
    constraints = [LinearConstraint(a, lb=1, ub=np.inf)]
    res = _solve(np.ones(a.shape[1]), np.ones(a.shape[1]), constraints, time_limit)
    bound = getattr(res, "mip_dual_bound", None)
    if bound is None or not np.isfinite(bound):
        lp = _solve(np.ones(a.shape[1]), np.zeros(a.shape[1]), constraints,
                    max(time_limit - (time.perf_counter() - start), 1.0))
        bound = float(np.ceil(lp.fun - 1e-6)) if lp.status == 0 else None
    if res.x is None:
        return "no solution in time", None, bound
    return ("optimal" if res.status == 0 else "time limit"), res.x, bound


def _milp_bounded(inc: Incidence, cover: sp.csr_array, rows: np.ndarray, delta: int,
                  time_limit: float) -> tuple[str, np.ndarray | None, float | None]:
    """(status, x, dual bound) of the bounded-holes MILP with lazy hole cuts (module docstring).

    A cut S reads Σ_{c : C(c) ∩ S ≠ ∅} x_c ≥ 1, a set-cover row. The status is "optimal" only
    when a proven round has no hole > δ; otherwise the last round's bound (a lower bound on the
    optimum) and, if that round's solution satisfies the bound, that solution.
    """
    cuts = _hole_cuts(inc, rows, rows, delta)
    seen = {s.tobytes() for s in cuts}
    deadline = time.perf_counter() + time_limit
    while True:
        ptr, flat = flatten(cuts)
        members = sp.csr_array((np.ones(len(flat)), flat, ptr),
                               shape=(len(cuts), inc.n_poses))
        a = (members @ cover).astype(bool).astype(np.float64)
        status, x, bound = _milp_cover(sp.csr_array(a), max(deadline - time.perf_counter(), 1.0))
        if x is None:
            return status, None, bound
        open_ = rows[cover[rows] @ (x > 0.5) == 0]
        big = [h for h in components(inc, open_) if len(h) > delta]
        if not big:
            return status, x, bound
        new = [s for h in big for s in _hole_cuts(inc, h, h, delta) if s.tobytes() not in seen]
        if status != "optimal" or time.perf_counter() >= deadline or not new:
            return "time limit", None, bound
        seen.update(s.tobytes() for s in new)
        cuts += new


def _hole_cuts(inc: Incidence, inside: np.ndarray, starts: np.ndarray, delta: int
               ) -> list[np.ndarray]:
    """One connected set of δ + 1 poses of ``inside`` per pose of ``starts`` (its first δ + 1
    poses in BFS order within G[inside], smallest id first), sorted and distinct; poses whose
    component of G[inside] has ≤ δ poses give none."""
    mask = np.zeros(inc.n_poses, dtype=bool)
    mask[inside] = True
    out: dict[bytes, np.ndarray] = {}
    for v in starts:
        order, head, seen = [int(v)], 0, {int(v)}
        while head < len(order) and len(order) <= delta:
            u = order[head]
            head += 1
            for w in inc.adj_idx[inc.adj_ptr[u]:inc.adj_ptr[u + 1]]:
                if mask[w] and int(w) not in seen:
                    seen.add(int(w))
                    order.append(int(w))
        if len(order) > delta:
            s = np.sort(np.asarray(order[:delta + 1], dtype=np.int64))
            out.setdefault(s.tobytes(), s)
    return list(out.values())


def _columns(world: World, regions: list[np.ndarray], eps: int, need: np.ndarray
             ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(candidates, their ε-covered k-coverable poses), without candidates covering nothing and
    those whose covered set is a strict subset of another's (or equals an earlier one's)."""
    inner = [c[need[c]] for c in shrink_regions(world, regions, eps)]
    seen: set[bytes] = set()
    keep = []
    for i, c in enumerate(inner):
        key = c.tobytes()
        if len(c) and key not in seen:
            seen.add(key)
            keep.append(i)
    mask = not_dominated([inner[i] for i in keep], world.n_poses)
    keep = [i for i, kept in zip(keep, mask) if kept]
    return [regions[i] for i in keep], [inner[i] for i in keep]
