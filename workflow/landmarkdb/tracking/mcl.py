"""sigma-MCL (seed 001, SPEC §6.1) on a planar robot: a particle filter over (x, y, yaw).

One step, given the frame's odometry and its matches to the map:

1. *Motion proposal*: every particle moves by the odometry plus a draw of its noise model and is
   weighted by the observation likelihood (:mod:`.observation`).
2. *Dual proposal*: the pose hypotheses of the single-frame localizer (minimal samples of the
   frame's matches, each solved for a pose) are weighted by their likelihood and
   ``particles * (1 - phi)`` particles are drawn from them, jittered; each is weighted by the
   predicted belief at its pose (seed: ``w = π(s̃ | u_t) Bel(s_{t-1})``), a Gaussian kernel
   density over the moved particles, mixed with a uniform density over the free floor
   (``kidnap_prior``): without that floor a robot carried away would have zero prior where it
   now is, and the dual samples could never take over.
3. *Mixture*: the motion set carries mass ``phi`` (seed: 0.8), the dual set ``1 - phi``, each
   normalised on its own (their importance factors are not on a common scale), and ``particles``
   are drawn from the mixture by systematic (low-variance) resampling.

The estimate is the mean (circular for yaw) of the particles near the densest particle, so a
second, smaller mode does not pull it off. Frames without a hypothesis use the motion proposal
alone; frames without matches keep the moved particles unweighted.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .floor import FreeFloor
from .geometry import Rig, compose, wrap
from .motion import OdometryNoise
from .observation import LikelihoodParams, Observation, log_likelihood

# hypotheses(observation, rng) -> poses (K, 3): the single-frame localizer's candidate poses
HypothesisFn = Callable[[Observation, np.random.Generator], np.ndarray]


@dataclass(frozen=True)
class MCLParams:
    """Particle filter settings (counts, metres, degrees)."""

    particles: int = 300
    phi: float = 0.8
    jitter_m: float = 0.03
    jitter_deg: float = 1.5
    kde_bandwidth_m: float = 0.25
    kde_bandwidth_deg: float = 10.0
    kidnap_prior: float = 0.05
    estimate_radius_m: float = 0.4
    estimate_radius_deg: float = 20.0
    likelihood: LikelihoodParams = field(default_factory=LikelihoodParams)


def systematic_resample(weights: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of ``n`` draws by low-variance (systematic) resampling of normalised ``weights``."""
    positions = (rng.random() + np.arange(n)) / n
    cum = np.cumsum(weights)
    cum[-1] = 1.0
    return np.searchsorted(cum, positions, side="right").clip(0, len(weights) - 1)


def _normalise_log(logw: np.ndarray) -> np.ndarray:
    w = np.exp(logw - logw.max())
    return w / w.sum()


def mode_estimate(particles: np.ndarray, radius_m: float, radius_rad: float) -> np.ndarray:
    """Mean pose of the particles within the radii of the particle with most such neighbours."""
    d_xy = np.hypot(particles[:, None, 0] - particles[None, :, 0], particles[:, None, 1] - particles[None, :, 1])
    d_yaw = np.abs(wrap(particles[:, None, 2] - particles[None, :, 2]))
    near = (d_xy <= radius_m) & (d_yaw <= radius_rad)
    members = particles[near[np.argmax(near.sum(1))]]
    yaw = np.arctan2(np.sin(members[:, 2]).mean(), np.cos(members[:, 2]).mean())
    return np.r_[members[:, :2].mean(0), yaw]


class MCL:
    """The filter's state (particles) and its step; seeded by the caller's generator."""

    def __init__(self, rig: Rig, floor: FreeFloor, noise: OdometryNoise, params: MCLParams,
                 hypotheses: HypothesisFn, rng: np.random.Generator):
        self.rig, self.floor, self.noise, self.params = rig, floor, noise, params
        self.hypotheses, self.rng = hypotheses, rng
        self.particles = floor.sample_poses(rng, params.particles)  # unknown start: uniform
        self._uniform = 1.0 / (floor.area_m2 * 2 * np.pi)

    def _belief_density(self, moved: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """Predicted belief at ``poses``: kernel density over ``moved`` mixed with the uniform floor."""
        p = self.params
        hm, hr = p.kde_bandwidth_m, np.radians(p.kde_bandwidth_deg)
        d2 = ((poses[:, None, 0] - moved[None, :, 0]) ** 2 + (poses[:, None, 1] - moved[None, :, 1]) ** 2) / hm ** 2
        d2 += (wrap(poses[:, None, 2] - moved[None, :, 2]) / hr) ** 2
        kde = np.exp(-0.5 * d2).mean(1) / ((2 * np.pi) ** 1.5 * hm * hm * hr)
        return (1 - p.kidnap_prior) * kde + p.kidnap_prior * self._uniform

    def _dual(self, obs: Observation, moved: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` particles drawn from the localizer's hypotheses, and their normalised weights."""
        p = self.params
        hyp = np.asarray(self.hypotheses(obs, self.rng), float).reshape(-1, 3)
        if n == 0 or len(hyp) == 0:
            return np.zeros((0, 3)), np.zeros(0)
        w = _normalise_log(log_likelihood(self.rig, hyp, obs, p.likelihood))
        pick = hyp[self.rng.choice(len(hyp), n, p=w)]
        jitter = self.rng.standard_normal((n, 3)) * [p.jitter_m, p.jitter_m, np.radians(p.jitter_deg)]
        drawn = pick + jitter
        drawn[:, 2] = wrap(drawn[:, 2])
        prior = self._belief_density(moved, drawn)
        return drawn, prior / prior.sum()

    def step(self, odometry: np.ndarray | None, obs: Observation) -> np.ndarray:
        """Advance by one frame (``odometry`` None for the first frame) and return the estimate."""
        p, n = self.params, self.params.particles
        moved = self.particles
        if odometry is not None:
            moved = compose(moved, self.noise.sample(odometry, self.rng, size=n))
        if len(obs) == 0:
            self.particles = moved
        else:
            w_motion = _normalise_log(log_likelihood(self.rig, moved, obs, p.likelihood))
            n_dual = int(round(n * (1 - p.phi)))
            dual, w_dual = self._dual(obs, moved, n_dual)
            if len(dual):
                pool = np.vstack([moved, dual])
                weights = np.r_[p.phi * w_motion, (1 - p.phi) * w_dual]
            else:
                pool, weights = moved, w_motion
            self.particles = pool[systematic_resample(weights, n, self.rng)]
        return mode_estimate(self.particles, p.estimate_radius_m, np.radians(p.estimate_radius_deg))
