"""Which poses must be covered (SPEC §1.4) and how much of them a decomposition covers."""

from __future__ import annotations

import numpy as np

from ..world import Decomposition, World
from .incidence import canonical_visibility
from .params import check_k
from .reduction import eps_covered, shrink_visibility


def k_coverable(world: World, k: int, eps: int = 0) -> np.ndarray:
    """Boolean mask of V_k = {v : |F̃_v| ≥ k}, F̃ the ε-reduced visibility (SPEC §1.4, [R2])."""
    k = check_k(k)
    reduced = shrink_visibility(world, eps)
    return np.diff(canonical_visibility(reduced).indptr) >= k


def coverage(world: World, decomposition: Decomposition, k: int, eps: int = 0) -> float:
    """Fraction of the k-coverable poses v with N_ε(v) inside some region (1.0 if V_k = ∅)."""
    need = k_coverable(world, k, eps)
    total = int(need.sum())
    if total == 0:
        return 1.0
    covered = eps_covered(world, list(decomposition.regions), eps)
    return float((need & covered).sum()) / total
