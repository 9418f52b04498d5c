"""Synthetic scenes for the localization tests: 3-D points with random SIFT-like descriptors, and
queries rendered exactly from level cameras (``capture.world_from_cam``) at known yaw offsets."""

from __future__ import annotations

import numpy as np

from landmarkdb.camera import Camera, world_from_cam
from landmarkdb.localize import LandmarkDatabase, Query

CAMERA = Camera.from_hfov(640, 480, 60.0)
HEIGHT = 1.0


def descriptors(n: int, rng: np.random.Generator) -> np.ndarray:
    """Random non-negative descriptors of norm 512 (like 8-bit SIFT)."""
    d = rng.random((n, 128)) ** 3
    return (512 * d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)


def wall_points(n: int, rng: np.random.Generator, size=(8.0, 6.0), ceiling=2.6) -> np.ndarray:
    """Points on the four walls of a box room [0, sx] x [0, sy] x [0, ceiling]."""
    wall = rng.integers(0, 4, n)
    t = rng.random(n)
    x = np.where(wall == 0, t * size[0], np.where(wall == 1, size[0], np.where(wall == 2, t * size[0], 0.0)))
    y = np.where(wall == 0, 0.0, np.where(wall == 1, t * size[1], np.where(wall == 2, size[1], t * size[1])))
    return np.c_[x, y, rng.uniform(0.05, ceiling - 0.05, n)]


def project(xyz: np.ndarray, centre: np.ndarray, yaw_deg: float, camera: Camera = CAMERA
            ) -> tuple[np.ndarray, np.ndarray]:
    """(pixels, row indices) of the points visible in a level camera at ``centre``, ``yaw_deg``."""
    p = (xyz - centre) @ world_from_cam(yaw_deg)
    ahead = np.flatnonzero(p[:, 2] > 0.3)
    uv = camera.project(p[ahead])
    inside = (uv[:, 0] >= 0) & (uv[:, 0] < camera.width) & (uv[:, 1] >= 0) & (uv[:, 1] < camera.height)
    return uv[inside], ahead[inside]


def query(db: LandmarkDatabase, centre_xy, base_yaw_deg: float, offsets_deg, rng: np.random.Generator,
          noise_px: float = 0.5, desc_noise: float = 20.0, clutter: int = 50) -> Query:
    """A query seeing db's points (one descriptor each: the point's first) plus clutter keypoints
    with random descriptors."""
    centre = np.array([centre_xy[0], centre_xy[1], HEIGHT])
    first = np.searchsorted(db.descriptor_point, np.arange(db.n_points))
    kps, descs = [], []
    for o in offsets_deg:
        uv, rows = project(db.xyz, centre, base_yaw_deg + o)
        d = db.descriptors[first[rows]] + rng.normal(0, desc_noise, (len(rows), 128)).astype(np.float32)
        kps.append(np.r_[uv + rng.normal(0, noise_px, uv.shape),
                         rng.uniform((0, 0), (CAMERA.width, CAMERA.height), (clutter, 2))])
        descs.append(np.r_[d, descriptors(clutter, rng)].astype(np.float32))
    return Query(tuple(kps), tuple(descs), tuple(float(o) for o in offsets_deg))


def database(n_points: int, rng: np.random.Generator, name: str = "synthetic") -> LandmarkDatabase:
    """A database of wall points, one descriptor per point."""
    xyz = wall_points(n_points, rng)
    return LandmarkDatabase(name, np.arange(n_points, dtype=np.int64), xyz, descriptors(n_points, rng),
                            np.arange(n_points, dtype=np.int64))


def yaw_error(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)
