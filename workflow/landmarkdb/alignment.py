"""Similarity alignment of a set of camera poses onto known positions.

Used to give our fit and COLMAP's models the metric frame of the nominal positions of poses.csv,
and, for evaluation, to express every method in the frame of the reference it is compared to.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from . import quaternion as quat


def align_similarity(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Similarity (s, R, t) minimising Σ ‖s R src_k + t − dst_k‖² (Umeyama, rotation by Kabsch).

    Works for coplanar point sets such as a pose grid on the floor, where pycolmap's
    ``estimate_sim3d`` gives up: scipy's Kabsch returns a proper rotation whatever the rank of
    the cross-covariance.
    """
    src, dst = np.asarray(src, dtype=np.float64), np.asarray(dst, dtype=np.float64)
    if len(src) < 3:
        raise ValueError("a similarity needs at least 3 points")
    ms, md = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - ms, dst - md
    var = float(np.sum(a**2))
    if var == 0:
        raise ValueError("source points coincide")
    rot, _ = Rotation.align_vectors(b, a)
    s = float(np.sum(b * rot.apply(a)) / var)
    R = rot.as_matrix()
    return s, R, md - s * R @ ms


def transform_poses(q_cam_from_world: np.ndarray, centres: np.ndarray, s: float, R: np.ndarray,
                    t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses in the new world frame X' = s R X + t: cam_from_world' = cam_from_world · Rᵀ."""
    q_sim = quat.from_matrix(R)
    q_new = quat.multiply(q_cam_from_world, quat.conjugate(q_sim))
    return q_new, s * centres @ R.T + t


def align_poses(q_cam_from_world: np.ndarray, centres: np.ndarray, registered: np.ndarray,
                targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses moved by the similarity that best maps the registered centres onto ``targets``."""
    s, R, t = align_similarity(centres[registered], targets[registered])
    return transform_poses(q_cam_from_world, centres, s, R, t)
