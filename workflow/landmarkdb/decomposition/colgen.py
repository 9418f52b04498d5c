"""A proven lower bound on the minimum decomposition of a whole world, and price-and-branch on
the columns it generates: the bound behind "at most x % above optimal", and our improvement phase.

The problem (``exact``): minimise the number of regions K, each a connected pose set with ≥ k
common features, whose ε-covered sets C(K) = {v : N_ε(v) ⊆ K} cover every k-coverable pose
(δ = 0), or hit every connected set S of δ + 1 k-coverable poses (bounded holes, δ > 0; each S is
a row "some pose of S is covered"). The candidate family of maximal components of k-feature areas
is complete (``exact``'s docstring) but, with Type 2 features seen from large areas, far too large
to list on a whole world. The LP relaxation is bounded without listing it.

Bound (Farley's bound of column generation). Let R be any set of rows (for δ > 0 any subset of
the hole cuts: fewer rows relax the problem, so its optimum is still a lower bound) and let
y ≥ 0 be any weights on R. Let U = max over all valid K of w(K) = Σ_{r ∈ R : C(K) hits r} y_r.
Then y / max(U, 1) is feasible for the dual of the LP relaxation (every column's dual constraint
Σ_{r hit} y_r ≤ 1 holds), so OPT ≥ LP ≥ Σ_r y_r / max(U, 1) by weak duality, and OPT, an
integer, is at least the ceiling. y comes from the restricted master LP over the columns found
so far (HiGHS duals, clipped at 0: any y ≥ 0 gives a valid bound, inaccurate duals only a weaker
one); U is computed exactly by the pricing search below, so the bound does not depend on how good
the restricted master is. When U ≤ 1 the restricted LP's optimum is the full LP's optimum.

Pricing (``_price``): a branch and bound over ``exact``'s search tree (roots: components of the
single areas A_f; children of P: components of P ∩ A_f). Every candidate in the subtree of a node
P is a subset of P, and C is monotone, so w(subtree) ≤ ub(P) = Σ_{v ∈ Q(P)} u_v with
Q(P) = {v : u_v > 0, N_ε(v) ⊆ P} and u_v = Σ_{r ∋ v} y_r; a node with ub ≤ 1 is cut off (it
cannot raise U above 1). The search only branches on features f ∈ F̃_v of some v ∈ Q(P) (F̃:
the ε-reduced visibility): completeness, for the best K* with w(K*) > 1 and a landmark L of K*:
some v ∈ C(K*) has u_v > 0, N_ε(v) ⊆ K* sees all of L, so L ⊆ F̃_v; every node P ⊇ K* with
|common(P)| < k misses some f ∈ L, on which it branches, and the child containing the connected
K* again contains it; the search reaches a node ⊇ K* with ≥ k common features, emitted with
w ≥ w(K*). If the search stops at ``node_limit`` nodes, U is the larger of the best emitted
weight and every unexplored node's ub (each bounds its whole subtree), still a valid bound.
Nodes are memoised by ``exact``'s 128-bit hash of their pose set (a collision, probability about
N²/2^128 for N nodes, would drop a subtree).

Improvement (price and branch). The columns the bound generated, together with the given
decomposition's regions (each grown to the component of its landmark's area that contains it, a
valid region whose C only grows), form a pool; a MILP over the pool (``scipy.optimize.milp``,
HiGHS, limited by ``mip_max_nodes`` branch-and-bound nodes, never by time) picks the fewest that
cover (δ = 0) or that leave every hole ≤ δ (lazy hole cuts as in ``exact``, at most
``cut_rounds`` rounds). The given decomposition is a feasible solution of that MILP, but under a
node limit HiGHS may return a worse one: the result is used only if it has fewer regions and
every hole ≤ δ, so the count never increases.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from numba import njit, types
from numba.typed import Dict, List
from scipy.optimize import Bounds, LinearConstraint, linprog, milp

from ..world import Decomposition, World
from . import _kernels
from .exact import _KEY, _hash, _hole_cuts, _landmark
from .incidence import Incidence, canonical_visibility, components, flatten
from .reduction import shrink_regions, shrink_visibility

_LOG = logging.getLogger(__name__)
_TOL = 1e-9  # pricing threshold above 1: a column of weight ≤ 1 + _TOL is not violated


@dataclass(frozen=True)
class ColgenParams:
    """Limits of the column generation and of the improvement MILP (config.yaml ``improve``)."""

    rounds: int            # column-generation rounds (each: one master LP, one pricing search)
    columns: int           # columns added per round (the heaviest violated ones)
    pricing_nodes: int     # search nodes per pricing run (beyond: U from the unexplored nodes)
    mip_max_nodes: int     # branch-and-bound nodes of each improvement MILP
    cut_rounds: int        # lazy hole-cut rounds of the improvement MILP (δ > 0)
    smoothing: float       # Wentges dual smoothing: weight of the best bound's duals (0: none)

    @classmethod
    def from_config(cls, improve: Mapping[str, Any] | None) -> "ColgenParams | None":
        """From config.yaml ``decomposition.improve`` (None, or ``enabled`` false: the phase is off)."""
        if improve is None or not improve.get("enabled", True):
            return None
        return cls(**{f: int(improve[f]) for f in
                      ("rounds", "columns", "pricing_nodes", "mip_max_nodes", "cut_rounds")},
                   smoothing=float(improve["smoothing"]))


@dataclass(frozen=True)
class BoundResult:
    """bound: the proven lower bound (an integer); lp_bound: Σy / max(U, 1) of the best round;
    master: the last restricted master LP's optimum (an upper bound on the LP relaxation over R);
    converged: pricing proved U ≤ 1 (then master is the LP optimum over R); rounds: rounds run;
    rows: |R|; columns: pool size; pricing_nodes: search nodes over all rounds."""

    bound: int
    lp_bound: float
    master: float
    converged: bool
    rounds: int
    rows: int
    columns: int
    pricing_nodes: int


@njit(cache=True)
def _inside(candidates, mark, stamp, balls, ball_of):
    """The candidates (weighted poses) whose ε-ball lies inside the set marked ``stamp``."""
    q = np.empty(len(candidates), dtype=np.int32)
    nq = 0
    for v in candidates:
        if mark[v] != stamp:
            continue
        ok = True
        for w in balls[ball_of[v]]:
            if mark[w] != stamp:
                ok = False
                break
        if ok:
            q[nq] = v
            nq += 1
    return q[:nq]


@njit(cache=True)
def _price(k, eps, arrays, rvis_ptr, rvis_idx, u, pr_ptr, pr_idx, y, node_limit, keep):
    """The pricing search (module docstring) for the ``keep`` heaviest sets of weight > 1 + _TOL.

    Returns (emitted sets, their weights, nodes expanded, bound on the weight of everything
    unexplored: 0 when complete). The cut-off rises from 1 + _TOL to the ``keep``-th best weight
    emitted so far (a subtree at or below it holds none of the ``keep`` best, and U is the best
    weight, so it stays exact); the children of a node are searched heaviest bound first.
    """
    adj_ptr, adj_idx, vis_ptr, vis_idx, feat_ptr, feat_idx = arrays
    n = len(adj_ptr) - 1
    m = len(feat_ptr) - 1
    thresh = 1.0 + _TOL
    # ε-balls of the weighted poses
    support = np.flatnonzero(u > 0)
    ball_of = np.full(n, -1, dtype=np.int64)
    bmark = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int32)
    balls = List.empty_list(types.int32[::1])
    for i in range(len(support)):
        v = support[i]
        ball_of[v] = i
        size = _kernels.ball_into(v, eps, adj_ptr, adj_idx, bmark, i, queue)
        balls.append(queue[:size].copy())
    mark = np.full(n, -1, dtype=np.int64)  # node / component membership stamps
    lmark = np.full(n, -1, dtype=np.int64)  # label_components' stamps
    rstamp = np.full(len(y), -1, dtype=np.int64)
    cnt = np.zeros(m, dtype=np.int64)
    touched = np.empty(m, dtype=np.int32)
    acc = np.zeros(m, dtype=np.float64)
    acc_list = np.empty(m, dtype=np.int32)
    stamp = 0
    lstamp = 0
    seen = Dict.empty(key_type=_KEY, value_type=types.int64)
    stack = List.empty_list(types.int32[::1])
    stack_ub = List.empty_list(types.float64)
    out = List.empty_list(types.int32[::1])
    out_w = List.empty_list(types.float64)
    top = np.zeros(keep, dtype=np.float64)  # the keep best weights emitted (0: none yet)
    ch = List.empty_list(types.int32[::1])
    ch_ub = List.empty_list(types.float64)

    for f in range(m):  # roots: components of single areas, where weighted poses may see f
        s = 0.0
        members = feat_idx[feat_ptr[f]:feat_ptr[f + 1]]
        for v in members:
            if u[v] > 0 and _kernels.contains(rvis_idx, rvis_ptr[v], rvis_ptr[v + 1], f):
                s += u[v]
        if s <= thresh:
            continue
        starts = _kernels.label_components(members.copy(), adj_ptr, adj_idx, lmark, lstamp, queue)
        lstamp += 2
        for c in range(len(starts) - 1):
            comp = np.sort(queue[starts[c]:starts[c + 1]])
            stamp += 1
            for v in comp:
                mark[v] = stamp
            cand = np.empty(len(comp), dtype=np.int32)
            nc = 0
            for v in comp:
                if u[v] > 0:
                    cand[nc] = v
                    nc += 1
            ub = 0.0
            for v in _inside(cand[:nc], mark, stamp, balls, ball_of):
                ub += u[v]
            if ub > thresh:
                stack.append(comp)
                stack_ub.append(ub)
    nodes = 0
    while len(stack) > 0:
        p = stack.pop()
        ub_p = stack_ub.pop()
        if ub_p <= max(thresh, top.min()):
            continue
        key = _hash(p)
        if key in seen:
            continue
        seen[key] = 1
        nodes += 1
        if nodes > node_limit:
            rest = ub_p
            for x in stack_ub:
                rest = max(rest, x)
            return out, out_w, nodes - 1, rest
        stamp += 1
        ps = stamp
        cand = np.empty(len(p), dtype=np.int32)
        nc = 0
        for v in p:
            mark[v] = ps
            if u[v] > 0:
                cand[nc] = v
                nc += 1
        q = _inside(cand[:nc], mark, ps, balls, ball_of)
        n_t = 0
        for v in p:
            for e in range(vis_ptr[v], vis_ptr[v + 1]):
                g = vis_idx[e]
                if cnt[g] == 0:
                    touched[n_t] = g
                    n_t += 1
                cnt[g] += 1
        n_common = 0
        for i in range(n_t):
            if cnt[touched[i]] == len(p):
                n_common += 1
        if n_common >= k:
            w = 0.0
            for v in q:
                for e in range(pr_ptr[v], pr_ptr[v + 1]):
                    r = pr_idx[e]
                    if rstamp[r] != ps:
                        rstamp[r] = ps
                        w += y[r]
            if w > thresh and w > top.min():
                out.append(p)
                out_w.append(w)
                top[np.argmin(top)] = w
        else:
            n_acc = 0
            for v in q:
                for e in range(rvis_ptr[v], rvis_ptr[v + 1]):
                    g = rvis_idx[e]
                    if cnt[g] < len(p):
                        if acc[g] == 0.0:
                            acc_list[n_acc] = g
                            n_acc += 1
                        acc[g] += u[v]
            for i in range(n_acc):
                g = acc_list[i]
                if acc[g] <= max(thresh, top.min()):
                    continue
                sub = np.empty(cnt[g], dtype=np.int32)
                j = 0
                for v in p:
                    if _kernels.contains(vis_idx, vis_ptr[v], vis_ptr[v + 1], g):
                        sub[j] = v
                        j += 1
                starts = _kernels.label_components(sub, adj_ptr, adj_idx, lmark, lstamp, queue)
                lstamp += 2
                for c in range(len(starts) - 1):
                    child = np.sort(queue[starts[c]:starts[c + 1]])
                    stamp += 1
                    for v in child:
                        mark[v] = stamp
                    ub = 0.0
                    for v in _inside(q, mark, stamp, balls, ball_of):
                        ub += u[v]
                    if ub > max(thresh, top.min()) and _hash(child) not in seen:
                        ch.append(child)
                        ch_ub.append(ub)
            for i in range(n_acc):
                acc[acc_list[i]] = 0.0
            if len(ch) > 0:  # lightest first onto the stack: the heaviest is searched next
                ubs = np.empty(len(ch_ub), dtype=np.float64)
                for i in range(len(ch_ub)):
                    ubs[i] = ch_ub[i]
                for i in np.argsort(ubs, kind="mergesort"):
                    stack.append(ch[i])
                    stack_ub.append(ubs[i])
                ch = List.empty_list(types.int32[::1])
                ch_ub = List.empty_list(types.float64)
        for i in range(n_t):
            cnt[touched[i]] = 0
    return out, out_w, nodes, 0.0


@njit(cache=True)
def _grow_to_component(region, landmark, arrays, mark, stamp, queue):
    """The component of {u : landmark ⊆ F_u} that contains the connected ``region``, sorted."""
    adj_ptr, adj_idx, vis_ptr, vis_idx, feat_ptr, feat_idx = arrays
    members = _kernels.area_of(landmark, feat_ptr, feat_idx, vis_ptr, vis_idx)
    starts = _kernels.label_components(members, adj_ptr, adj_idx, mark, stamp, queue)
    v0 = region[0]
    for c in range(len(starts) - 1):
        for i in range(starts[c], starts[c + 1]):
            if queue[i] == v0:
                return np.sort(queue[starts[c]:starts[c + 1]])
    return region.copy()


class _Pool:
    """Candidate regions K and their covered sets C(K) ∩ need (the columns), deduplicated by the
    covered set: of two regions covering the same poses, the first is kept."""

    def __init__(self, world: World, need: np.ndarray, eps: int):
        self.world, self.need, self.eps = world, need, eps
        self.regions: list[np.ndarray] = []
        self.covered: list[np.ndarray] = []
        self._seen: set[bytes] = set()

    def add(self, regions: list[np.ndarray]) -> int:
        """Add regions (sorted int64 pose arrays); returns how many were new."""
        if not regions:
            return 0
        inner = shrink_regions(self.world, regions, self.eps)
        added = 0
        for region, c in zip(regions, inner):
            c = c[self.need[c]]
            key = c.tobytes()
            if not len(c) or key in self._seen:
                continue
            self._seen.add(key)
            self.regions.append(np.asarray(region, dtype=np.int64))
            self.covered.append(c)
            added += 1
        return added

    def cover(self) -> sp.csr_array:
        """poses x columns: 1 where the column covers the pose."""
        ptr, flat = flatten(self.covered)
        return sp.csr_array(sp.csc_array((np.ones(len(flat)), flat.astype(np.int64), ptr),
                                         shape=(self.world.n_poses, len(self.covered))))


class _Rows:
    """The rows R of the relaxation: the k-coverable poses (δ = 0), or hole cuts (δ > 0: a
    connected set S of δ + 1 k-coverable poses, "some pose of S is covered"), one grown by BFS
    from each pose (``exact._hole_cuts``) plus the cuts separated from master solutions."""

    def __init__(self, inc: Incidence, need: np.ndarray, delta: int):
        self.inc, self.need, self.delta = inc, need, delta
        rows = np.flatnonzero(need)
        self.sets = [] if delta == 0 else _hole_cuts(inc, rows, rows, delta)
        self._seen = {c.tobytes() for c in self.sets}
        self._update()

    def _update(self) -> None:
        n = self.inc.n_poses
        if self.delta == 0:
            rows = np.flatnonzero(self.need)
            self.members = sp.csr_array((np.ones(len(rows)), rows, np.arange(len(rows) + 1)),
                                        shape=(len(rows), n))
        else:
            ptr, flat = flatten(self.sets)
            self.members = sp.csr_array((np.ones(len(flat)), flat.astype(np.int64), ptr),
                                        shape=(len(self.sets), n))

    def __len__(self) -> int:
        return self.members.shape[0]

    def matrix(self, cover: sp.csr_array) -> sp.csr_array:
        """rows x columns: 1 where the column covers a pose of the row."""
        return sp.csr_array((self.members @ cover).astype(bool).astype(np.float64))

    def add(self, sets: list[np.ndarray]) -> int:
        new = [s for s in sets if s.tobytes() not in self._seen]
        self._seen.update(s.tobytes() for s in new)
        if new:
            self.sets += new
            self._update()
        return len(new)

    def separate(self, z: np.ndarray, cover: sp.csr_array, x: np.ndarray, limit: int
                 ) -> list[np.ndarray]:
        """Hole cuts the master solution x violates (mass of the columns hitting S < 1): from
        each k-coverable pose with coverage z_v < 1 (fewest first, ties by id), grow S by the
        adjacent k-coverable pose of least coverage (ties by id) to δ + 1 poses; at most
        ``limit`` cuts."""
        if self.delta == 0:
            return []
        inc, need = self.inc, self.need
        low = np.flatnonzero(need & (z < 1 - 1e-6))
        out: list[np.ndarray] = []
        seen: set[bytes] = set()
        for v in low[np.lexsort((low, z[low]))]:
            members, frontier = [int(v)], set()
            while len(members) <= self.delta:
                u = members[-1]
                for w in inc.adj_idx[inc.adj_ptr[u]:inc.adj_ptr[u + 1]]:
                    if need[w] and int(w) not in members:
                        frontier.add(int(w))
                if not frontier:
                    break
                best = min(frontier, key=lambda w: (z[w], w))
                frontier.discard(best)
                members.append(best)
            if len(members) <= self.delta:
                continue
            sset = np.sort(np.asarray(members, dtype=np.int64))
            key = sset.tobytes()
            if key in seen or key in self._seen:
                continue
            hit = np.unique(cover[sset].indices)
            if x[hit].sum() < 1 - 1e-6:
                seen.add(key)
                out.append(sset)
                if len(out) >= limit:
                    break
        return out


def _problem(world: World, k: int, eps: int) -> tuple[Incidence, sp.csr_array, np.ndarray]:
    """(incidence, reduced visibility CSR, k-coverable mask)."""
    inc = Incidence.from_world(world)
    rvis = canonical_visibility(shrink_visibility(world, eps))
    return inc, rvis, np.diff(rvis.indptr) >= k


def _seed_regions(inc: Incidence, dec: Decomposition) -> list[np.ndarray]:
    """The decomposition's regions, each grown to its landmark area's component containing it."""
    arrays = (inc.adj_ptr, inc.adj_idx, inc.vis_ptr, inc.vis_idx, inc.feat_ptr, inc.feat_idx)
    mark = np.full(inc.n_poses, -1, dtype=np.int64)
    queue = np.empty(inc.n_poses, dtype=np.int32)
    out = []
    for i, (r, lm) in enumerate(zip(dec.regions, dec.features)):
        grown = _grow_to_component(np.asarray(r, dtype=np.int32), np.asarray(lm, dtype=np.int32),
                                   arrays, mark, 2 * i, queue)
        out.append(np.asarray(grown, dtype=np.int64))
    return out


def _master(a: sp.csr_array) -> tuple[float, np.ndarray, np.ndarray]:
    """Optimum, solution and row duals (≥ 0) of min Σx, a x ≥ 1, x ≥ 0."""
    res = linprog(np.ones(a.shape[1]), A_ub=-a, b_ub=-np.ones(a.shape[0]), bounds=(0, None),
                  method="highs")
    if res.status != 0:
        raise RuntimeError(f"internal: restricted master LP failed: {res.message}")
    return float(res.fun), res.x, np.maximum(-res.ineqlin.marginals, 0.0)


def _column_generation(world: World, k: int, eps: int, delta: int, dec: Decomposition,
                       params: ColgenParams):
    """The bound (module docstring) and what ``improve`` reuses: (BoundResult, pool, rows, inc,
    need)."""
    inc, rvis, need = _problem(world, k, eps)
    pool = _Pool(world, need, eps)
    pool.add(_seed_regions(inc, dec))
    rows = _Rows(inc, need, delta)
    if len(rows) == 0:
        return BoundResult(0, 0.0, 0.0, True, 0, 0, len(pool.regions), 0), pool, rows, inc, need
    arrays = (inc.adj_ptr, inc.adj_idx, inc.vis_ptr, inc.vis_idx, inc.feat_ptr, inc.feat_idx)
    rvis_ptr, rvis_idx = rvis.indptr.astype(np.int64), rvis.indices.astype(np.int32)
    best_lb, master, converged, nodes_total, rounds, best_rows = 0.0, np.inf, False, 0, 0, 0
    def price(y: np.ndarray):
        """(found sets, their weights, nodes, U) for row weights y ≥ 0."""
        pos = np.flatnonzero(y > 0)
        pose_rows = sp.csr_array(sp.csr_array(rows.members[pos]).T)  # weighted poses -> rows
        u = np.asarray(pose_rows @ y[pos], dtype=np.float64)
        found, weights, nodes, rest = _price(
            k, eps, arrays, rvis_ptr, rvis_idx, u, pose_rows.indptr.astype(np.int64),
            pose_rows.indices.astype(np.int64), y[pos].astype(np.float64), params.pricing_nodes,
            params.columns)
        return found, list(weights), nodes, max(max(weights, default=0.0), rest, 1.0)

    center = np.zeros(0)
    for rounds in range(1, params.rounds + 1):
        cover = pool.cover()
        a = rows.matrix(cover)
        if (np.diff(a.indptr) == 0).any():
            raise RuntimeError("internal: the starting decomposition leaves a row of the bound's "
                               "LP uncovered")
        master, x, y = _master(a)
        center = np.r_[center, np.zeros(len(y) - len(center))]  # new rows start at weight 0
        # Wentges smoothing: price at a point between the best bound's weights and the master's
        # duals (any y >= 0 gives a valid bound); the plain duals only when that adds nothing.
        tried = [params.smoothing * center + (1 - params.smoothing) * y, y] if center.any() else [y]
        new_columns, priced_out, top = 0, False, 1.0
        for point in tried:
            found, weights, nodes, top = price(point)
            nodes_total += nodes
            lb = float(point.sum()) / top
            if lb > best_lb:
                best_lb, best_rows, center = lb, len(rows), point
            order = np.argsort(-np.asarray(weights), kind="mergesort")[:params.columns]
            new_columns = pool.add([np.asarray(found[i], dtype=np.int64) for i in order])
            priced_out = point is y and top <= 1.0 + _TOL
            if new_columns:
                break
        new_rows = 0
        if priced_out:  # only cuts for a master that is the LP optimum over the rows
            z = np.asarray(cover @ x)
            new_rows = rows.add(rows.separate(z, cover, x, params.columns))
        converged = priced_out and new_rows == 0
        _LOG.debug("round %d: rows %d, columns %d, master %.3f, bound %.3f (U %.3f, %d nodes), "
                   "+%d columns, +%d rows", rounds, len(rows), a.shape[1], master, best_lb, top,
                   nodes, new_columns, new_rows)
        if converged or (new_columns == 0 and new_rows == 0):
            break
    bound = int(np.ceil(best_lb - 1e-6))
    result = BoundResult(bound, best_lb, master, converged, rounds, best_rows, len(pool.regions),
                         nodes_total)
    return result, pool, rows, inc, need


def lower_bound(world: World, k: int, eps: int, delta: int, start: Decomposition,
                params: ColgenParams) -> BoundResult:
    """A proven lower bound on the minimum ε-overlapping decomposition with every hole ≤ δ
    (module docstring). ``start`` must be such a decomposition (its regions seed the master LP)."""
    return _column_generation(world, k, eps, delta, start, params)[0]


def improve(world: World, k: int, eps: int, delta: int, start: Decomposition,
            params: ColgenParams) -> tuple[Decomposition, BoundResult]:
    """Price and branch from ``start`` (module docstring): a decomposition with at most as many
    regions (holes not listed: the caller measures them), every hole ≤ δ, and the bound found on
    the way."""
    result, pool, rows, inc, need = _column_generation(world, k, eps, delta, start, params)
    if len(start) <= result.bound or not pool.regions:
        return start, result
    cover = pool.cover()
    poses = np.flatnonzero(need)
    x = None
    for _ in range(max(params.cut_rounds, 1)):
        a = rows.matrix(cover)
        res = milp(np.ones(a.shape[1]), integrality=np.ones(a.shape[1]), bounds=Bounds(0, 1),
                   constraints=[LinearConstraint(a, lb=1, ub=np.inf)],
                   options={"node_limit": int(params.mip_max_nodes), "disp": False})
        if res.x is None or (res.x > 0.5).sum() >= len(start):
            return start, result
        x = res.x > 0.5
        open_ = poses[cover[poses] @ x == 0]
        big = [h for h in components(inc, open_) if len(h) > delta]
        if not big or not rows.add([s for h in big for s in _hole_cuts(inc, h, h, delta)]):
            break
        x = None
    if x is None or big:
        return start, result
    regions, features = [], []
    for c in np.flatnonzero(x):
        region = pool.regions[c]
        common = np.asarray(_kernels.common_of(region.astype(np.int32), inc.vis_ptr, inc.vis_idx),
                            dtype=np.int64)
        regions.append(region)
        features.append(_landmark(common, inc.area_sizes, k))
    return Decomposition(regions, features), result
