"""The world instance <G, F, {F_v}> of the region-decomposition problem (SPEC §1.1).

A world is a pose graph plus a sparse pose x feature visibility incidence. Every decomposition
algorithm, the simulator and the image pipeline meet at this type.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class World:
    """Pose graph G and visibility sets F_v.

    adjacency:  (n_poses, n_poses) symmetric boolean CSR array, no self loops.
    visibility: (n_poses, n_features) boolean CSR array; row v is F_v.
    positions:  optional (n_poses, 2) metric positions, used only for plots and reports.
    """

    adjacency: sp.csr_array
    visibility: sp.csr_array
    positions: np.ndarray | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        n = self.adjacency.shape[0]
        if self.adjacency.shape != (n, n):
            raise ValueError(f"adjacency must be square, got {self.adjacency.shape}")
        if self.visibility.shape[0] != n:
            raise ValueError(
                f"visibility has {self.visibility.shape[0]} rows but the pose graph has {n} poses"
            )
        if self.positions is not None and self.positions.shape != (n, 2):
            raise ValueError(f"positions must have shape ({n}, 2), got {self.positions.shape}")

    @property
    def n_poses(self) -> int:
        return self.adjacency.shape[0]

    @property
    def n_features(self) -> int:
        return self.visibility.shape[1]

    @classmethod
    def from_sets(
        cls,
        edges: list[tuple[int, int]],
        visible: list[set[int] | list[int]],
        n_features: int | None = None,
        positions: np.ndarray | None = None,
    ) -> World:
        """Build a world from an edge list and one feature set per pose (handy for hand-made cases)."""
        n = len(visible)
        e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        ones = np.ones(2 * len(e), dtype=bool)
        adj = sp.csr_array(
            (ones, (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n), dtype=bool
        )
        rows = np.repeat(np.arange(n), [len(s) for s in visible])
        cols = np.fromiter((f for s in visible for f in sorted(s)), dtype=np.int64, count=len(rows))
        m = int(cols.max()) + 1 if n_features is None and len(cols) else (n_features or 0)
        vis = sp.csr_array((np.ones(len(rows), dtype=bool), (rows, cols)), shape=(n, m), dtype=bool)
        return cls(adj, vis, positions)


@dataclass(frozen=True)
class Decomposition:
    """A cover of the poses by connected regions, each with the k features it stores.

    regions[i]:  sorted int array of pose ids of region R_i.
    features[i]: sorted int array of the k feature ids L_i ⊆ common(R_i).
    holes[j]:    sorted uncovered k-coverable poses. Bounded holes (the default): the connected
                 components of them, each ≤ δ poses, and hole_features is empty. The thesis's
                 δ hole rule (SPEC §2.7): the unassigned poses of one rejected candidate region,
                 which would have covered them with the k features hole_features[j]. Empty for a
                 complete cover.
    """

    regions: list[np.ndarray]
    features: list[np.ndarray]
    holes: list[np.ndarray] = field(default_factory=list)
    hole_features: list[np.ndarray] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.regions)
