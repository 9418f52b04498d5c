"""Best fit of camera rotations from pairwise rotations with quaternions ([D0] §6.1.3, SPEC §3.3).

Unknowns are the unit quaternions q_i of R_i (world_from_cam_i, w-first). Each pair (i, j) with
measured relative orientation q_ij (R_ij = R_iᵀ R_j = cam_i_from_cam_j) gives the linear
quaternion equation q_j − q_i q_ij = 0, four real rows √w (E_j − Rm(q_ij) E_i) of the system Q.
We minimise ‖Q q‖² subject to ‖q_i‖ = 1:

1. Initial guess: q_root = 1 and propagation along a spanning tree grown over a consistent
   subset of the pairs (the thesis's "consistent subset of constraints"): cameras are placed in
   order of the weight of their pairs to placed cameras, each by the consensus of those pairs.
   A maximum-weight spanning tree is not enough here: repeated posters make wrong pairs with
   many inliers, and one wrong tree edge rotates a whole subtree into a local minimum of the
   fit (5 % random wrong pairs on a 25 × 12 grid: 12.6° median error after refinement).
2. Refinement: sign alignment of every q_ij so that ⟨q_i q_ij, q_j⟩ ≥ 0 (q and −q are the
   same rotation), then Riemannian Newton on the product of unit spheres: with q_k ←
   normalise(q_k + B_k δ_k), B_k an orthonormal basis of the tangent space at q_k, each step is
   one sparse linear solve over all cameras at once (gauge: δ_root = 0), with the curvature of
   the unit-norm constraints in the Hessian and step halving if the cost would rise. First-
   order schemes (block-coordinate or power iteration) need thousands of sweeps where parts of
   the graph are tied only by weak pairs, such as the heading prior between images of a pose.
3. Robustness: each round keeps the pairs whose residual angle between q_i q_ij and q_j is
   within a threshold (a pair dropped earlier comes back when the solution moves towards it)
   and takes one Newton step from the current solution on the kept pairs; once the kept set
   no longer changes, the fit is refined to convergence. The threshold starts at
   2^(rounds−1) × max_residual_deg (also the consensus tolerance of step 1) and halves each
   round down to max_residual_deg; there the loop repeats until the kept set no longer
   changes. A pair may come with alternative hypotheses (the two decompositions of a planar
   homography); each round keeps at most one of them, the one closest to the solution. Only
   the largest connected component of the kept pairs is registered; the gauge is fixed by
   q = 1 for its first camera.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from .. import quaternion as quat


@dataclass(frozen=True)
class RotationFit:
    """Fitted orientations and what the robust loop kept.

    q_world_from_cam: (n, 4) w-first unit quaternions of R_i; NaN for unregistered cameras.
    registered:       (n,) bool, cameras in the fitted component.
    kept:             (r,) bool, pairs used in the final fit.
    residual_deg:     (r,) angle between q_i q_ij and q_j at the solution (NaN if unregistered).
    iterations:       Newton steps of the final fit.
    """

    q_world_from_cam: np.ndarray
    registered: np.ndarray
    kept: np.ndarray
    residual_deg: np.ndarray
    iterations: int


def largest_pose_component(n: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Boolean mask of the cameras in the largest connected component of the pairs (i, j)."""
    if len(i) == 0:
        return np.zeros(n, dtype=bool)
    g = sp.csr_array((np.ones(len(i)), (i, j)), shape=(n, n))
    _, labels = connected_components(g, directed=False)
    sizes = np.bincount(labels)
    return labels == np.argmax(sizes)


def system_matrix(n: int, i: np.ndarray, j: np.ndarray, q_ij: np.ndarray,
                  w: np.ndarray) -> sp.csr_array:
    """The thesis's Q (4r, 4n): blocks √w_e (E_j − Rm(q_ij) E_i); ‖Q q‖² is the fit's cost."""
    r = len(i)
    sw = np.sqrt(w)
    rm = -quat.right_matrix(q_ij) * sw[:, None, None]  # (r, 4, 4)
    rows_blk = 4 * np.arange(r)[:, None, None] + np.arange(4)[None, :, None]
    cols_i = 4 * i[:, None, None] + np.arange(4)[None, None, :]
    ident_rows = (4 * np.arange(r)[:, None] + np.arange(4)).ravel()
    ident_cols = (4 * j[:, None] + np.arange(4)).ravel()
    rows = np.concatenate([np.broadcast_to(rows_blk, rm.shape).ravel(), ident_rows])
    cols = np.concatenate([np.broadcast_to(cols_i, rm.shape).ravel(), ident_cols])
    vals = np.concatenate([rm.ravel(), np.repeat(sw, 4)])
    return sp.csr_array((vals, (rows, cols)), shape=(4 * r, 4 * n))


