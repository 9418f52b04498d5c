"""The free floor: where the robot may be (trajectories, uniform starts, kidnapping destinations).

A boolean raster over the floor: inside the allowed area (a rectangle: the room shrunk by a wall
clearance, optionally cut to the database's sampling area plus a margin) and outside every box
grown by the same clearance. A raster makes "is this position free" one lookup for any set of
boxes and a uniform draw one ``choice`` over free cells plus a uniform offset inside the cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class FreeFloor:
    """Free cells of side ``resolution`` (m); cell (i, j) spans x0 + i*res .. x0 + (i+1)*res, etc."""

    origin: tuple[float, float]
    resolution: float
    free: np.ndarray  # (nx, ny) bool

    @classmethod
    def from_boxes(cls, area: tuple[float, float, float, float], boxes: list[list[float]],
                   clearance_m: float, resolution: float = 0.05) -> FreeFloor:
        """Cells of ``area`` (x_min, y_min, x_max, y_max) farther than ``clearance_m`` from every
        box footprint ([x_min, y_min, x_max, y_max, ...])."""
        x0, y0, x1, y1 = (float(v) for v in area)
        nx, ny = max(1, int(round((x1 - x0) / resolution))), max(1, int(round((y1 - y0) / resolution)))
        cx = x0 + (np.arange(nx) + 0.5) * resolution
        cy = y0 + (np.arange(ny) + 0.5) * resolution
        X, Y = np.meshgrid(cx, cy, indexing="ij")
        free = np.ones((nx, ny), bool)
        for b in boxes:
            bx0, by0, bx1, by1 = (float(v) for v in b[:4])
            gap = np.hypot(np.maximum(0, np.maximum(bx0 - X, X - bx1)),
                           np.maximum(0, np.maximum(by0 - Y, Y - by1)))
            free &= gap > clearance_m
        if not free.any():
            raise ValueError(f"no free floor in area {area} with clearance {clearance_m} m")
        return cls((x0, y0), float(resolution), free)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of the raster."""
        nx, ny = self.free.shape
        return (self.origin[0], self.origin[1], self.origin[0] + nx * self.resolution,
                self.origin[1] + ny * self.resolution)

    def is_free(self, xy: np.ndarray) -> np.ndarray:
        """Whether each position (..., 2) lies on a free cell."""
        xy = np.asarray(xy, float)
        i = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(int)
        j = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(int)
        inside = (i >= 0) & (j >= 0) & (i < self.free.shape[0]) & (j < self.free.shape[1])
        out = np.zeros(i.shape, bool)
        out[inside] = self.free[i[inside], j[inside]]
        return out

    def sample_poses(self, rng: np.random.Generator, n: int, clearance_m: float = 0.0) -> np.ndarray:
        """``n`` poses (x, y, yaw) uniform over heading and over the free floor, or over its cells
        at least ``clearance_m`` from any non-free cell or the raster's edge."""
        free = self.free
        if clearance_m > 0:
            dist = ndimage.distance_transform_edt(np.pad(self.free, 1)) * self.resolution
            free = dist[1:-1, 1:-1] >= clearance_m
            if not free.any():
                free = self.free
        cells = np.argwhere(free)
        pick = cells[rng.integers(0, len(cells), n)]
        xy = (pick + rng.random((n, 2))) * self.resolution + np.asarray(self.origin)
        return np.c_[xy, rng.uniform(-np.pi, np.pi, n)]

    @property
    def area_m2(self) -> float:
        return float(self.free.sum()) * self.resolution ** 2
