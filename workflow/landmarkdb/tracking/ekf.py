"""EKF localisation with a known map (seed 002, SPEC §6.2), with its active measurement choice.

The state is the robot pose (x, y, yaw) with its covariance; the map's 3-D points are known
(seed 002's "prior map knowledge": features with zero covariance), so no feature enters the
state. Prediction chains the odometry increment with its noise model (``Q = G U Gᵀ``, ``U`` the
odometry error covariance). A measurement is one match: the landmark's predicted pixel in the
rig camera that saw it, with the Jacobian of :func:`.geometry.project_jacobian` and isotropic
pixel noise ``sigma_px``. A match is *visible* when the predicted point lies in front of the
camera and inside the image, and is *gated* out when its innovation's Mahalanobis distance
exceeds ``gate_chi2`` (wrong matches, and everything after a kidnapping).

* ``active``: seed 002's choice — measure, one after the other and re-linearising after each,
  the ``measurements`` visible landmarks whose predicted measurement is most uncertain (largest
  ``det S``, the innovation covariance; the ellipse-volume criterion of the seed ranks the same).
* ``all``: measure every visible, gated match in one update (information form: 3 x 3 only).

The EKF needs a starting pose: with the start unknown it waits for the first frame with a
*fix* — the single-frame hypothesis (pair hypotheses of :mod:`.frames`, the most likely under the
robust likelihood) that puts at least ``fix_min_inliers`` matches within ``fix_max_error_px`` —
and starts there with covariance ``init_sigma``.

*Relocalization* (the standard remedy of a filter that has lost track: a validation-gate failure
test, then re-initialisation from a global fix): a frame *fails* when fewer than ``min_gated`` of
its visible matches pass the gate at the predicted state (after a kidnapping every right match
falls outside the gate; ``min_gated`` > 1 keeps a lone wrong match that happens to pass from
hiding it). After ``relocalize_after`` consecutive failing frames the filter restarts from the
frame's fix, when it has one. The test reads every match's innovation, which the active choice
computes anyway; the update still uses only ``measurements`` of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Rig, compose, project_jacobian, wrap
from .motion import OdometryNoise
from .observation import Observation


@dataclass(frozen=True)
class EKFParams:
    """EKF settings: measurement noise (px), gate, active choice (0 = all), start covariance,
    relocalization test and fix (module doc)."""

    sigma_px: float = 3.0
    gate_chi2: float = 9.21  # chi-square 99 % quantile of 2 degrees of freedom
    measurements: int = 3
    init_sigma_m: float = 0.3
    init_sigma_deg: float = 10.0
    min_gated: int = 2
    relocalize_after: int = 3
    fix_min_inliers: int = 5
    fix_max_error_px: float = 6.0


def predict(mean: np.ndarray, cov: np.ndarray, odometry: np.ndarray, noise: OdometryNoise
            ) -> tuple[np.ndarray, np.ndarray]:
    """Mean and covariance after moving by ``odometry`` (robot frame) with its noise."""
    c, s = np.cos(mean[2]), np.sin(mean[2])
    dx, dy = odometry[0], odometry[1]
    F = np.array([[1.0, 0.0, -s * dx - c * dy], [0.0, 1.0, c * dx - s * dy], [0.0, 0.0, 1.0]])
    G = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    U = np.diag(noise.std(odometry) ** 2)
    return compose(mean, odometry), F @ cov @ F.T + G @ U @ G.T


def _visible(rig: Rig, uv: np.ndarray, depth: np.ndarray) -> np.ndarray:
    cam = rig.camera
    return (depth > 0) & (uv[:, 0] >= -0.5) & (uv[:, 0] <= cam.width - 0.5) \
        & (uv[:, 1] >= -0.5) & (uv[:, 1] <= cam.height - 0.5)


def _linearise(rig, mean, cov, obs, sigma_px):
    """Predicted pixels, Jacobians, innovations, innovation covariances and Mahalanobis distances."""
    uv, depth, J = project_jacobian(rig, mean, obs.cams, obs.points)
    nu = obs.uv - uv
    S = J @ cov @ J.transpose(0, 2, 1) + sigma_px ** 2 * np.eye(2)
    d2 = np.einsum("mi,mij,mj->m", nu, np.linalg.inv(S), nu)
    return _visible(rig, uv, depth), J, nu, S, d2


def update(rig: Rig, mean: np.ndarray, cov: np.ndarray, obs: Observation, params: EKFParams
           ) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Mean and covariance after the frame's measurements, how many were used, and how many of
    the frame's matches passed the gate at the predicted state (the relocalization test)."""
    if len(obs) == 0:
        return mean, cov, 0, 0
    vis, J, nu, S, d2 = _linearise(rig, mean, cov, obs, params.sigma_px)
    use = vis & (d2 <= params.gate_chi2)
    gated = int(use.sum())
    if params.measurements <= 0:  # every visible, gated match at once
        if not use.any():
            return mean, cov, 0, 0
        H, r = J[use].reshape(-1, 3), nu[use].reshape(-1)
        info = np.linalg.inv(cov) + H.T @ H / params.sigma_px ** 2
        new_cov = np.linalg.inv(info)
        new = mean + new_cov @ H.T @ r / params.sigma_px ** 2
        new[2] = wrap(new[2])
        return new, 0.5 * (new_cov + new_cov.T), gated, gated
    used: set[int] = set()
    for i in range(params.measurements):
        if i:
            vis, J, nu, S, d2 = _linearise(rig, mean, cov, obs, params.sigma_px)
        ok = vis & (d2 <= params.gate_chi2) & ~np.isin(obs.landmarks, list(used))
        if not ok.any():
            break
        m = np.flatnonzero(ok)[np.argmax(np.linalg.det(S[ok]))]
        W = cov @ J[m].T @ np.linalg.inv(S[m])
        mean = mean + W @ nu[m]
        mean[2] = wrap(mean[2])
        cov = cov - W @ S[m] @ W.T
        cov = 0.5 * (cov + cov.T)
        used.add(int(obs.landmarks[m]))
    return mean, cov, len(used), gated


def initial_covariance(params: EKFParams) -> np.ndarray:
    return np.diag([params.init_sigma_m ** 2, params.init_sigma_m ** 2, np.radians(params.init_sigma_deg) ** 2])
