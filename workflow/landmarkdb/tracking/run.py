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
from .frames import observe, pair_hypotheses, single_frame_fix
from .geometry import Rig
from .mcl import MCL, MCLParams
from .motion import OdometryNoise, dead_reckoning
from .observation import LikelihoodParams, Observation
from .protocol import Sequence, kidnap_sequence
from .recording import Recording
from .settings import TrackingSettings
from .switching import RegionSearch, SwitchParams, concentrated_share, explained


@dataclass(frozen=True)
class FrameMatches:
    """Per recorded frame: its observation and the matching time of each rig camera's image;
    ``descriptors``: the database descriptors each image was matched against."""

    observations: list[Observation]
    match_seconds: np.ndarray  # (frames, cameras)
    descriptors: int = 0

    def view(self, frame: int, cams: np.ndarray) -> tuple[Observation, float]:
        """The frame's matches seen by rig cameras ``cams``, and their matching time."""
        obs = self.observations[frame]
        return obs.subset(np.isin(obs.cams, cams)), float(self.match_seconds[frame, cams].sum())


@dataclass
class Track:
    """Per sequence frame: estimate (NaN: none), seconds, matches, measurements used, and the
    database descriptors searched (summed over the frame's images)."""

    estimate: np.ndarray
    seconds: np.ndarray
    matches: np.ndarray
    used: np.ndarray
    searched: np.ndarray


def _track(n: int) -> Track:
    return Track(np.full((n, 3), np.nan), np.zeros(n), np.zeros(n, int), np.zeros(n, int), np.zeros(n, int))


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
        out.searched[t] = data.descriptors * len(cams)
    return out


def run_mcl_switching(seq: Sequence, frames: list[Query], cams: np.ndarray, db: LandmarkDatabase, rig: Rig,
                      floor: FreeFloor, noise: OdometryNoise, params: MCLParams, switch: SwitchParams,
                      hypotheses: int, ratio: float, rng: np.random.Generator) -> Track:
    """sigma-MCL with region switching (:mod:`.switching`) on a region database: each frame
    matched (and timed) inside the loop against the descriptors its mode searches; ``used`` is 1
    on frames searched locally, 0 on global ones."""
    out = _track(len(seq.frames))
    search = RegionSearch(db)
    mcl = MCL(rig, floor, noise, params, lambda obs, r: pair_hypotheses(rig, obs, hypotheses, r), rng)
    radius_rad = np.radians(params.estimate_radius_deg)
    offsets = np.asarray(rig.offsets_deg)[cams]
    local = False
    for t, f in enumerate(seq.frames):
        q = frames[f]
        start = time.process_time()
        rows = None
        if local:
            _, core = concentrated_share(mcl.particles, out.estimate[t - 1], params.estimate_radius_m, radius_rad)
            rows = search.descriptor_rows(search.regions(core, offsets))
        obs = search.observe([q.keypoints[c] for c in cams], [q.descriptors[c] for c in cams], [int(c) for c in cams],
                             ratio, rows)
        estimate = mcl.step(None if t == 0 else seq.odometry[t], obs, dual=not local)
        share, _ = concentrated_share(mcl.particles, estimate, params.estimate_radius_m, radius_rad)
        out.used[t] = int(local)
        local = share >= switch.concentrated_share and \
            explained(rig, estimate, obs, switch.max_error_px) >= switch.min_explained
        out.seconds[t] = time.process_time() - start
        out.estimate[t], out.matches[t] = estimate, len(obs)
        out.searched[t] = (db.n_descriptors if rows is None else len(rows)) * len(cams)
    return out


def run_ekf(seq: Sequence, data: FrameMatches, cams: np.ndarray, rig: Rig, noise: OdometryNoise,
            params: ekf_mod.EKFParams, hypotheses: int, likelihood: LikelihoodParams,
            rng: np.random.Generator) -> Track:
    """EKF with a known map (:mod:`.ekf`): it starts at the first frame with a single-frame fix
    and restarts from one after ``relocalize_after`` consecutive frames failing the gate test."""
    out = _track(len(seq.frames))
    mean = cov = None
    failing = 0
    for t, f in enumerate(seq.frames):
        obs, t_match = data.view(f, cams)
        start = time.process_time()
        used = 0
        if mean is not None:
            mean, cov = ekf_mod.predict(mean, cov, seq.odometry[t], noise)
            mean, cov, used, gated = ekf_mod.update(rig, mean, cov, obs, params)
            failing = failing + 1 if len(obs) >= params.min_gated and gated < params.min_gated else 0
        if mean is None or failing >= params.relocalize_after:
            fix = single_frame_fix(rig, obs, hypotheses, likelihood, params.fix_min_inliers,
                                   params.fix_max_error_px, rng)
            if fix is not None:
                mean, cov, used, _ = ekf_mod.update(rig, fix, ekf_mod.initial_covariance(params), obs, params)
                failing = 0
        out.seconds[t] = time.process_time() - start + t_match
        out.matches[t], out.used[t], out.searched[t] = len(obs), used, data.descriptors * len(cams)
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
        out.matches[t], out.used[t], out.searched[t] = est.n_matches, est.n_inliers, est.descriptors_searched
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
    return FrameMatches(observations, seconds, db.n_descriptors)


