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
behind the camera); each member's metric size is its keypoint size times its depth to P over fx.
A class is excluded (reason ``inconsistent_geometry``) when a residual exceeds
``max_ray_residual_deg`` or its largest metric size exceeds ``max_size_ratio`` times its smallest
(one scene feature has one physical size). Heights are relative to the common camera height, so
the height itself is not needed. The tolerances must cover the nominal poses' error: with about
1 deg of heading error a 3 deg residual is a 3-sigma bound. Datasets whose cameras are not level
should switch the check off (``max_ray_residual_deg: 0``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .camera import Camera
from .equivalence import INCONSISTENT, Classes


@dataclass(frozen=True)
class ClassGeometry:
    """Per retained class: least-squares scene point (relative to camera height), largest ray
    residual (deg) and ratio of the largest to the smallest metric keypoint size (0 and 1 for a
    class of one feature)."""

    point: np.ndarray
    max_residual_deg: np.ndarray
    size_ratio: np.ndarray


def nominal_rays(camera: Camera, u: np.ndarray, v: np.ndarray, yaw_deg: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Unit world-frame viewing rays of pixels (u, v) of level cameras with heading yaw_deg
    (from +x towards +y), and each camera's unit forward axis. World: x, y floor, z up."""
    yaw = np.radians(np.asarray(yaw_deg, dtype=np.float64))
    zero = np.zeros_like(yaw)
    forward = np.c_[np.cos(yaw), np.sin(yaw), zero]
    right = np.c_[np.sin(yaw), -np.cos(yaw), zero]  # image x axis
    up = np.array([0.0, 0.0, 1.0])  # minus image y axis
    rays = (forward + ((np.asarray(u, np.float64) - camera.cx) / camera.fx)[:, None] * right
            + ((camera.cy - np.asarray(v, np.float64)) / camera.fy)[:, None] * up)
    return rays / np.linalg.norm(rays, axis=1, keepdims=True), forward


def class_geometry(class_id: np.ndarray, centres: np.ndarray, rays: np.ndarray, forward: np.ndarray,
                   size: np.ndarray, fx: float) -> ClassGeometry:
    """Triangulate every retained class (class_id >= 0) from its members' rays (see module doc).

    centres: (N, 3) nominal camera centres (z = 0: the common camera height); rays, forward:
    from :func:`nominal_rays`; size: keypoint sizes (px).
    """
    keep = np.flatnonzero(np.asarray(class_id) >= 0)
    cls = np.asarray(class_id)[keep]
    n = int(cls.max(initial=-1)) + 1
    d, c = rays[keep], centres[keep]
    proj = np.eye(3) - d[:, :, None] * d[:, None, :]  # projector orthogonal to each ray
    normal = np.zeros((n, 3, 3))
    rhs = np.zeros((n, 3))
    np.add.at(normal, cls, proj)
    np.add.at(rhs, cls, np.einsum("nij,nj->ni", proj, c))
    point = np.einsum("nij,nj->ni", np.linalg.pinv(normal, hermitian=True), rhs)

    to_point = point[cls] - c
    along = np.einsum("ni,ni->n", to_point, d)
    across = np.linalg.norm(to_point - along[:, None] * d, axis=1)
    residual = np.degrees(np.arctan2(across, along))  # in [0, 180]: 180 behind the camera
    depth = np.einsum("ni,ni->n", to_point, forward[keep])
    metric = np.where(depth > 0, np.asarray(size, np.float64)[keep] * depth / fx, np.nan)

    max_residual = np.zeros(n)
    np.maximum.at(max_residual, cls, residual)
    lo, hi = np.full(n, np.inf), np.zeros(n)
    np.minimum.at(lo, cls, np.nan_to_num(metric, nan=0.0))
    np.maximum.at(hi, cls, np.nan_to_num(metric, nan=np.inf))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(lo > 0, hi / lo, np.inf)
    single = np.bincount(cls, minlength=n) == 1  # one ray: any point on it, nothing to check
    max_residual[single], ratio[single] = 0.0, 1.0
    return ClassGeometry(point, max_residual, ratio)


def exclude_inconsistent(classes: Classes, geometry: ClassGeometry, max_residual_deg: float,
                         max_size_ratio: float) -> Classes:
    """Exclude the retained classes that fail the ray or the size test; renumber the rest."""
    bad = (geometry.max_residual_deg > max_residual_deg) | (geometry.size_ratio > max_size_ratio)
    old = classes.class_id
    retained = old >= 0
    drop = np.zeros(len(old), dtype=bool)
    drop[retained] = bad[old[retained]]
    kept = ~bad
    new_id = np.where(kept, np.cumsum(kept) - 1, -1)
    class_id = np.where(retained, new_id[np.where(retained, old, 0)], -1)
    reason = np.where(drop, np.uint8(INCONSISTENT), classes.reason).astype(np.uint8)
    return Classes(classes.component, reason, class_id)


def consistent_classes(classes: Classes, camera: Camera, u: np.ndarray, v: np.ndarray,
                       size: np.ndarray, cam_x: np.ndarray, cam_y: np.ndarray, yaw_deg: np.ndarray,
                       max_residual_deg: float, max_size_ratio: float) -> Classes:
    """The classes with the geometrically inconsistent ones excluded (module doc).

    Per image feature: keypoint pixel (u, v) and size (px), and its image's nominal camera
    position (cam_x, cam_y; m) and heading (yaw_deg).
    """
    rays, forward = nominal_rays(camera, u, v, yaw_deg)
    centres = np.c_[cam_x, cam_y, np.zeros(len(rays))]
    geometry = class_geometry(classes.class_id, centres, rays, forward, size, camera.fx)
    return exclude_inconsistent(classes, geometry, max_residual_deg, max_size_ratio)
