"""Best fit of camera positions from pairwise translation directions ([D0] §6.1.4, SPEC §3.4–3.5).

Nodes are positions: the images taken at one pose share one node, so a pair of images (i, j) at
poses (u, v) gives the vector equation a_e T_e − (c_v − c_u) = 0, with T_e the unit direction
from c_u to c_v in the world frame (the image's measured direction rotated by its fitted R_i)
and a_e > 0 the unknown distance. With c_gauge = 0 the unknowns are
x = (c_1, …, c_{n−1} without the gauge node, a_1, …, a_r), and the weighted homogeneous system
W A x = 0 is solved for the scale ‖a‖ = 1 of the distances (``solve_system``: the positions are
eliminated, and the smallest eigenvector of what remains found by shift-invert Lanczos at a
tiny negative shift, which keeps the factorised matrix positive definite even when the system
is exactly consistent). SPEC's ‖x‖ = 1 over all unknowns is not invariant to the choice of
gauge node: it rewards positions far from the gauge, and on the room preset it pulled the
neighbours of the gauge (a corner pose) so far that every pair of that pose failed the residual
test (median residual 9° against 1–2° elsewhere) and the pose went unregistered. With ‖a‖ = 1
the positions are, for given distances, their least-squares fit, whichever node is the gauge.
The sign is chosen so that most a_e are positive; the ratio of the two smallest singular values
tells whether the null space is one-dimensional (a unique solution up to scale).

Only nodes reached by the incremental construction of SPEC §3.5 are solved for (see
``fit_positions``), unless a distance prior is given. Directions alone cannot fix the distances
along a chain of parallel directions (a car driving straight, a row of poses): every c_k on the
line may slide, the null space has one dimension per such node, and the thesis's construction
stops after two nodes (a 51-frame forward sequence registered 2 poses). The prior adds one row
√λ_e (a_e − d_e) per pair, with d_e the nominal distance of its poses (poses.csv, or odometry),
which makes the system inhomogeneous and its solution metric (``solve_with_prior``): every node
of the largest component of the kept pairs is then determined, the directions fix everything
they can (a rigid triangle is unchanged by a consistent prior) and the prior only what they
cannot. The weights are inverse variances in metres (``pose_fit`` converts the pair weights). Robustness: a pair whose direction T_e disagrees with c_v − c_u at the
solution by more than a threshold (or whose a_e came out negative) is dropped and the system
solved again; the threshold schedule is the rotation fit's (halving from
2^(rounds−1) × max_residual_deg, then repeating at max_residual_deg until nothing changes).
Nodes left without pairs, outside the largest component of the kept pairs or not reached
incrementally are unregistered. The scale is arbitrary here; ``alignment.align_similarity``
brings the centres onto known positions (the nominal grid of poses.csv).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.linalg import eigh
from scipy.sparse.linalg import LinearOperator, eigsh, splu
from scipy.spatial.transform import Rotation

from .rotation_fit import largest_pose_component

_DENSE_MAGNITUDES = 100  # systems of at most this many pairs are solved densely
_VARIANCE_ROUNDS = 10  # at most this many solves to rescale the direction weights (prior only)


@dataclass(frozen=True)
class TranslationFit:
    """Fitted node positions (arbitrary scale, gauge node at 0) and what the robust loop kept.

    positions:       (n, 3); NaN for unregistered nodes.
    registered:      (n,) bool.
    kept:            (r,) bool, pairs used in the final solve.
    magnitudes:      (r,) fitted a_e (NaN for pairs not used).
    residual_deg:    (r,) angle between T_e and c_v − c_u at the solution (NaN if unregistered).
    singular_ratio:  σ_2 / σ_1 of the two smallest singular values of WA (large = unique; NaN
                     with the distance prior, whose system is not homogeneous).
    rigid:           (n,) bool, registered nodes that the directions alone fix (reached by the
                     incremental construction of SPEC §3.5); the others rest on the prior.
    connected:       (n,) bool, nodes of the largest component of all the given pairs (before
                     any is dropped).
    """

    positions: np.ndarray
    registered: np.ndarray
    kept: np.ndarray
    magnitudes: np.ndarray
    residual_deg: np.ndarray
    singular_ratio: float
    rigid: np.ndarray
    connected: np.ndarray


def world_directions(q_world_from_cam: np.ndarray, image: np.ndarray,
                     t_cam: np.ndarray) -> np.ndarray:
    """T_e = R_i t_ij: directions measured in camera ``image`` rotated into the world frame."""
    R = Rotation.from_quat(q_world_from_cam[image], scalar_first=True)
    return R.apply(t_cam)


def system_matrix(n: int, u: np.ndarray, v: np.ndarray, T: np.ndarray, w: np.ndarray,
                  gauge: int) -> sp.csr_array:
    """W A with rows 3k..3k+2 = √w_k (a_k T_k − c_v + c_u); the gauge node's columns dropped."""
    r = len(u)
    col = np.full(n, -1)
    others = np.flatnonzero(np.arange(n) != gauge)
    col[others] = 3 * np.arange(len(others))
    n_c = 3 * (n - 1)
    rows3 = 3 * np.arange(r)[:, None] + np.arange(3)  # (r, 3)
    sw = np.sqrt(w)[:, None]
    parts = [(rows3, np.broadcast_to(n_c + np.arange(r)[:, None], (r, 3)), sw * T)]
    for node, sign in ((v, -1.0), (u, +1.0)):
        ok = col[node] >= 0
        parts.append((rows3[ok], col[node][ok, None] + np.arange(3),
                      np.broadcast_to(sign * sw[ok], (ok.sum(), 3))))
    rows = np.concatenate([p[0].ravel() for p in parts])
    cols = np.concatenate([p[1].ravel() for p in parts])
    vals = np.concatenate([np.asarray(p[2]).ravel() for p in parts])
    return sp.csr_array((vals, (rows, cols)), shape=(3 * r, n_c + r))


