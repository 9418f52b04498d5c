"""Wheel odometry: the noise model, noisy increments, dead reckoning.

Odometry reports, per frame, the increment ``(dx, dy, dyaw)`` in the robot frame. Its error is
zero-mean Gaussian and independent per component, with standard deviations that grow with the
motion (the usual wheel-odometry model, Thrun et al. *Probabilistic Robotics* §5.4, here on the
increment's own components): ``sd(dx), sd(dy) = translation_per_m * |d| + translation_floor_m``
and ``sd(dyaw) = rotation_per_rad * |dyaw| + rotation_per_m * |d| + rotation_floor``, with
``|d|`` the step length. The trajectories are rendered with one such model and the filters
assume one (by default the same, so that they are consistent; a mismatch is a config change).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import compose


@dataclass(frozen=True)
class OdometryNoise:
    """Standard deviations of the odometry error, per step (see the module docstring)."""

    translation_per_m: float = 0.05
    translation_floor_m: float = 0.002
    rotation_per_rad: float = 0.05
    rotation_per_m_deg: float = 1.0
    rotation_floor_deg: float = 0.2

    @classmethod
    def from_config(cls, cfg: dict) -> OdometryNoise:
        return cls(**{k: float(v) for k, v in cfg.items()})

    def std(self, increments: np.ndarray) -> np.ndarray:
        """Per-component standard deviations (..., 3) of the error of ``increments`` (..., 3)."""
        inc = np.asarray(increments, float)
        d = np.hypot(inc[..., 0], inc[..., 1])
        st = self.translation_per_m * d + self.translation_floor_m
        sr = (self.rotation_per_rad * np.abs(inc[..., 2]) + np.radians(self.rotation_per_m_deg) * d
              + np.radians(self.rotation_floor_deg))
        return np.stack([st, st, sr], axis=-1)

    def sample(self, increments: np.ndarray, rng: np.random.Generator, size: int | None = None
               ) -> np.ndarray:
        """``increments`` plus drawn errors; with ``size``, that many draws of one increment."""
        inc = np.asarray(increments, float)
        shape = (size, *inc.shape) if size is not None else inc.shape
        return inc + rng.standard_normal(shape) * self.std(inc)


def dead_reckoning(start: np.ndarray, increments: np.ndarray) -> np.ndarray:
    """Poses (N + 1, 3) obtained by chaining the N ``increments`` from ``start``."""
    out = [np.asarray(start, float)]
    for inc in np.asarray(increments, float):
        out.append(compose(out[-1], inc))
    return np.array(out)
