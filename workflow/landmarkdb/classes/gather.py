"""The classes stage's gather step composed: equivalence classes from every block's matches, then
the geometry check (``geometry``), which switches itself off when it would remove too much."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from ..camera import Camera
from .equivalence import Classes, Matches, classes_summary, equivalence_classes
from .geometry import consistent_classes, level_check_verdict


@dataclass(frozen=True)
class GeometryParams:
    """config.yaml ``classes.geometry``."""

    max_ray_residual_deg: float  # 0 switches the check off
    max_size_ratio: float
    max_excluded_fraction: float


def gather_classes(features: pa.Table, poses: pa.Table, rows: np.ndarray, feature_pose: np.ndarray,
                   n_poses: int, matches: Matches, camera: Camera, params: GeometryParams
                   ) -> tuple[Classes, dict]:
    """The retained classes of the features (image, keypoint, x, y, size) and their counts
    (``classes_summary``, with ``geometry_check_off`` when the check switched itself off);
    ``rows``: each feature's row of ``poses``, ``feature_pose`` its pose index."""
    classes = equivalence_classes(feature_pose, matches)
    verdict = None
    if params.max_ray_residual_deg > 0:
        def floats(table, name):
            return np.asarray(table.column(name), dtype=np.float64)
        checked = consistent_classes(classes, camera, floats(features, "x"), floats(features, "y"),
                                     floats(features, "size"), floats(poses, "x")[rows],
                                     floats(poses, "y")[rows], floats(poses, "yaw_deg")[rows],
                                     params.max_ray_residual_deg, params.max_size_ratio)
        verdict = level_check_verdict(int(np.count_nonzero(classes.class_id >= 0)),
                                      int(np.count_nonzero(checked.class_id >= 0)),
                                      params.max_excluded_fraction)
        if not verdict:
            classes = checked
    counts = classes_summary(classes, feature_pose, n_poses)
    if verdict:
        counts["geometry_check_off"] = verdict
    return classes, counts