def solve_system(n: int, u: np.ndarray, v: np.ndarray, T: np.ndarray, w: np.ndarray,
                 gauge: int, rng: np.random.Generator
                 ) -> tuple[np.ndarray, np.ndarray, float]:
    """Positions (n, 3) with c_gauge = 0, magnitudes (r,) with ‖a‖ = 1, and σ_2/σ_1 (the two
    smallest singular values of the system reduced to the magnitudes).

    With M = (WA)ᵀ(WA) in blocks of positions c and magnitudes a, the positions that fit given
    magnitudes best are c = −M_cc⁻¹ M_ca a, which leaves aᵀ S a with the Schur complement
    S = M_aa − M_ac M_cc⁻¹ M_ca to minimise over ‖a‖ = 1: its smallest eigenvector. Small systems
    take a dense eigendecomposition of S; larger ones shift-invert Lanczos, where (S − σ)⁻¹ is
    the magnitude block of (M − σ B)⁻¹, B = diag(0, I), from one sparse factorisation of M.
    """
    WA = system_matrix(n, u, v, T, w, gauge)
    M = (WA.T @ WA).tocsc()
    n_c, dim = 3 * (n - 1), M.shape[0]
    r = dim - n_c
    Mca, Maa = M[:n_c, n_c:].tocsc(), M[n_c:, n_c:].tocsc()
    positions = _factorise(M[:n_c, :n_c])
    eps = 1e-9 * float(M.diagonal().mean())  # the shift, and the floor of the eigenvalues
    if r <= _DENSE_MAGNITUDES:
        S = Maa.toarray() - Mca.T @ positions.solve(Mca.toarray())
        vals, vecs = eigh((S + S.T) / 2, subset_by_index=[0, min(1, r - 1)])
    else:
        # minimum-degree ordering eliminates the magnitudes (6 neighbours each) first: ~50x
        # less fill-in than the default ordering at the size of the room
        full = _factorise(M + eps * sp.diags(np.r_[np.zeros(n_c), np.ones(r)], format="csc"))

        def inverse(y: np.ndarray) -> np.ndarray:  # (S + eps)⁻¹ y
            return full.solve(np.r_[np.zeros(n_c), y.ravel()])[n_c:]

        def schur(y: np.ndarray) -> np.ndarray:
            return Maa @ y.ravel() - Mca.T @ positions.solve(Mca @ y.ravel())

        vals, vecs = eigsh(LinearOperator((r, r), matvec=schur, dtype=np.float64), k=2,
                           sigma=-eps, which="LM",
                           OPinv=LinearOperator((r, r), matvec=inverse, dtype=np.float64),
                           v0=rng.standard_normal(r))
    order = np.argsort(vals)
    vals, a = np.clip(vals[order], 0.0, None), vecs[:, order[0]]
    if np.count_nonzero(a < 0) > len(a) / 2:
        a = -a
    pos = np.zeros((n, 3))
    pos[np.arange(n) != gauge] = -positions.solve(Mca @ a).reshape(-1, 3)
    # σ_2/σ_1, both floored at eps: ≈ 1 for a 2-D null space, huge for an exact unique one
    ratio = float(np.sqrt((vals[-1] + eps) / (vals[0] + eps))) if len(vals) == 2 else float("inf")
    return pos, a, ratio


