"""What a frame tells the filters: its matches to the map's 3-D points, and their likelihood.

A frame's observation is the set of its keypoints matched (by descriptor) to landmarks of the
database: for each match the rig camera that saw it, the pixel, and the landmark's triangulated
3-D point (``points.parquet``). Matches include wrong ones (repeated posters and floor tiles), so
the likelihood of a pose is robust: each match's reprojection error ``e`` is scored by a mixture
of an isotropic Gaussian of ``sigma_px`` (a right match) and a uniform density over the image (a
wrong one, probability ``outlier_prob``); a match the pose puts behind the camera is scored as
wrong. Seed 001 scores 3-D residuals of stereo points (Eq. 5); with one camera per direction the
residual is the image error, which this mixture makes robust.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Rig, project


@dataclass(frozen=True)
class Observation:
    """Matches of one frame: rig camera (M,), pixel (M, 2), landmark 3-D point (M, 3), landmark id (M,)."""

    cams: np.ndarray
    uv: np.ndarray
    points: np.ndarray
    landmarks: np.ndarray

    @classmethod
    def empty(cls) -> Observation:
        return cls(np.zeros(0, int), np.zeros((0, 2)), np.zeros((0, 3)), np.zeros(0, int))

    @classmethod
    def concat(cls, parts: list[Observation]) -> Observation:
        if not parts:
            return cls.empty()
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("cams", "uv", "points", "landmarks")))

    def __len__(self) -> int:
        return len(self.cams)

    def subset(self, keep: np.ndarray) -> Observation:
        return Observation(self.cams[keep], self.uv[keep], self.points[keep], self.landmarks[keep])


@dataclass(frozen=True)
class LikelihoodParams:
    """Robust reprojection likelihood: inlier noise (px) and prior share of wrong matches."""

    sigma_px: float = 3.0
    outlier_prob: float = 0.5


def match_log_likelihood(rig: Rig, poses: np.ndarray, obs: Observation, params: LikelihoodParams
                         ) -> np.ndarray:
    """Per-pose, per-match log-likelihood (P, M) of the observation under every pose."""
    uv, depth = project(rig, poses, obs.cams, obs.points)
    e2 = ((uv - obs.uv[None]) ** 2).sum(-1)
    s2 = params.sigma_px ** 2
    inlier = (1 - params.outlier_prob) * np.exp(-0.5 * np.where(depth > 0, e2, np.inf) / s2) / (2 * np.pi * s2)
    outlier = params.outlier_prob / (rig.camera.width * rig.camera.height)
    return np.log(inlier + outlier)


def log_likelihood(rig: Rig, poses: np.ndarray, obs: Observation, params: LikelihoodParams) -> np.ndarray:
    """Log-likelihood (P,) of a frame's matches under each pose (independent matches)."""
    if len(obs) == 0:
        return np.zeros(len(np.atleast_2d(poses)))
    return match_log_likelihood(rig, poses, obs, params).sum(axis=1)