def _incidence(n: int, i: np.ndarray, j: np.ndarray):
    """Per camera: its pairs, the other camera, and whether it is the pair's first camera."""
    ends = np.concatenate([i, j])
    order = np.argsort(ends, kind="stable")
    edge = np.tile(np.arange(len(i)), 2)[order]
    other = np.concatenate([j, i])[order]
    first = np.repeat([True, False], len(i))[order]
    ptr = np.searchsorted(ends[order], np.arange(n + 1))
    return ptr, edge, other, first


def _vote(k: int, q: np.ndarray, known: np.ndarray, inc, rel: np.ndarray, w: np.ndarray,
          cos_half_tol: float) -> np.ndarray:
    """q_k from its pairs to cameras in ``known``: the weighted mean of the largest group of
    candidates q_o q_ok (or q_o q̄_ko; ``rel`` holds q_ok or q̄_ko per incidence) that agree
    within the tolerance. Groups are compared by their number of pairs (weight only breaks
    ties): several independent pairs that agree are more trustworthy than one heavy pair."""
    ptr, edge, other, _ = inc
    sl = slice(ptr[k], ptr[k + 1])
    m = known[other[sl]]
    if not m.any():  # no placed neighbour (an isolated root): nothing to vote with
        return q[k]
    e, o = edge[sl][m], other[sl][m]
    cand = quat.multiply(q[o], rel[sl][m])
    dots = cand @ cand.T
    agree = np.abs(dots) >= cos_half_tol
    we = w[e]
    votes = agree.sum(axis=1) + (agree @ we) / (we.sum() + 1.0)  # count, then weight
    best = int(np.argmax(votes))
    sel = agree[best]
    mean = ((we[sel] * np.sign(dots[best, sel]))[:, None] * cand[sel]).sum(axis=0)
    return mean / np.linalg.norm(mean)


def consensus_guess(n: int, i: np.ndarray, j: np.ndarray, q_ij: np.ndarray, w: np.ndarray,
                    root: int, tol_deg: float, max_sweeps: int = 10) -> np.ndarray:
    """Initial orientations from a spanning tree grown over a consistent subset of pairs.

    q_root = 1. The next camera placed is the one with the greatest weight of pairs to cameras
    already placed; it takes the weighted mean of the largest group of candidate orientations
    (one per such pair) that agree within ``tol_deg``, so a single wrong pair, however heavy,
    cannot place a camera that has other pairs. Sweeps then re-vote every camera against all
    its neighbours, the root included, until no camera moves by more than tol_deg / 10 (at most
    ``max_sweeps``): this repairs the first cameras, placed when they had one candidate only,
    and whatever they misled. The result is rotated back to q_root = 1. Cameras not connected to
    ``root`` stay NaN.
    """
    inc = _incidence(n, i, j)
    ptr, edge, other, first = inc
    rel = np.where(first[:, None], quat.conjugate(q_ij[edge]), q_ij[edge])
    cos_half_tol = float(np.cos(np.radians(tol_deg) / 2.0))
    q = np.full((n, 4), np.nan)
    placed = np.zeros(n, dtype=bool)
    support = np.zeros(n)
    heap: list[tuple[float, int]] = [(0.0, root)]
    while heap:
        s, k = heapq.heappop(heap)
        if placed[k] or -s != support[k]:
            continue  # stale entry
        q[k] = quat.IDENTITY if k == root else _vote(k, q, placed, inc, rel, w, cos_half_tol)
        placed[k] = True
        sl = slice(ptr[k], ptr[k + 1])
        for e, o in zip(edge[sl].tolist(), other[sl].tolist()):
            if not placed[o]:
                support[o] += w[e]
                heapq.heappush(heap, (-support[o], o))
    order = np.flatnonzero(placed).tolist()
    for _ in range(max_sweeps):
        before = q.copy()
        for k in order:
            q[k] = _vote(k, q, placed, inc, rel, w, cos_half_tol)
        if np.nanmax(quat.angle_deg(q[order], before[order]), initial=0.0) < tol_deg / 10:
            break
    return quat.multiply(quat.conjugate(q[root]), q)  # q_root = 1 again


def align_signs(q: np.ndarray, i: np.ndarray, j: np.ndarray, q_ij: np.ndarray) -> np.ndarray:
    """q_ij with its sign flipped wherever ⟨q_i q_ij, q_j⟩ < 0."""
    dot = np.sum(quat.multiply(q[i], q_ij) * q[j], axis=1)
    return np.where((dot < 0)[:, None], -q_ij, q_ij)


