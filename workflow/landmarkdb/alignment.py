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


UP = np.array([0.0, 0.0, 1.0])
LEVEL_CAMERA_UP = np.array([0.0, -1.0, 0.0])  # a level OpenCV camera's image y points down


def levelling_rotation(world_from_cam: np.ndarray) -> np.ndarray:
    """The rotation of the world that turns the cameras' mean up direction onto +z.

    ``world_from_cam`` (n, 3, 3) of cameras that are level by definition (poses.csv gives only a
    heading): their up is −y in camera coordinates, R_i (0, −1, 0) in the world. Levelling with
    the cameras' own up keeps a sloped path sloped, where levelling the plane through the
    camera centres tilts every camera by the slope (0.9° and 5.3° on two real captures).
    """
    up = np.mean(world_from_cam @ LEVEL_CAMERA_UP, axis=0)
    rot, _ = Rotation.align_vectors(UP[None], up[None] / np.linalg.norm(up))
    return rot.as_matrix()


def align_horizontal(src: np.ndarray, dst_xy: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Similarity (s, R, t) with R a rotation about z only that best maps levelled points ``src``
    (n, 3) onto known floor positions ``dst_xy`` (n, 2) in x, y; t_z puts their mean height at
    0. Needs two distinct positions; collinear ones are fine (a rotation about the line cannot
    creep in, as it could in a full 3-D fit)."""
    src = np.asarray(src, dtype=np.float64)
    dst = np.c_[np.asarray(dst_xy, dtype=np.float64), np.zeros(len(dst_xy))]
    ms, md = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - ms, dst - md
    a_xy = a * [1.0, 1.0, 0.0]
    var = float(np.sum(a_xy**2))
    if var == 0:
        raise ValueError("source points coincide in x, y")
    rot, _ = Rotation.align_vectors(np.r_[UP[None], b], np.r_[UP[None], a_xy],
                                    weights=np.r_[np.inf, np.ones(len(a))])
    R = rot.as_matrix()
    s = float(np.sum(b * (a_xy @ R.T)) / var)
    return s, R, md - s * R @ ms


def tilt_deg(world_from_cam: np.ndarray) -> np.ndarray:
    """Per camera, the angle (degrees) between its up direction R_i (0, −1, 0) and +z."""
    up = world_from_cam @ LEVEL_CAMERA_UP
    return np.degrees(np.arccos(np.clip(up @ UP / np.linalg.norm(up, axis=1), -1.0, 1.0)))


def plane_tilt_deg(points: np.ndarray) -> float | None:
    """Angle (degrees) between +z and the normal of the plane through ``points``; None when they
    are (nearly) collinear or fewer than three, so that no plane is defined."""
    points = np.asarray(points, dtype=np.float64)
    if len(points) < 3:
        return None
    sv, vecs = np.linalg.svd(points - points.mean(axis=0), full_matrices=False)[1:]
    if sv[1] < 0.1 * sv[0]:  # a plane needs a spread across of at least a tenth of its length
        return None
    return float(np.degrees(np.arccos(min(1.0, abs(vecs[2] @ UP)))))


def align_by_rotations(q_cam_from_world: np.ndarray, centres: np.ndarray, registered: np.ndarray,
                       q_ref: np.ndarray, c_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses moved into the reference frame by the mean of the per-camera rotations between the
    two frames, then the scale and shift that best map the centres. For centres on a line, where
    a similarity of the centres leaves the rotation about the line free."""
    R_est = Rotation.from_quat(q_cam_from_world[registered], scalar_first=True)
    R_ref = Rotation.from_quat(q_ref[registered], scalar_first=True)
    R = (R_ref.inv() * R_est).mean().as_matrix()  # world_ref_from_world_est
    a = centres[registered] - centres[registered].mean(axis=0)
    b = c_ref[registered] - c_ref[registered].mean(axis=0)
    s = float(np.sum(b * (a @ R.T)) / np.sum(a**2))
    t = c_ref[registered].mean(axis=0) - s * R @ centres[registered].mean(axis=0)
    return transform_poses(q_cam_from_world, centres, s, R, t)
