"""The ``tracking`` config section as typed parameters (read once at the script edge)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from ..dataset import unique_poses
from ..localize.queries import sampling_area
from .ekf import EKFParams
from .floor import FreeFloor
from .mcl import MCLParams
from .motion import OdometryNoise
from .observation import LikelihoodParams
from .protocol import ProtocolParams
from .switching import SwitchParams
from .trajectory import PathParams


@dataclass(frozen=True)
class TrackingSettings:
    seed: int
    noise: OdometryNoise
    mcl: MCLParams
    hypotheses: int
    ekf: EKFParams
    protocol: ProtocolParams
    switching: SwitchParams | None  # None where the section holds no "switching" (trackers without it)

    @classmethod
    def from_config(cls, cfg: dict) -> TrackingSettings:
        m = dict(cfg["mcl"])
        likelihood = LikelihoodParams(float(m.pop("sigma_px")), float(m.pop("outlier_prob")))
        hypotheses = int(m.pop("hypotheses"))
        return cls(int(cfg["seed"]), OdometryNoise.from_config(cfg["odometry"]),
                   MCLParams(**m, likelihood=likelihood), hypotheses, EKFParams(**cfg["ekf"]),
                   ProtocolParams(**cfg["protocol"]),
                   SwitchParams(**cfg["switching"]) if "switching" in cfg else None)


def path_params(cfg: dict, frames: int) -> PathParams:
    return PathParams(frames=int(frames), **cfg["path"])


def preset_floor(preset: dict, floor_cfg: dict, margin_m: float) -> FreeFloor:
    """Free floor of a rendered preset: its sampling area grown by ``margin_m``, inside the room,
    ``clearance_m`` off the walls and boxes."""
    x0, y0, x1, y1 = sampling_area(preset)
    X, Y, _ = (float(v) for v in preset["room_size"])
    c, m = float(floor_cfg["clearance_m"]), float(margin_m)
    area = (max(c, x0 - m), max(c, y0 - m), min(X - c, x1 + m), min(Y - c, y1 + m))
    return FreeFloor.from_boxes(area, preset["obstacles"], c)


def dataset_floor(xy: np.ndarray, floor_cfg: dict) -> FreeFloor:
    """Free floor of a user's dataset: the bounding box of its database poses grown by the margin
    (no obstacles known)."""
    m = float(floor_cfg["margin_m"])
    lo, hi = np.min(xy, axis=0) - m, np.max(xy, axis=0) + m
    return FreeFloor.from_boxes((lo[0], lo[1], hi[0], hi[1]), [], 0.0)


def trajectory_floor(preset: dict | None, tracking_cfg: dict, dataset: str, poses: pa.Table) -> FreeFloor:
    """Free floor of a dataset's trajectories: the preset's (with its trajectories' margin) when
    the dataset is a rendered preset, else the one of the database poses (poses table)."""
    if preset is not None:
        return preset_floor(preset, tracking_cfg["floor"], tracking_cfg["trajectories"][dataset]["margin_m"])
    up = unique_poses(poses)
    return dataset_floor(np.c_[up["x"], up["y"]], tracking_cfg["floor"])
