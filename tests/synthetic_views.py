"""Synthetic calibrated views for the pose tests: a box room with points on its walls, cameras on
a pose grid with several headings, and exact projections (OpenCV pixel convention) plus noise.

Every 3-D point is one feature class, so correspondences between images are known exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from landmarkdb import quaternion as quat
from landmarkdb.camera import level_world_from_cam


@dataclass
class Views:
    K: np.ndarray
    width: int
    height: int
    pose_of_image: np.ndarray      # (n,)
    nominal_xy: np.ndarray         # (n_poses, 2)
    yaw_deg: np.ndarray            # (n,) nominal headings
    q_cam_from_world: np.ndarray   # (n, 4) w-first, truth
    centres: np.ndarray            # (n, 3) truth
    points: np.ndarray             # (n_points, 3)
    xy: list[np.ndarray]           # per image (N_i, 2) observed pixels
    point_id: list[np.ndarray]     # per image (N_i,) index of the observed point (= class)

    @property
    def n_images(self) -> int:
        return len(self.pose_of_image)

    def class_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(image, keypoint, class) rows as the classes stage writes them."""
        image = np.concatenate([np.full(len(p), i) for i, p in enumerate(self.point_id)])
        keypoint = np.concatenate([np.arange(len(p)) for p in self.point_id])
        return image, keypoint, np.concatenate(self.point_id)


def make_views(rng: np.random.Generator, *, grid: tuple[int, int] = (4, 3), spacing: float = 0.25,
               headings: tuple[float, ...] = (0.0, 90.0, 180.0, 270.0),
               room: tuple[float, float, float] = (5.0, 4.0, 2.5), n_points: int = 3000,
               noise_px: float = 0.0, jitter_m: float = 0.02, jitter_deg: float = 1.0,
               width: int = 320, height: int = 240, hfov_deg: float = 60.0,
               slope_deg: float = 0.0) -> Views:
    """Cameras at 1 m height on a grid centred in the room (rising along x by ``slope_deg``: a
    sloped path, the cameras still level); a third of the points uniformly on the
    walls, floor and ceiling, the rest scattered through the room outside a 0.5 m margin around
    the cameras (walls alone are planar in most views, a degenerate case for the essential
    matrix that the pose tests do not mean to exercise)."""
    f = width / 2 / np.tan(np.radians(hfov_deg) / 2)
    K = np.array([[f, 0, (width - 1) / 2], [0, f, (height - 1) / 2], [0, 0, 1.0]])
    Lx, Ly, H = room
    gi, gj = np.meshgrid(np.arange(grid[0]), np.arange(grid[1]), indexing="ij")
    nominal = np.c_[gi.ravel(), gj.ravel()] * spacing
    nominal += np.array([Lx, Ly]) / 2 - nominal.mean(axis=0)
    n_poses = len(nominal)
    pose_of_image = np.repeat(np.arange(n_poses), len(headings))
    yaw = np.tile(headings, n_poses) + rng.normal(0, jitter_deg, len(pose_of_image))
    rise = (nominal[:, 0] - nominal[:, 0].mean()) * np.tan(np.radians(slope_deg))
    pose_c = np.c_[nominal + rng.normal(0, jitter_m, (n_poses, 2)), 1.0 + rise]
    centres = pose_c[pose_of_image]
    tilt = Rotation.from_euler("xy", rng.normal(0, jitter_deg / 3, (len(yaw), 2)), degrees=True)
    R_wfc = level_world_from_cam(yaw) @ tilt.as_matrix()
    side = rng.integers(0, 6, n_points)
    s, r = rng.random(n_points), rng.random(n_points)
    zeros, ones = np.zeros(n_points), np.ones(n_points)
    pts = np.select(
        [side[:, None] == k for k in range(6)],
        [np.c_[s, zeros, r], np.c_[s, ones, r], np.c_[zeros, s, r], np.c_[ones, s, r],
         np.c_[s, r, zeros], np.c_[s, r, ones]]) * np.array(room)
    lo, hi = nominal.min(axis=0) - 0.5, nominal.max(axis=0) + 0.5
    clutter = np.flatnonzero(rng.random(n_points) < 2 / 3)
    cand = rng.random((len(clutter), 3)) * np.array(room)
    outside = np.any((cand[:, :2] < lo) | (cand[:, :2] > hi), axis=1)
    pts[clutter[outside]] = cand[outside]
    xy, pid = [], []
    for R, c in zip(R_wfc, centres):
        Xc = (pts - c) @ R  # cam coordinates: Rᵀ (X − c)
        front = Xc[:, 2] > 0.1
        uv = (Xc[:, :2] / np.where(front, Xc[:, 2], 1.0)[:, None]) * f + K[:2, 2]
        inside = front & np.all((uv >= 0) & (uv <= [width - 1, height - 1]), axis=1)
        ids = np.flatnonzero(inside)
        xy.append(uv[ids] + rng.normal(0, noise_px, (len(ids), 2)) if noise_px else uv[ids])
        pid.append(ids)
    q_cfw = quat.from_matrix(np.transpose(R_wfc, (0, 2, 1)))
    return Views(K, width, height, pose_of_image, nominal, np.tile(headings, n_poses), q_cfw,
                 centres, pts, xy, pid)
