"""Test protocols on a recorded trajectory, and the per-frame scores.

* *Unknown start*: every filter starts without a pose (MCL: particles uniform over the free
  floor; EKF: from its first single-frame fix).
* *Kidnapping*: before sequence frame ``kidnap_fraction * frames`` the robot is carried to another place of its own
  trajectory — the sequence continues at a recorded frame ``j`` at least ``min_distance_m`` from
  where it was — while odometry reports the step it would have made. No extra images are
  rendered: the kidnapped sequence is a splice of the recorded one.

A frame is *within* when its estimate is within (``max_error_m``, ``max_error_deg``) of the truth
(seed 001's 20 cm and 6°); a filter has *converged* (or *recovered*) at the first frame from which
``stable_frames`` consecutive frames are within.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import wrap


@dataclass(frozen=True)
class Sequence:
    """The frames a filter sees: recorded frame index, true pose, odometry into each frame."""

    frames: np.ndarray        # (N,) index into the recorded trajectory
    truth: np.ndarray         # (N, 3)
    odometry: np.ndarray      # (N, 3); row 0 unused (NaN): the first frame has no increment
    kidnapped_at: int | None  # first sequence frame after the kidnapping


@dataclass(frozen=True)
class ProtocolParams:
    """Kidnapping and scoring settings (frames, metres, degrees)."""

    kidnap_fraction: float = 0.5
    kidnap_min_distance_m: float = 1.5
    kidnap_min_after: int = 100
    max_error_m: float = 0.2
    max_error_deg: float = 6.0
    stable_frames: int = 10


def kidnap_sequence(truth: np.ndarray, odometry: np.ndarray, params: ProtocolParams,
                    rng: np.random.Generator) -> Sequence:
    """The recorded trajectory (``odometry[i]``: frame i -> i+1), with the kidnapping spliced in.

    Without a frame far enough away (or with ``kidnap_fraction`` 0) the sequence is the recorded
    one without kidnapping.
    """
    n = len(truth)
    at = int(round(params.kidnap_fraction * n))
    odo = np.vstack([np.full((1, 3), np.nan), odometry])
    if 0 < at < n:
        far = np.hypot(*(truth[:, :2] - truth[at - 1, :2]).T) >= params.kidnap_min_distance_m
        far &= np.arange(n) <= n - min(params.kidnap_min_after, n - at)
        if far.any():
            j = int(rng.choice(np.flatnonzero(far)))
            frames = np.r_[np.arange(at), np.arange(j, n)]
            odometry_seq = np.vstack([odo[:at], odo[at:at + 1], odo[j + 1:]])
            return Sequence(frames, truth[frames], odometry_seq, at)
    return Sequence(np.arange(n), truth, odo, None)


def errors(estimate: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and absolute heading (deg) errors per frame; NaN where there is no estimate."""
    pos = np.hypot(estimate[:, 0] - truth[:, 0], estimate[:, 1] - truth[:, 1])
    yaw = np.degrees(np.abs(wrap(estimate[:, 2] - truth[:, 2])))
    return pos, yaw


def settled_at(within: np.ndarray, start: int, stop: int, stable: int) -> int | None:
    """First frame f in [start, stop) with ``stable`` within-frames from f on (fewer if the segment
    ends first, but at least one); None if there is none."""
    for f in range(start, stop):
        window = within[f:min(f + stable, stop)]
        if window.all() and (len(window) == stable or f + len(window) == stop):
            return f
    return None


@dataclass(frozen=True)
class FrameScores:
    """One tracker on one sequence: per-frame errors, time and matches, and the kidnapping frame."""

    position_error_m: np.ndarray
    heading_error_deg: np.ndarray
    seconds: np.ndarray
    matches: np.ndarray
    kidnapped_at: int | None
    searched: np.ndarray | None = None  # database descriptors searched per frame


def _settling(scores: FrameScores, params: ProtocolParams) -> tuple[np.ndarray, np.ndarray, int | None, int | None]:
    """(within, tracked, converged frame, recovered frame) of one sequence: tracked frames are
    those from convergence to the kidnapping and from the recovery on."""
    pos, yaw = scores.position_error_m, scores.heading_error_deg
    n = len(pos)
    within = (pos <= params.max_error_m) & (yaw <= params.max_error_deg)
    k = scores.kidnapped_at if scores.kidnapped_at is not None else n
    conv = settled_at(within, 0, k, params.stable_frames)
    rec = settled_at(within, k, n, params.stable_frames) if k < n else None
    tracked = np.zeros(n, bool)
    if conv is not None:
        tracked[conv:k] = True
    if rec is not None:
        tracked[rec:] = True
    return within, tracked, conv, None if rec is None else rec - k


def summarize(runs: list[FrameScores], params: ProtocolParams) -> dict:
    """Convergence and recovery of each run, and the error statistics pooled over the tracked
    frames of all runs (after convergence and after recovery); times over all frames."""
    within, tracked, conv, rec = zip(*(_settling(r, params) for r in runs))
    within, tracked = np.concatenate(within), np.concatenate(tracked)
    pos = np.concatenate([r.position_error_m for r in runs])
    yaw = np.concatenate([r.heading_error_deg for r in runs])
    seconds = np.concatenate([r.seconds for r in runs])
    matches = np.concatenate([r.matches for r in runs])

    def stat(values, q):
        v = values[tracked & np.isfinite(values)]
        return float(np.percentile(v, q)) if len(v) else None

    return {
        "runs": len(runs),
        "frames": int(len(pos)),
        "frames_to_converge": list(conv),
        "frames_to_recover": list(rec),
        "kidnapped": sum(r.kidnapped_at is not None for r in runs),
        "tracked_share": float(tracked.mean()),
        "within_share": float(within.mean()),
        "within_share_tracked": float(within[tracked].mean()) if tracked.any() else None,
        "position_error_median_m": stat(pos, 50),
        "position_error_p95_m": stat(pos, 95),
        "heading_error_median_deg": stat(yaw, 50),
        "heading_error_p95_deg": stat(yaw, 95),
        "seconds_per_frame_median": float(np.median(seconds)),
        "seconds_per_frame_p95": float(np.percentile(seconds, 95)),
        "matches_per_frame_median": float(np.median(matches)),
        "seconds_per_frame_mean": float(np.mean(seconds)),
        "matches_per_frame_mean": float(np.mean(matches)),
        "descriptors_searched_per_frame_mean": (
            float(np.mean(np.concatenate([r.searched for r in runs])))
            if all(r.searched is not None for r in runs) else None),
    }
