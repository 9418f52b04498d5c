"""The render_trajectory step composed: one preset trajectory's path, odometry and render plan.

Trajectory ``index`` of a preset draws everything from ``default_rng([seed, 16, index])``, in this
order: the path, the odometry noise, then the image jitter and exposure of the render plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from ..dataset import POSES_CSV_SCHEMA
from ..localize.queries import nearest_cells
from .recording import render_plan
from .motion import OdometryNoise
from .settings import path_params, preset_floor
from .trajectory import noisy_odometry, random_path


@dataclass(frozen=True)
class TrajectoryPlan:
    """Per frame the true pose and the odometry; the rig (offsets, height); the images to render
    (``recording.render_plan``: images and cameras tables) and their poses.csv rows."""

    truth: np.ndarray
    odometry: np.ndarray
    offsets_deg: list[float]
    height_m: float
    images: pa.Table
    cameras: pa.Table
    poses: pa.Table


def plan_trajectory(preset: dict, cfg: dict, index: int, frames: int, margin_m: float) -> TrajectoryPlan:
    """Trajectory ``index`` of a preset with ``frames`` frames inside the preset's floor less
    ``margin_m``; ``cfg``: config.yaml ``tracking`` (only its seed, floor, path and odometry)."""
    rng = np.random.default_rng([int(cfg["seed"]), 16, index])
    floor = preset_floor(preset, cfg["floor"], margin_m)
    truth = random_path(floor, path_params(cfg, frames), rng)
    odometry = noisy_odometry(truth, OdometryNoise.from_config(cfg["odometry"]), rng)
    offsets = [float(h) for h in preset["headings_deg"]]
    height = float(preset["camera"]["height_m"])
    images, cameras = render_plan(truth, offsets, height, preset["jitter"],
                                  float(preset["exposure"]["gain_sigma"]), rng)
    cells = nearest_cells(preset, truth[:, :2])
    frame = np.asarray(images.column("frame"))
    cam = np.asarray(images.column("camera"))
    poses = pa.table({
        "image": images.column("image"), "pose": images.column("frame"),
        "grid_i": pa.array(cells[frame, 0].astype(np.int32)), "grid_j": pa.array(cells[frame, 1].astype(np.int32)),
        "x": pa.array(truth[frame, 0]), "y": pa.array(truth[frame, 1]),
        "yaw_deg": pa.array((np.degrees(truth[frame, 2]) + np.asarray(offsets)[cam]) % 360.0),
    }, schema=POSES_CSV_SCHEMA)
    return TrajectoryPlan(truth, odometry, offsets, height, images, cameras, poses)