def _tangent_basis(q: np.ndarray) -> np.ndarray:
    """(n, 4, 3) orthonormal bases of the tangent spaces: columns (0, e_k) q, k = 1..3."""
    pure = np.zeros((3, 4))
    pure[:, 1:] = np.eye(3)
    return np.stack([quat.multiply(np.broadcast_to(e, q.shape), q) for e in pure], axis=-1)


def _jacobian(n: int, i: np.ndarray, j: np.ndarray, q_ij: np.ndarray, w: np.ndarray,
              q: np.ndarray, root: int) -> sp.csr_array:
    """d(Q q)/dδ for q_k ← q_k + B_k δ_k, without the gauge camera's columns: (4r, 3(n−1))."""
    r = len(i)
    B = _tangent_basis(q)
    sw = np.sqrt(w)[:, None, None]
    blk_j = sw * B[j]
    blk_i = -sw * (quat.right_matrix(q_ij) @ B[i])
    col = np.full(n, -1)
    col[np.arange(n) != root] = 3 * np.arange(n - 1)
    rows = (4 * np.arange(r)[:, None, None] + np.arange(4)[None, :, None]).repeat(3, axis=2)
    parts = []
    for cam, blk in ((j, blk_j), (i, blk_i)):
        ok = col[cam] >= 0
        cols = np.broadcast_to(col[cam][ok, None, None] + np.arange(3), (ok.sum(), 4, 3))
        parts.append((rows[ok].ravel(), cols.ravel(), blk[ok].ravel()))
    rr, cc, vv = (np.concatenate(x) for x in zip(*parts))
    return sp.csr_array((vv, (rr, cc)), shape=(4 * r, 3 * (n - 1)))


def refine(q0: np.ndarray, i: np.ndarray, j: np.ndarray, q_ij: np.ndarray, w: np.ndarray,
           tol: float, max_iterations: int, root: int = 0) -> tuple[np.ndarray, int]:
    """Riemannian Newton on the product of unit spheres from q0 (rows finite, signs aligned).

    With q_k ← normalise(q_k + B_k δ_k) (δ_root = 0) and r = Q q, the gradient of ‖Q q‖² is
    2 Jᵀ r (J = Q B) and its Hessian 2 (JᵀJ − Λ), Λ = diag(q_k · (Qᵀ r)_k) the curvature of the
    unit-norm constraints. Dropping Λ (Gauss–Newton) is not enough here: wrong-but-kept pairs
    leave large residuals whose curvature swamps weak directions, such as the heading prior
    between images of one pose, and Gauss–Newton then crawls. Each step halves while the cost
    would rise and falls back to the Gauss–Newton direction if the Newton one cannot lower it.
    Stops when a step lowers ‖Q q‖² by less than ``tol`` times its value (or by less than 1e-15
    of the total weight), or after ``max_iterations`` steps.
    """
    n = len(q0)
    Q = system_matrix(n, i, j, q_ij, w)
    q = q0.copy()
    r = Q @ q.ravel()
    cost = float(r @ r)
    floor = 1e-15 * float(np.sum(w))
    free = np.arange(n) != root
    for it in range(1, max_iterations + 1):
        J = _jacobian(n, i, j, q_ij, w, q, root)
        JtJ = (J.T @ J).tocsc()
        lam = np.sum(q * (Q.T @ r).reshape(n, 4), axis=1)[free]
        g = J.T @ r
        B = _tangent_basis(q)
        for H in (JtJ - sp.diags(np.repeat(lam, 3)), JtJ):
            step = np.zeros((n, 3))
            lu = splu(H.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1,
                      options={"SymmetricMode": True})  # symmetric: prefer diagonal pivots
            step[free] = lu.solve(-g).reshape(-1, 3)
            cand, new_cost = _line_search(Q, q, B, step, cost)
            if new_cost <= cost:
                break
        else:
            return q, it
        q, decrease, cost = cand, cost - new_cost, new_cost
        r = Q @ q.ravel()
        if decrease <= tol * cost + floor:
            return q, it
    return q, max_iterations


def _line_search(Q: sp.csr_array, q: np.ndarray, B: np.ndarray, step: np.ndarray,
                 cost: float) -> tuple[np.ndarray, float]:
    """The first of step, step/2, … (30 halvings) that does not raise the cost, else the last."""
    for _ in range(30):
        cand = q + np.einsum("nab,nb->na", B, step)
        cand /= np.linalg.norm(cand, axis=1, keepdims=True)
        new_cost = float(np.sum((Q @ cand.ravel()) ** 2))
        if new_cost <= cost or not np.all(np.isfinite(cand)):
            break
        step = step / 2
    return cand, new_cost


