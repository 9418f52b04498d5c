"""Geometric consistency of feature classes under the nominal camera poses (our addition to Alg. 6.3).

Algorithm 6.3 decides from descriptors alone, so a chain of look-alike matches (a tiled floor, a
poster shown twice, a blob drifting along a chain of views) can form a class whose members are not
one scene point, yet pass both of the thesis's exclusion rules. The dataset already says roughly
where every image was taken: ``poses.csv`` gives each image's nominal position x, y and heading
yaw_deg, and the robot's camera is level at a fixed height. Each member of a class is then a
viewing ray from its nominal camera centre; one scene point must lie on all of them.

Per retained class: the point P nearest to all rays in least squares (the 3 x 3 normal equations
sum (I - d d^T) P = sum (I - d d^T) c, solved by pseudo-inverse so that parallel rays are fine);
each member's ray residual is the angle between its ray and the direction to P (180 deg when P is
behind the camera), and its metric size is its keypoint size times its depth to P over fx. While
some member's residual exceeds ``max_ray_residual_deg`` or its metric size is off the class's
median by more than a factor sqrt(``max_size_ratio``) (so two kept members differ by at most
``max_size_ratio``: one scene feature has one physical size), the worst member (largest excess
over its bound) leaves the class (reason ``inconsistent_geometry``) and P is fitted again. A class
of a look-alike chain loses its minority: the rays of a tile's copy 60 cm over miss the point. On
``room`` this keeps 95 % of the retained keypoints; excluding whole classes instead (the thesis's
way with ambiguity) gave the same purity but kept a third fewer classes seen from >= 16 poses.
Heights are relative to the common camera height, so the height itself is not needed. The
tolerances must cover the nominal poses' error: with about 1 deg of heading error a 3 deg
residual is a 3-sigma bound. Datasets whose cameras are not level should switch the check off
(``max_ray_residual_deg: 0``); where it would exclude more than ``max_excluded_fraction`` of the
retained keypoints, the nominal poses evidently do not describe level cameras at one height (a
hand-held or tilted camera, a sloped path), and :func:`level_check_verdict` switches it off with a
message instead of silently excluding them.
"""

from __future__ import annotations

import numpy as np

from ..camera import Camera, level_world_from_cam
from .equivalence import INCONSISTENT, Classes


def nominal_rays(camera: Camera, u: np.ndarray, v: np.ndarray, yaw_deg: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Unit world-frame viewing rays of pixels (u, v) of level cameras with heading yaw_deg
    (from +x towards +y), and each camera's unit forward axis. World: x, y floor, z up."""
    R = level_world_from_cam(yaw_deg)
    right, forward = R[:, :, 0], R[:, :, 2]  # image x axis, optical axis
    up = np.array([0.0, 0.0, 1.0])  # minus image y axis
    rays = (forward + ((np.asarray(u, np.float64) - camera.cx) / camera.fx)[:, None] * right
            + ((camera.cy - np.asarray(v, np.float64)) / camera.fy)[:, None] * up)
    return rays / np.linalg.norm(rays, axis=1, keepdims=True), forward


def ray_point(centres: np.ndarray, rays: np.ndarray) -> np.ndarray:
    """The point nearest to all rays (centres (n, 3), unit directions (n, 3)) in least squares."""
    proj = np.eye(3) - rays[:, :, None] * rays[:, None, :]  # projector orthogonal to each ray
    return np.linalg.pinv(proj.sum(axis=0), hermitian=True) @ np.einsum("nij,nj->i", proj, centres)


def consistent_members(centres: np.ndarray, rays: np.ndarray, forward: np.ndarray, size: np.ndarray,
                       fx: float, max_residual_deg: float, max_size_ratio: float) -> np.ndarray:
    """Which members of one class stay (bool mask), by worst-first removal (module doc).

    centres: (n, 3) nominal camera centres (z = 0: the common camera height); rays, forward:
    from :func:`nominal_rays`; size: keypoint sizes (px).
    """
    keep = np.ones(len(rays), dtype=bool)
    size_bound = np.log(max_size_ratio) / 2
    while np.count_nonzero(keep) >= 2:
        idx = np.flatnonzero(keep)
        d, c = rays[idx], centres[idx]
        to_point = ray_point(c, d) - c
        along = np.einsum("ni,ni->n", to_point, d)
        across = np.linalg.norm(to_point - along[:, None] * d, axis=1)
        residual = np.degrees(np.arctan2(across, along))  # in [0, 180]: 180 behind the camera
        depth = np.einsum("ni,ni->n", to_point, forward[idx])
        with np.errstate(divide="ignore", invalid="ignore"):
            log_size = np.where(depth > 0, np.log(size[idx] * depth / fx), np.nan)
            off = np.abs(log_size - np.nanmedian(log_size)) if np.isfinite(log_size).any() else log_size
            excess = np.maximum(residual / max(max_residual_deg, 1e-12),
                                np.nan_to_num(off, nan=np.inf) / max(size_bound, 1e-12))
        if excess.max() <= 1.0:
            break
        keep[idx[np.argmax(excess)]] = False
    return keep


def consistent_classes(classes: Classes, camera: Camera, u: np.ndarray, v: np.ndarray,
                       size: np.ndarray, cam_x: np.ndarray, cam_y: np.ndarray, yaw_deg: np.ndarray,
                       max_residual_deg: float, max_size_ratio: float) -> Classes:
    """The classes without their geometrically inconsistent members (module doc).

    Per image feature: keypoint pixel (u, v) and size (px), and its image's nominal camera
    position (cam_x, cam_y; m) and heading (yaw_deg). Every class keeps at least one member, so
    class ids do not change.
    """
    rays, forward = nominal_rays(camera, u, v, yaw_deg)
    centres = np.c_[cam_x, cam_y, np.zeros(len(rays))]
    size = np.asarray(size, dtype=np.float64)
    class_id, reason = classes.class_id.copy(), classes.reason.copy()
    retained = np.flatnonzero(class_id >= 0)
    order = retained[np.argsort(class_id[retained], kind="stable")]
    bounds = np.flatnonzero(np.diff(class_id[order], prepend=-1, append=-1))
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        members = order[lo:hi]
        if len(members) < 2:
            continue
        gone = members[~consistent_members(centres[members], rays[members], forward[members],
                                           size[members], camera.fx, max_residual_deg,
                                           max_size_ratio)]
        class_id[gone], reason[gone] = -1, INCONSISTENT
    return Classes(classes.component, reason, class_id)


def level_check_verdict(retained_before: int, retained_after: int, max_excluded_fraction: float
                        ) -> str | None:
    """None when the geometry check's result stands, else the warning that switches it off: it
    removed more than ``max_excluded_fraction`` of the ``retained_before`` keypoints, which
    happens when the cameras are not level at one height, not because of look-alike features
    (on room it removes 5 %)."""
    removed = retained_before - retained_after
    if not retained_before or removed <= max_excluded_fraction * retained_before:
        return None
    return (f"classes.geometry switched off: it would exclude {removed} of {retained_before} "
            f"retained keypoints ({removed / retained_before:.0%} > classes.geometry."
            f"max_excluded_fraction {max_excluded_fraction:g}); it assumes level cameras at one "
            "height, which the nominal poses evidently do not describe (tilted or hand-held camera, "
            "sloped path). Set classes.geometry.max_ray_residual_deg: 0 to silence this")
