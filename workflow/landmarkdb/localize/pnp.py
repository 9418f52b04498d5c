"""General 6-DoF absolute pose with pycolmap (LO-RANSAC + refinement), for one image or a rig.

A query pose is a rig: its images share one centre and sit at known yaw offsets from the base
heading. pycolmap 4.2.1's ``estimate_and_refine_generalized_absolute_pose`` takes such a rig
directly (checked on synthetic data: the central rig of four level cameras recovers centre and yaw
exactly), so all images of a query are solved together; the rig frame is the base camera (offset
0). COLMAP pixels are OpenCV pixels + 0.5 (``colmap_check.colmap_camera`` shifts the principal
point the same way). RANSAC is seeded from the caller's generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pycolmap

from ..camera import Camera, world_from_cam
from ..poses.colmap import colmap_camera

_PIXEL_SHIFT = 0.5


@dataclass(frozen=True)
class PoseResult:
    """Base pose (centre, yaw of the offset-0 heading, rotation) and the RANSAC inliers."""

    centre: np.ndarray  # (3,)
    yaw_deg: float
    inliers: np.ndarray  # (n,) bool
    rotation: np.ndarray  # (3, 3) R_cam_from_world of the offset-0 camera


def cams_from_rig(offsets_deg) -> np.ndarray:
    """(n, 3, 3) rotation of each rig camera (yaw offset from the base camera) from the base camera."""
    base = world_from_cam(0.0)
    return np.stack([world_from_cam(float(o)).T @ base for o in np.atleast_1d(offsets_deg)])


def reprojection_errors(pose: PoseResult, uv: np.ndarray, xyz: np.ndarray, image: np.ndarray,
                        offsets_deg, camera: Camera) -> np.ndarray:
    """(n,) pixel distance between each match's keypoint and its point projected at ``pose``
    (image i at yaw offset ``offsets_deg[i]``); infinite behind the camera."""
    R = cams_from_rig(offsets_deg)[np.asarray(image, np.int64)] @ pose.rotation
    p = np.einsum("nij,nj->ni", R, np.asarray(xyz, np.float64) - pose.centre)
    err = np.full(len(p), np.inf)
    ahead = p[:, 2] > 1e-6
    err[ahead] = np.hypot(*(camera.project(p[ahead]) - np.asarray(uv, np.float64)[ahead]).T)
    return err


def heading_deg(R_cam_from_world: np.ndarray) -> float:
    """Yaw (deg, from +x towards +y, in [0, 360)) of a camera's forward axis."""
    forward = R_cam_from_world[2]  # z_cam in the world
    return float(np.degrees(np.arctan2(forward[1], forward[0])) % 360.0)


def absolute_pose(uv: np.ndarray, xyz: np.ndarray, image: np.ndarray, offsets_deg: np.ndarray,
                  camera: Camera, max_error_px: float, seed: int) -> PoseResult | None:
    """6-DoF pose of a rig of cameras at yaw ``offsets_deg`` (per image) from 2D-3D matches.

    uv (n, 2) OpenCV pixels, xyz (n, 3), image (n,) index into offsets_deg. None when pycolmap
    finds no pose.
    """
    if len(uv) < 3:
        return None
    cam = colmap_camera(camera)
    points2D = np.asarray(uv, np.float64) + _PIXEL_SHIFT
    points3D = np.asarray(xyz, np.float64)
    ransac = pycolmap.RANSACOptions()
    ransac.max_error = float(max_error_px)
    ransac.random_seed = int(seed)
    used = np.unique(image)
    if len(used) == 1:
        est = pycolmap.AbsolutePoseEstimationOptions()
        est.ransac = ransac
        out = pycolmap.estimate_and_refine_absolute_pose(points2D, points3D, cam, est)
        if out is None:
            return None
        T = out["cam_from_world"]
        offset = float(offsets_deg[int(used[0])])
    else:
        rig = [pycolmap.Rigid3d(pycolmap.Rotation3d(C), np.zeros(3)) for C in cams_from_rig(offsets_deg)]
        out = pycolmap.estimate_and_refine_generalized_absolute_pose(
            points2D, points3D, [int(i) for i in image], rig, [cam] * len(offsets_deg), ransac)
        if out is None:
            return None
        T = out["rig_from_world"]
        offset = 0.0
    R = T.rotation.matrix()
    centre = -R.T @ np.asarray(T.translation)
    base = cams_from_rig(offset)[0].T @ R  # the offset-0 camera's rotation
    return PoseResult(centre, (heading_deg(R) - offset) % 360.0, np.asarray(out["inlier_mask"], bool), base)