def residuals_deg(q: np.ndarray, i: np.ndarray, j: np.ndarray, q_ij: np.ndarray) -> np.ndarray:
    """Angle between q_i q_ij and q_j per pair (degrees; NaN where an endpoint is unknown)."""
    return quat.angle_deg(quat.multiply(q[i], q_ij), q[j])


def _refine_component(n: int, i: np.ndarray, j: np.ndarray, q_ij: np.ndarray, w: np.ndarray,
                      kept: np.ndarray, q: np.ndarray, tol: float, max_iterations: int
                      ) -> tuple[np.ndarray, np.ndarray, int]:
    """Refine q (warm start) on the largest component of the kept pairs; NaN elsewhere."""
    comp = largest_pose_component(n, i[kept], j[kept]) & np.all(np.isfinite(q), axis=1)
    use = kept & comp[i] & comp[j]
    out = np.full((n, 4), np.nan)
    if not np.any(use):
        return out, comp, 0
    cams = np.flatnonzero(comp)
    local = np.full(n, -1)
    local[cams] = np.arange(len(cams))
    li, lj = local[i[use]], local[j[use]]
    q0 = q[cams]
    signed = align_signs(q0, li, lj, q_ij[use])
    qc, iterations = refine(q0, li, lj, signed, w[use], tol, max_iterations)
    out[cams] = quat.multiply(quat.conjugate(qc[0]), qc)  # gauge: first camera = identity
    return out, comp, iterations


def fit_rotations(n: int, i: np.ndarray, j: np.ndarray, q_ij: np.ndarray, w: np.ndarray, *,
                  max_residual_deg: float, robust_rounds: int, tol: float = 1e-10,
                  max_iterations: int = 50, fixed: np.ndarray | None = None,
                  group: np.ndarray | None = None) -> RotationFit:
    """Robust weighted quaternion fit of n camera orientations from pairs (i, j, q_ij, w).

    q_ij (r, 4) w-first unit quaternions of R_ij = cam_i_from_cam_j; w (r,) positive weights;
    ``fixed`` (r,) bool marks prior pairs that the robust loop never drops. ``group`` (r,) ids
    alternative hypotheses of one measurement (rows with the same id): all take part in the
    consensus of the initial guess, and each round keeps at most the one closest to the
    current solution.
    """
    i, j = np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64)
    q_ij = np.asarray(q_ij, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    if len(w) and not (np.all(np.isfinite(w)) and np.all(w > 0)):
        raise ValueError("pair weights must be finite and positive")
    if robust_rounds < 1:
        raise ValueError("robust_rounds must be at least 1")
    fixed = np.zeros(len(i), dtype=bool) if fixed is None else np.asarray(fixed, dtype=bool)
    group = np.arange(len(i)) if group is None else np.asarray(group, dtype=np.int64)
    thresholds = [max_residual_deg * 2.0**k for k in reversed(range(robust_rounds))]
    comp = largest_pose_component(n, i, j)
    root = int(np.argmax(comp))
    q = consensus_guess(n, i, j, q_ij, w, root, thresholds[0])
    kept = fixed | _best_in_group(residuals_deg(q, i, j, q_ij), group, thresholds[0])
    for k in range(2 * robust_rounds):  # one Newton step per round: the kept set moves little
        q, comp, _ = _refine_component(n, i, j, q_ij, w, kept, q, tol, 1)
        res = residuals_deg(q, i, j, q_ij)
        new_kept = fixed | _best_in_group(res, group, thresholds[min(k + 1, robust_rounds - 1)])
        if k >= robust_rounds - 1 and np.array_equal(new_kept, kept):
            break
        kept = new_kept
    q, comp, iterations = _refine_component(n, i, j, q_ij, w, kept, q, tol, max_iterations)
    res = residuals_deg(q, i, j, q_ij)
    return RotationFit(q, comp, kept, res, iterations)


def _best_in_group(res: np.ndarray, group: np.ndarray, threshold: float) -> np.ndarray:
    """Rows within ``threshold`` that have the smallest residual of their group (first on ties)."""
    r = np.where(np.isfinite(res), res, np.inf)
    order = np.lexsort((np.arange(len(r)), r, group))
    first = np.r_[True, group[order][1:] != group[order][:-1]][: len(r)]
    best = np.zeros(len(r), dtype=bool)
    best[order[first]] = True
    return best & (r <= threshold)
