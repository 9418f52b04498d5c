"""Redundancy elimination ([D0] §5.4, SPEC §2.6).

Removes, one at a time, the region with the largest minimum overlap count
ℓ(R) = min_{v ∈ R} |{R' ∈ D : v ∈ R'}| while ℓ ≥ 2; ties go to the smaller region, then to the
later-added one (SPEC [U7]). Only poses inside regions are examined, so coverage and holes never
change, and the result is a minimal cover of what was covered.
"""

from __future__ import annotations

from ..world import Decomposition
from . import _cover
from .incidence import flatten


def eliminate_redundant(decomposition: Decomposition, n_poses: int) -> Decomposition:
    """The decomposition without its redundant regions (order of the rest kept)."""
    if not decomposition.regions:
        return decomposition
    ptr, flat = flatten(decomposition.regions)
    keep = _cover.eliminate(ptr, flat, n_poses)
    return Decomposition(
        regions=[r for r, k in zip(decomposition.regions, keep) if k],
        features=[f for f, k in zip(decomposition.features, keep) if k],
        holes=decomposition.holes,
        hole_features=decomposition.hole_features,
    )