def solve_with_prior(n: int, u: np.ndarray, v: np.ndarray, T: np.ndarray, w: np.ndarray,
                     distance: np.ndarray, prior_weight: np.ndarray, gauge: int
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Positions (n, 3) with c_gauge = 0 and distances (r,) minimising
    Σ k w_e ‖a_e T_e − (c_v − c_u)‖² + Σ λ_e (a_e − d_e)² subject to Σ a_e = Σ d_e: the
    thesis's rows plus the distance prior, a sparse linear least-squares problem with one linear
    constraint (normal equations, one sparse factorisation, two solves; positive definite when
    the pairs connect all n nodes and every λ_e > 0).

    The direction rows' residuals shrink with the scale of the solution, so without the
    constraint every distance comes out shorter than the prior's (on room-tiny 1/1500 of it: the
    prior's pull is weak against directions weighted as precisely as rotations). ``k`` ≤ 1 then
    lowers the direction weights until their weighted residuals are no larger than expected, 2
    per pair (a one-sided variance-component estimate, a few solves), so that the prior, not the
    directions' noise, decides the distances along chains of parallel directions."""
    r = len(u)
    n_c = 3 * (n - 1)
    P = sp.csr_array((np.sqrt(prior_weight), (np.arange(r), n_c + np.arange(r))),
                     shape=(r, n_c + r))
    b = np.r_[np.zeros(3 * r), np.sqrt(prior_weight) * distance]
    e = np.r_[np.zeros(n_c), np.ones(r)]
    k = 1.0
    for _ in range(_VARIANCE_ROUNDS):
        WA = system_matrix(n, u, v, T, k * w, gauge)
        A = sp.vstack([WA, P]).tocsr()
        lu = _factorise((A.T @ A).tocsc())
        x, y = lu.solve(A.T @ b), lu.solve(e)
        x = x + (distance.sum() - e @ x) / (e @ y) * y  # the constraint, by its multiplier
        chi2 = float(np.sum((WA @ x) ** 2)) / (2 * r)
        if chi2 < 1.01:  # only ever lowered: consistent directions may fit far better than
            break        # their weights say, and need no rescaling
        k /= chi2
    pos = np.zeros((n, 3))
    pos[np.arange(n) != gauge] = x[:n_c].reshape(-1, 3)
    return pos, x[n_c:]


def _factorise(A: sp.spmatrix):
    """Sparse LU of a symmetric positive (semi)definite matrix, preferring diagonal pivots."""
    return splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1,
                options={"SymmetricMode": True})


def direction_residuals_deg(pos: np.ndarray, u: np.ndarray, v: np.ndarray,
                            T: np.ndarray) -> np.ndarray:
    """Angle between T_e and c_v − c_u (degrees; NaN where a node is unknown or c_u = c_v)."""
    d = pos[v] - pos[u]
    ang = np.degrees(np.arctan2(np.linalg.norm(np.cross(d, T), axis=1), np.sum(d * T, axis=1)))
    return np.where(np.linalg.norm(d, axis=1) > 0, ang, np.nan)


