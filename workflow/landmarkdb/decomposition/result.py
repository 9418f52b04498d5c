"""Turn an algorithm's final bookkeeping state into a :class:`Decomposition`."""

from __future__ import annotations

import numpy as np

from ..world import Decomposition


def from_state(state: tuple, k_coverable: np.ndarray) -> Decomposition:
    """Alive regions in order of acceptance, and the uncovered k-coverable poses as hole groups.

    Each uncovered k-coverable pose left U last as part of a rejected candidate (the only other way
    out of U is being covered), so it is filed under that candidate's group and landmark.
    """
    cover, alive, hole_of = state[3], state[7], state[8]
    regions, landmarks, hole_landmarks = state[9], state[10], state[11]
    keep = [r for r in range(len(regions)) if alive[r]]
    uncovered = np.flatnonzero(k_coverable & (cover == 0))
    groups = hole_of[uncovered]
    if len(uncovered) and groups.min() < 0:
        raise RuntimeError("internal: an uncovered k-coverable pose never left U as a hole")
    order = np.argsort(groups, kind="stable")
    ids, starts = np.unique(groups[order], return_index=True)
    holes = np.split(uncovered[order], starts[1:]) if len(ids) else []
    return Decomposition(
        regions=[np.sort(regions[r]).astype(np.int64) for r in keep],
        features=[np.sort(landmarks[r]).astype(np.int64) for r in keep],
        holes=[np.sort(h).astype(np.int64) for h in holes],
        hole_features=[np.sort(hole_landmarks[g]).astype(np.int64) for g in ids],
    )
