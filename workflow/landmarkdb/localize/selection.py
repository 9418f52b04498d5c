"""Same-budget baselines: choose exactly N of the points, from their visibility alone.

Input: the unique (pose, class) visibility pairs of the classes with 3-D points
(``database.visibility_rows``). Each returns N sorted class ids (N larger than the number of
classes is a ValueError), deterministically for a given seed.

* :func:`k_cover` (Li et al. 2010): greedy, each step the point that raises most poses towards K
  chosen points (a pose that sees fewer than K points needs all of them); ties: more
  observations, then lower class id. After cover the remaining budget is filled by observation
  count (ties: class id); a cover larger than N is cut to its first N greedy picks.
* :func:`random_subset`: N classes uniformly without replacement.
* :func:`summarization_ilp` (maplab's landmark summarization): maximize the total observation
  count of the kept points subject to at most N kept and every pose keeping at least
  min(K, its count), each missing observation a slack variable with a penalty larger than the
  whole objective; HiGHS through ``scipy.optimize.milp`` solved to proven optimality (relative
  gap 0) within a branch-and-bound node limit, never a time limit: HiGHS's search is
  deterministic, so a node limit stops at the same incumbent on any machine and load, where a
  wall-clock limit stops wherever the clock runs out (room's four settings: optimal at the root
  node, about 3 s each). A result below N is filled like K-cover.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, milp

from ..logs import log


def _incidence(pose: np.ndarray, cls: np.ndarray) -> tuple[np.ndarray, sp.csr_array]:
    """(sorted class ids, pose x class boolean incidence of unique poses)."""
    classes, col = np.unique(np.asarray(cls, np.int64), return_inverse=True)
    _, row = np.unique(np.asarray(pose, np.int64), return_inverse=True)
    a = sp.csr_array((np.ones(len(col), np.float64), (row, col)), shape=(row.max(initial=-1) + 1,
                                                                           len(classes)))
    a.sum_duplicates()
    a.data[:] = 1.0
    return classes, a


def _check_budget(n: int, n_classes: int) -> None:
    if not 0 <= n <= n_classes:
        raise ValueError(f"budget N = {n} outside [0, {n_classes}] (classes with 3-D points)")


def _fill(chosen: list[int], counts: np.ndarray, n: int) -> np.ndarray:
    """Column indices: ``chosen`` then the most-observed others, exactly n."""
    taken = np.zeros(len(counts), bool)
    taken[chosen] = True
    rest = np.flatnonzero(~taken)
    rest = rest[np.lexsort((rest, -counts[rest]))]
    return np.r_[np.asarray(chosen, np.int64)[:n], rest[: max(0, n - len(chosen))]].astype(np.int64)


def k_cover(pose: np.ndarray, cls: np.ndarray, n: int, k: int) -> np.ndarray:
    """N classes by greedy K-cover of the poses (module doc)."""
    classes, a = _incidence(pose, cls)
    _check_budget(n, len(classes))
    counts = np.asarray(a.sum(axis=0)).ravel()
    need = np.minimum(k, np.asarray(a.sum(axis=1)).ravel())
    a_csc = a.tocsc()
    chosen: list[int] = []
    available = np.ones(len(classes), bool)
    while len(chosen) < n and need.sum() > 0:
        gain = a.T @ (need > 0).astype(np.float64)
        gain[~available] = -1
        best = int(np.lexsort((np.arange(len(classes)), -counts, -gain))[0])
        if gain[best] <= 0:
            break
        chosen.append(best)
        available[best] = False
        need[a_csc.indices[a_csc.indptr[best]:a_csc.indptr[best + 1]]] -= 1
        np.maximum(need, 0, out=need)
    return np.sort(classes[_fill(chosen, counts, n)])


def random_subset(cls: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """N distinct classes drawn uniformly."""
    classes = np.unique(np.asarray(cls, np.int64))
    _check_budget(n, len(classes))
    return np.sort(rng.choice(classes, size=n, replace=False))


def summarization_ilp(pose: np.ndarray, cls: np.ndarray, n: int, k: int,
                      node_limit: int = 10000) -> np.ndarray:
    """N classes by maplab-style landmark summarization (module doc); at most ``node_limit``
    branch-and-bound nodes (then HiGHS's incumbent, logged as not proven optimal)."""
    classes, a = _incidence(pose, cls)
    _check_budget(n, len(classes))
    n_cls, n_pose = len(classes), a.shape[0]
    counts = np.asarray(a.sum(axis=0)).ravel()
    need = np.minimum(k, np.asarray(a.sum(axis=1)).ravel())
    penalty = counts.sum() + 1.0  # one missing observation outweighs every kept observation
    c = np.r_[-counts, np.full(n_pose, penalty)]  # milp minimizes
    budget = LinearConstraint(sp.hstack([sp.csr_array(np.ones((1, n_cls))),
                                         sp.csr_array((1, n_pose))]), -np.inf, n)
    cover = LinearConstraint(sp.hstack([a, sp.eye_array(n_pose)]).tocsr(), need, np.inf)
    res = milp(c, constraints=[budget, cover], integrality=np.r_[np.ones(n_cls), np.zeros(n_pose)],
               bounds=Bounds(np.zeros(n_cls + n_pose), np.r_[np.ones(n_cls), need.astype(float)]),
               options={"node_limit": int(node_limit), "mip_rel_gap": 0.0})
    if res.x is None:
        raise RuntimeError(f"summarization ILP found no solution: {res.message}")
    if res.status != 0:
        log.warning("summarization ILP stopped at %d nodes, not proven optimal: %s", node_limit,
                    res.message)
    kept = np.flatnonzero(res.x[:n_cls] > 0.5)
    kept = kept[np.lexsort((kept, -counts[kept]))].tolist()
    return np.sort(classes[_fill(kept, counts, n)])
