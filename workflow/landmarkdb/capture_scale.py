"""Pose counts that fit the capture: the thesis's thresholds on a capture without a grid.

Two thresholds of the thesis count poses: ``filter.min_poses`` (16: the smallest visibility area a
class may have) and ``regions.delta`` (3: the largest hole a decomposition may leave). Both were
set on the thesis's lab grid of 25 x 12 = 300 poses, so they are shares of a capture: 16 of 300
poses, 3 of 300. A capture without grid indices (hand-held photographs, a car's frames; its pose
graph is built from the positions) of n poses gets the same shares, ``ceil(16 n / 300)`` and
``floor(3 n / 300)``, never more than the config's values (a large capture keeps them), and a
class must still fill at least the graph's smallest neighbourhood (a typical pose and its
neighbours, ``filtering.block_poses``: 3 on a chain), as the filter's block requires anyway.
On a grid (every rendered preset) nothing is scaled: the thesis's values stay what they are.

Chosen on the two real captures of ``shared/real`` (castle-P19: 19 photographs, kitti-seq1: 51
frames). There the neighbourhood share alone (3 of the grid block's 9: min_poses 6, delta 1)
kept too few classes on the courtyard (regions over 7 of 19 poses); these shares cover 18 of 19
and 51 of 51.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .filtering import block_poses
from .pose_graph import PositionGraph, pose_adjacency
from .thesis import LAB_POSES


@dataclass(frozen=True)
class ScaledCounts:
    """The pose counts used on one capture, with what they were scaled from."""

    poses: int        # the capture's poses
    block_poses: int  # poses of the graph's smallest neighbourhood (1 + median degree)
    min_poses: int    # filter.min_poses used
    delta: int        # regions.delta used
    config_min_poses: int
    config_delta: int

    def why(self) -> str:
        """One line for the log and the report: the values chosen and why."""
        return (f"pose counts scaled to the capture (pose_graph.scale_counts): {self.poses} poses "
                f"against the {LAB_POSES} of the thesis's grid, so filter.min_poses "
                f"{self.config_min_poses} -> {self.min_poses} (the same share, at least the "
                f"{self.block_poses} poses of a pose's neighbourhood) and regions.delta "
                f"{self.config_delta} -> {self.delta}")

    def metrics(self) -> dict:
        return {"poses": self.poses, "reference_poses": LAB_POSES, "block_poses": self.block_poses,
                "min_poses": self.min_poses, "delta": self.delta, "config_min_poses": self.config_min_poses,
                "config_delta": self.config_delta, "why": self.why()}


def scaled_counts(adjacency: sp.csr_array, block: int, min_poses: int, delta: int) -> ScaledCounts:
    """The pose counts of a capture with the pose graph ``adjacency`` (module doc), from the
    config's ``block``, ``min_poses`` and ``delta``."""
    n, neighbourhood = adjacency.shape[0], block_poses(adjacency, block)
    share_min = -(-min_poses * n // LAB_POSES)
    return ScaledCounts(n, neighbourhood, min(min_poses, max(neighbourhood, share_min)),
                        min(delta, delta * n // LAB_POSES), min_poses, delta)


def dataset_counts(poses: dict[str, np.ndarray], graph: PositionGraph | None,
                   settings: dict | None) -> ScaledCounts | None:
    """:func:`scaled_counts` of a dataset (``poses`` as ``dataset.unique_poses`` gives them) on
    its position graph ``graph``, from ``settings`` (block, min_poses, delta of the config); None
    on a grid or without settings (pose_graph.scale_counts off): the config's values hold."""
    if graph is None or settings is None:
        return None
    adjacency = pose_adjacency(None, None, np.c_[poses["x"], poses["y"]], 4, graph)
    return scaled_counts(adjacency, int(settings["block"]), int(settings["min_poses"]), int(settings["delta"]))