TRACKER_NAMES = ("mcl", "ekf-active", "ekf-all", "single")  # trackers of every database
SWITCHING = "mcl-switch"  # region switching: region databases only
CAMERA_SETS = ("rig", "forward")


def forward_camera(rig: Rig) -> int:
    """The rig camera nearest heading offset 0."""
    return int(np.argmin(np.abs(((np.asarray(rig.offsets_deg) + 180) % 360) - 180)))


def run_trackers(seq: Sequence, data: FrameMatches | None, frames: list[Query], db: LandmarkDatabase,
                 camera: Camera, rig: Rig, floor: FreeFloor, settings: TrackingSettings,
                 localizer: LocalizeParams, localize_seed: int, salt: list[int],
                 trackers: tuple[str, ...] | list[str] = TRACKER_NAMES,
                 camera_sets: tuple[str, ...] | list[str] = CAMERA_SETS) -> dict[tuple[str, str], Track]:
    """The ``trackers`` (of mcl, ekf-active, ekf-all, single, mcl-switch; default: all but
    mcl-switch) with the whole rig and with the forward camera alone (:func:`forward_camera`), by
    (tracker, "rig" | "forward"); each filter draws from ``default_rng([*salt, i])``. ``data``
    (every frame matched once, :func:`match_frames`) is needed by mcl and the EKFs."""
    s = settings
    runners = {
        "mcl": lambda cam_idx: run_mcl(seq, data, cam_idx, rig, floor, s.noise, s.mcl, s.hypotheses,
                                       np.random.default_rng([*salt, 1])),
        "ekf-active": lambda cam_idx: run_ekf(seq, data, cam_idx, rig, s.noise, s.ekf, s.hypotheses,
                                              s.mcl.likelihood, np.random.default_rng([*salt, 2])),
        "ekf-all": lambda cam_idx: run_ekf(seq, data, cam_idx, rig, s.noise, replace(s.ekf, measurements=0),
                                           s.hypotheses, s.mcl.likelihood, np.random.default_rng([*salt, 3])),
        "single": lambda cam_idx: run_single_frame(seq, frames, cam_idx, db, camera, rig.height_m,
                                                   localizer, localize_seed),
        SWITCHING: lambda cam_idx: run_mcl_switching(seq, frames, cam_idx, db, rig, floor, s.noise, s.mcl,
                                                     s.switching, s.hypotheses, localizer.ratio,
                                                     np.random.default_rng([*salt, 1])),
    }
    unknown = [t for t in trackers if t not in runners] + [c for c in camera_sets if c not in CAMERA_SETS]
    if unknown:
        raise ValueError(f"unknown tracker or camera set {unknown[0]!r}")
    sets = {"rig": np.arange(len(rig.offsets_deg)), "forward": np.array([forward_camera(rig)])}
    return {(name, c): runners[name](sets[c]) for c in CAMERA_SETS if c in camera_sets
            for name in trackers}


def recorded_sequence(rec: Recording, settings: TrackingSettings, trajectory: str) -> tuple[Sequence, list[int]]:
    """The sequence the trackers see on a recording (kidnapping spliced in, drawn from the
    trajectory's own generator) and the salt of that generator, which seeds the filters too."""
    salt = [settings.seed, 17, sum(map(ord, trajectory))]
    return kidnap_sequence(rec.truth, rec.odometry, settings.protocol, np.random.default_rng(salt)), salt


def track_recording(rec: Recording, frames: list[Query], db: LandmarkDatabase, camera: Camera, height_m: float,
                    floor: FreeFloor, settings: TrackingSettings, localizer: LocalizeParams,
                    localize_seed: int, trajectory: str, trackers: tuple[str, ...] | list[str] = TRACKER_NAMES
                    ) -> tuple[Sequence, dict[tuple[str, str], Track]]:
    """The ``trackers`` of :func:`run_trackers` on one recording (``frames``: its images' features
    per recorded frame) with one database; the rig is the recording's, at ``height_m``."""
    seq, salt = recorded_sequence(rec, settings, trajectory)
    cams = np.asarray(rec.images.column("camera"))
    frame_of_image = np.asarray(rec.images.column("frame"))
    frame_cams = [cams[frame_of_image == f] for f in range(len(rec.truth))]
    data = None
    if any(t != SWITCHING for t in trackers):
        data = match_frames(db, frames, frame_cams, len(rec.offsets_deg), localizer.ratio)
    rig = Rig(camera, height_m, rec.offsets_deg)
    return seq, run_trackers(seq, data, frames, db, camera, rig, floor, settings, localizer, localize_seed, salt,
                             trackers)
