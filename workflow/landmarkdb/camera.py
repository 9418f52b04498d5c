"""Pinhole camera intrinsics (OpenCV pixel convention: the top-left pixel's centre is (0, 0)), and
the project's one level-camera convention.

World frame: x, y on the floor, z up. Camera frame of OpenCV: x right, y down, z forward. A level
camera with heading yaw (degrees, counter-clockwise from +x) looks along (cos yaw, sin yaw, 0).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial.transform import Rotation

# camera axes at yaw 0 in the world: x_cam -> -y, y_cam -> -z, z_cam (forward) -> +x
_BASE = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class Camera:
    """Pinhole intrinsics and image size in pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_deg: float) -> Camera:
        """Square pixels, principal point at the image centre, given horizontal field of view."""
        f = (width / 2) / math.tan(math.radians(hfov_deg) / 2)
        return cls(width, height, f, f, (width - 1) / 2, (height - 1) / 2)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1]], dtype=np.float64)

    def to_dict(self) -> dict:
        return {"model": "PINHOLE", **asdict(self)}

    def project(self, points_cam: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N, 2) of camera-frame points (N, 3) with z > 0."""
        p = np.asarray(points_cam, dtype=np.float64)
        return np.c_[self.fx * p[:, 0] / p[:, 2] + self.cx, self.fy * p[:, 1] / p[:, 2] + self.cy]


def world_from_cam(yaw_deg: float, pitch_deg: float = 0.0, roll_deg: float = 0.0) -> np.ndarray:
    """R_world_from_cam of a camera with heading ``yaw`` (deg, from +x towards +y), pitch and roll."""
    yaw = Rotation.from_euler("z", yaw_deg, degrees=True).as_matrix()
    tilt = Rotation.from_euler("xz", [pitch_deg, roll_deg], degrees=True).as_matrix()
    return yaw @ _BASE @ tilt


def level_world_from_cam(yaw_deg: np.ndarray) -> np.ndarray:
    """(n, 3, 3) world_from_cam of level OpenCV cameras (x right, y down, z forward) at yaw
    (degrees from +x towards +y) in a z-up world: :func:`world_from_cam` vectorised, pitch and
    roll zero."""
    y = np.radians(np.asarray(yaw_deg, dtype=np.float64))
    c, s, z = np.cos(y), np.sin(y), np.zeros_like(y)
    right, down, forward = np.c_[s, -c, z], np.c_[z, z, z - 1.0], np.c_[c, s, z]
    return np.stack([right, down, forward], axis=-1)
