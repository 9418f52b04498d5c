"""Run every tracker over a sequence and collect per-frame results (pure: arrays in, arrays out).

Matching is done once per recorded frame (:func:`.frames.observe`) and timed; each tracker's time
per frame is its own time plus that frame's matching time (for the forward camera, the forward
image's matching only), so "seconds" always includes matching and never SIFT. Times are CPU
seconds of the process (``time.process_time``): on a shared machine wall time measures the
neighbours; the stage runs its trackers on one thread, so CPU time is time on one core.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from . import ekf as ekf_mod
from ..camera import Camera
from ..localize import LandmarkDatabase, LocalizeParams, Prior, Query, localize_full, localize_regions
from ..logs import progress
from .floor import FreeFloor
from .frames import observe, pair_hypotheses
from .geometry import Rig
from .mcl import MCL, MCLParams
from .motion import OdometryNoise, dead_reckoning
from .observation import LikelihoodParams, Observation, log_likelihood
from .protocol import Sequence, kidnap_sequence
from .recording import Recording
from .settings import TrackingSettings


@dataclass(frozen=True)
class FrameMatches:
    """Per recorded frame: its observation and the matching time of each rig camera's image."""

    observations: list[Observation]
    match_seconds: np.ndarray  # (frames, cameras)

    def view(self, frame: int, cams: np.ndarray) -> tuple[Observation, float]:
        """The frame's matches seen by rig cameras ``cams``, and their matching time."""
        obs = self.observations[frame]
        return obs.subset(np.isin(obs.cams, cams)), float(self.match_seconds[frame, cams].sum())


@dataclass
class Track:
    """Per sequence frame: estimate (NaN: none), seconds, matches used, measurements used."""

    estimate: np.ndarray
    seconds: np.ndarray
    matches: np.ndarray
    used: np.ndarray


def _track(n: int) -> Track:
    return Track(np.full((n, 3), np.nan), np.zeros(n), np.zeros(n, int), np.zeros(n, int))


def run_mcl(seq: Sequence, data: FrameMatches, cams: np.ndarray, rig: Rig, floor: FreeFloor,
            noise: OdometryNoise, params: MCLParams, hypotheses: int, rng: np.random.Generator) -> Track:
    """sigma-MCL from an unknown start (particles uniform over the free floor)."""
    out = _track(len(seq.frames))
    mcl = MCL(rig, floor, noise, params, lambda obs, r: pair_hypotheses(rig, obs, hypotheses, r), rng)
    for t, f in enumerate(seq.frames):
        obs, t_match = data.view(f, cams)
        start = time.process_time()
        out.estimate[t] = mcl.step(None if t == 0 else seq.odometry[t], obs)
        out.seconds[t] = time.process_time() - start + t_match
        out.matches[t] = out.used[t] = len(obs)
    return out


def run_ekf(seq: Sequence, data: FrameMatches, cams: np.ndarray, rig: Rig, noise: OdometryNoise,
            params: ekf_mod.EKFParams, hypotheses: int, likelihood: LikelihoodParams,
            rng: np.random.Generator) -> Track:
    """EKF with a known map; it starts at the first frame whose pair hypotheses give a pose (the
    most likely hypothesis under the robust likelihood) and is never re-initialised."""
    out = _track(len(seq.frames))
    mean = cov = None
    for t, f in enumerate(seq.frames):
        obs, t_match = data.view(f, cams)
        start = time.process_time()
        used = 0
        if mean is not None:
            mean, cov = ekf_mod.predict(mean, cov, seq.odometry[t], noise)
            mean, cov, used = ekf_mod.update(rig, mean, cov, obs, params)
        else:
            hyp = pair_hypotheses(rig, obs, hypotheses, rng)
            if len(hyp):
                mean = hyp[np.argmax(log_likelihood(rig, hyp, obs, likelihood))]
                cov = ekf_mod.initial_covariance(params)
                mean, cov, used = ekf_mod.update(rig, mean, cov, obs, params)
        out.seconds[t] = time.process_time() - start + t_match
        out.matches[t], out.used[t] = len(obs), used
        if mean is not None:
            out.estimate[t] = mean
    return out


def run_dead_reckoning(seq: Sequence) -> Track:
    """Odometry only, from the true start pose (dead reckoning cannot find an unknown start)."""
    out = _track(len(seq.frames))
    start = time.process_time()
    out.estimate[:] = dead_reckoning(seq.truth[0], seq.odometry[1:])
    out.seconds[:] = (time.process_time() - start) / len(seq.frames)
    return out