def fit_positions(n: int, u: np.ndarray, v: np.ndarray, T: np.ndarray, w: np.ndarray, *,
                  max_residual_deg: float, robust_rounds: int, parallel_deg: float,
                  rng: np.random.Generator, prior_distance: np.ndarray | None = None,
                  prior_weight: np.ndarray | None = None) -> TranslationFit:
    """Robust weighted fit of n node positions from unit directions T_e (from node u_e to v_e).

    Without a prior, each solve covers only the nodes that the incremental construction (SPEC
    §3.5, started from the heaviest kept pair) reaches within the largest component of the kept
    pairs: there the solution is unique up to scale, whereas a node tied by parallel directions
    only would let the null space grow and smear every position. With ``prior_distance`` d_e and
    ``prior_weight`` λ_e (r,) per pair, every node of that component is solved for, in the
    units of d_e (``solve_with_prior``).
    """
    u, v = np.asarray(u, dtype=np.int64), np.asarray(v, dtype=np.int64)
    T = np.asarray(T, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    if np.any(u == v):
        raise ValueError("a pair links a node to itself")
    if robust_rounds < 1:
        raise ValueError("robust_rounds must be at least 1")
    thresholds = [max_residual_deg * 2.0**k for k in reversed(range(robust_rounds))]
    kept = np.all(np.isfinite(T), axis=1)
    pos, a, ratio = np.full((n, 3), np.nan), np.full(len(u), np.nan), float("nan")
    connected = largest_pose_component(n, u[kept], v[kept])
    nodes = rigid = np.zeros(n, dtype=bool)
    for k in range(2 * robust_rounds + 1):
        comp = largest_pose_component(n, u[kept], v[kept])
        inner = kept & comp[u] & comp[v]
        if not inner.any():
            nodes = rigid = np.zeros(n, dtype=bool)
            pos[:], a[:] = np.nan, np.nan
            break
        order = np.flatnonzero(inner)
        first = order[np.argmax(w[order])]
        sel = np.r_[first, order[order != first]]
        rigid = incrementally_solvable(n, u[sel], v[sel], T[sel], parallel_deg)
        nodes = rigid if prior_distance is None else comp
        use = kept & nodes[u] & nodes[v]
        idx = np.flatnonzero(nodes)
        local = np.full(n, -1)
        local[idx] = np.arange(len(idx))
        if prior_distance is None:
            lp, a_use, ratio = solve_system(len(idx), local[u[use]], local[v[use]], T[use],
                                            w[use], 0, rng)
        else:
            lp, a_use = solve_with_prior(len(idx), local[u[use]], local[v[use]], T[use], w[use],
                                         prior_distance[use], prior_weight[use], 0)
        pos = np.full((n, 3), np.nan)
        pos[idx] = lp
        a = np.full(len(u), np.nan)
        a[use] = a_use
        res = direction_residuals_deg(pos, u, v, T)
        if k == 2 * robust_rounds:
            break
        new_kept = (res <= thresholds[min(k, robust_rounds - 1)]) & ~(a <= 0)
        if k >= robust_rounds - 1 and np.array_equal(new_kept, kept):
            break
        kept = new_kept
    kept &= nodes[u] & nodes[v]
    res = direction_residuals_deg(pos, u, v, T)
    return TranslationFit(pos, nodes, kept, a, res, ratio, rigid & nodes, connected)


def incrementally_solvable(n: int, u: np.ndarray, v: np.ndarray, T: np.ndarray,
                           parallel_deg: float) -> np.ndarray:
    """Nodes reachable by the thesis's incremental construction (SPEC §3.5), as a bool mask.

    Start from the two nodes of the first pair; repeatedly add a node with measured directions
    to at least two distinct nodes already in the set that are not parallel (their lines differ
    by more than ``parallel_deg``). All True means the noise-free system has a unique solution
    up to scale (sufficient, not necessary).
    """
    u, v = np.asarray(u, dtype=np.int64), np.asarray(v, dtype=np.int64)
    inset = np.zeros(n, dtype=bool)
    if len(u) == 0:
        return inset
    inset[[u[0], v[0]]] = True
    # per node: the other node and the direction towards it
    ends = np.concatenate([u, v])
    others = np.concatenate([v, u])
    dirs = np.concatenate([T, -T])
    order = np.argsort(ends, kind="stable")
    ends, others, dirs = ends[order], others[order], dirs[order]
    ptr = np.searchsorted(ends, np.arange(n + 1))
    cos_par = np.cos(np.radians(parallel_deg))
    changed = True
    while changed:
        changed = False
        for k in np.flatnonzero(~inset).tolist():
            sl = slice(ptr[k], ptr[k + 1])
            m = inset[others[sl]]
            o, d = others[sl][m], dirs[sl][m]
            if len(np.unique(o)) < 2:
                continue
            not_parallel = np.abs(d @ d.T) < cos_par
            distinct = o[:, None] != o[None, :]
            if np.any(not_parallel & distinct):
                inset[k] = True
                changed = True
    return inset

