"""sigma-MCL (seed 001, SPEC §6.1) on a planar robot: a particle filter over (x, y, yaw).

One step, given the frame's odometry and its matches to the map:

1. *Motion proposal*: every particle moves by the odometry plus a draw of its noise model.
2. *Dual proposal*: the pose hypotheses of the single-frame localizer (minimal samples of the
   frame's matches, each solved for a pose) are weighted by their likelihood and
   ``particles * (1 - phi)`` particles are drawn from them, jittered (a Gaussian mixture around
   the hypotheses: the dual density ``q_d``).
3. *Weights*: the predicted belief ``Bel⁻`` is a Gaussian kernel density over the moved particles
   mixed with a uniform density over the free floor (``kidnap_prior``: without that floor a robot
   carried away would have zero prior where it now is, and the dual samples could never take over).

   * ``mixture: balance`` (default): every sample of the pool (moved and dual) is weighted by
     the importance weight of the mixture proposal ``q = phi Bel⁻ + (1 - phi) q_d`` it was drawn
     from, ``w = p(y | s) Bel⁻(s) / q(s)`` (the balance heuristic of multiple importance
     sampling): motion and dual samples on one scale, so a dual sample far from the cloud wins
     only when the observation there is more likely by more than the prior's odds against it
     (about ``log(kidnap_prior)``).
   * ``mixture: separate`` (seed 001's reading): the moved particles weighted by the likelihood,
     the dual ones by ``Bel⁻`` (seed: ``w = π(s̃ | u_t) Bel(s_{t-1})``), each set normalised on its
     own and given mass ``phi`` and ``1 - phi``. The dual set then always carries ``1 - phi``, also
     when every hypothesis is wrong: with a forward camera's few (3-6) matches a frame's best
     hypothesis is often wrong, its particles take a fifth of the mass, and the next ambiguous
     frame can let them win (room walk-c, forward camera, view-level regions SC+LS_k4_e0_views,
     sigma_px 15: 65 % of frames within (0.2 m, 6°) against 82 % with ``balance``).

   ``particles`` are drawn from the weighted pool by systematic (low-variance) resampling.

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
MIXTURES = ("balance", "separate")  # weighting of the motion and dual samples (module doc)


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
    mixture: str = "balance"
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
    # pairwise tests without an (n, n) wrap: |wrap(a - b)| <= r  <=>  cos(a - b) >= cos r (r < pi),
    # and cos(a - b) = cos a cos b + sin a sin b (a quarter of the time at 300 particles)
    xy, c, s = particles[:, :2], np.cos(particles[:, 2]), np.sin(particles[:, 2])
    sq = (xy ** 2).sum(1)
    near = (sq[:, None] + sq[None, :] - 2 * xy @ xy.T <= radius_m ** 2 + 1e-12) \
        & (np.outer(c, c) + np.outer(s, s) >= np.cos(min(radius_rad, np.pi)) - 1e-12)
    members = particles[near[np.argmax(near.sum(1))]]
    yaw = np.arctan2(np.sin(members[:, 2]).mean(), np.cos(members[:, 2]).mean())
    return np.r_[members[:, :2].mean(0), yaw]


class MCL:
    """The filter's state (particles) and its step; seeded by the caller's generator."""

    def __init__(self, rig: Rig, floor: FreeFloor, noise: OdometryNoise, params: MCLParams,
                 hypotheses: HypothesisFn, rng: np.random.Generator):
        if params.mixture not in MIXTURES:
            raise ValueError(f"mixture must be one of {MIXTURES}, not {params.mixture!r}")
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

    def _dual(self, obs: Observation, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``n`` particles drawn from the localizer's hypotheses, the hypotheses and their
        normalised likelihood weights (the components of the dual density)."""
        p = self.params
        none = np.zeros((0, 3))
        if n == 0:
            return none, none, np.zeros(0)
        hyp = np.asarray(self.hypotheses(obs, self.rng), float).reshape(-1, 3)
        if len(hyp) == 0:
            return none, none, np.zeros(0)
        w = _normalise_log(log_likelihood(self.rig, hyp, obs, p.likelihood))
        pick = hyp[self.rng.choice(len(hyp), n, p=w)]
        jitter = self.rng.standard_normal((n, 3)) * [p.jitter_m, p.jitter_m, np.radians(p.jitter_deg)]
        drawn = pick + jitter
        drawn[:, 2] = wrap(drawn[:, 2])
        return drawn, hyp, w

    def _dual_density(self, hyp: np.ndarray, w: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """The dual proposal's density at ``poses``: the hypotheses' Gaussian jitter mixture."""
        p = self.params
        sm, sr = max(p.jitter_m, 1e-6), max(np.radians(p.jitter_deg), 1e-9)
        d2 = ((poses[:, None, 0] - hyp[None, :, 0]) ** 2 + (poses[:, None, 1] - hyp[None, :, 1]) ** 2) / sm ** 2
        d2 += (wrap(poses[:, None, 2] - hyp[None, :, 2]) / sr) ** 2
        return (np.exp(-0.5 * d2) * w[None, :]).sum(1) / ((2 * np.pi) ** 1.5 * sm * sm * sr)

    def step(self, odometry: np.ndarray | None, obs: Observation, dual: bool = True) -> np.ndarray:
        """Advance by one frame (``odometry`` None for the first frame) and return the estimate;
        ``dual`` False: the motion proposal alone (a located robot, region switching's local mode)."""
        p, n = self.params, self.params.particles
        moved = self.particles
        if odometry is not None:
            moved = compose(moved, self.noise.sample(odometry, self.rng, size=n))
        if len(obs) == 0:
            self.particles = moved
        else:
            n_dual = int(round(n * (1 - p.phi))) if dual else 0
            drawn, hyp, w_hyp = self._dual(obs, n_dual)
            if not len(drawn):
                weights = _normalise_log(log_likelihood(self.rig, moved, obs, p.likelihood))
                pool = moved
            elif p.mixture == "separate":
                prior = self._belief_density(moved, drawn)
                w_motion = _normalise_log(log_likelihood(self.rig, moved, obs, p.likelihood))
                pool, weights = np.vstack([moved, drawn]), np.r_[p.phi * w_motion, (1 - p.phi) * prior / prior.sum()]
            else:
                pool = np.vstack([moved, drawn])
                bel = self._belief_density(moved, pool)
                q = p.phi * bel + (1 - p.phi) * self._dual_density(hyp, w_hyp, pool)
                weights = _normalise_log(log_likelihood(self.rig, pool, obs, p.likelihood) + np.log(bel) - np.log(q))
            self.particles = pool[systematic_resample(weights, n, self.rng)]
        return mode_estimate(self.particles, p.estimate_radius_m, np.radians(p.estimate_radius_deg))