def run_single_frame(seq: Sequence, frames: list[Query], cams: np.ndarray, db: LandmarkDatabase,
                     camera: Camera, height: float, params: LocalizeParams, seed: int) -> Track:
    """The localize stage's single-frame localizer on every frame, no filter: the region database
    in its on-line mode (the neighbourhood of the region holding the previous frame's estimate
    first), the full database with all its descriptors. A frame without a pose has no estimate."""
    out = _track(len(seq.frames))
    prior = None
    for t, f in enumerate(seq.frames):
        q = frames[f]
        query = Query(tuple(q.keypoints[c] for c in cams), tuple(q.descriptors[c] for c in cams),
                      tuple(q.yaw_offsets_deg[c] for c in cams))
        rng = np.random.default_rng([seed, 3, t])
        start = time.process_time()
        if db.regions is not None:
            est = localize_regions(db, query, camera, height, params, rng, prior)
            prior = Prior(est.x, est.y, est.yaw_deg) if est.success else None
        else:
            est = localize_full(db, query, camera, height, params, rng)
        out.seconds[t] = time.process_time() - start
        out.matches[t], out.used[t] = est.n_matches, est.n_inliers
        if est.success:
            out.estimate[t] = [est.x, est.y, np.radians(est.yaw_deg)]
    return out


def match_frames(db: LandmarkDatabase, frames: list[Query], frame_cams: list[np.ndarray], n_cams: int,
                 ratio: float) -> FrameMatches:
    """Every recorded frame matched once against ``db``, each rig camera's image timed on its own
    (CPU seconds); ``frame_cams[f]`` are the rig cameras of frame f's images, in query order."""
    observations, seconds = [], np.zeros((len(frames), n_cams))
    for f in progress(range(len(frames)), len(frames), f"match {db.name}"):
        parts = []
        for q, cam in zip(range(len(frame_cams[f])), frame_cams[f]):
            start = time.process_time()
            parts.append(observe(db, [frames[f].keypoints[q]], [frames[f].descriptors[q]], [int(cam)], ratio))
            seconds[f, cam] = time.process_time() - start
        observations.append(Observation.concat(parts))
    return FrameMatches(observations, seconds)


def run_trackers(seq: Sequence, data: FrameMatches, frames: list[Query], db: LandmarkDatabase,
                 camera: Camera, rig: Rig, floor: FreeFloor, settings: TrackingSettings,
                 localizer: LocalizeParams, localize_seed: int, salt: list[int]
                 ) -> dict[tuple[str, str], Track]:
    """Every tracker (mcl, ekf-active, ekf-all, single) with the whole rig and with the forward
    camera alone (the one nearest heading 0), by (tracker, "rig" | "forward"); each filter draws
    from ``default_rng([*salt, i])``."""
    forward = int(np.argmin(np.abs(((np.asarray(rig.offsets_deg) + 180) % 360) - 180)))
    s = settings
    tracks = {}
    for camera_set, cam_idx in (("rig", np.arange(len(rig.offsets_deg))), ("forward", np.array([forward]))):
        tracks |= {
            ("mcl", camera_set): run_mcl(seq, data, cam_idx, rig, floor, s.noise, s.mcl, s.hypotheses,
                                         np.random.default_rng([*salt, 1])),
            ("ekf-active", camera_set): run_ekf(seq, data, cam_idx, rig, s.noise, s.ekf, s.hypotheses,
                                                s.mcl.likelihood, np.random.default_rng([*salt, 2])),
            ("ekf-all", camera_set): run_ekf(seq, data, cam_idx, rig, s.noise, replace(s.ekf, measurements=0),
                                             s.hypotheses, s.mcl.likelihood, np.random.default_rng([*salt, 3])),
            ("single", camera_set): run_single_frame(seq, frames, cam_idx, db, camera, rig.height_m,
                                                     localizer, localize_seed),
        }
    return tracks


def recorded_sequence(rec: Recording, settings: TrackingSettings, trajectory: str) -> tuple[Sequence, list[int]]:
    """The sequence the trackers see on a recording (kidnapping spliced in, drawn from the
    trajectory's own generator) and the salt of that generator, which seeds the filters too."""
    salt = [settings.seed, 17, sum(map(ord, trajectory))]
    return kidnap_sequence(rec.truth, rec.odometry, settings.protocol, np.random.default_rng(salt)), salt


def track_recording(rec: Recording, frames: list[Query], db: LandmarkDatabase, camera: Camera, height_m: float,
                    floor: FreeFloor, settings: TrackingSettings, localizer: LocalizeParams,
                    localize_seed: int, trajectory: str) -> tuple[Sequence, dict[tuple[str, str], Track]]:
    """Every tracker of :func:`run_trackers` on one recording (``frames``: its images' features
    per recorded frame) with one database; the rig is the recording's, at ``height_m``."""
    seq, salt = recorded_sequence(rec, settings, trajectory)
    cams = np.asarray(rec.images.column("camera"))
    frame_of_image = np.asarray(rec.images.column("frame"))
    frame_cams = [cams[frame_of_image == f] for f in range(len(rec.truth))]
    data = match_frames(db, frames, frame_cams, len(rec.offsets_deg), localizer.ratio)
    rig = Rig(camera, height_m, rec.offsets_deg)
    return seq, run_trackers(seq, data, frames, db, camera, rig, floor, settings, localizer, localize_seed, salt)
