"""Parquet rows of ``data/<d>/tracking/<method>_<trajectory>.parquet`` (one row per sequence frame)."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable

import numpy as np
import pyarrow as pa

from .protocol import FrameScores, ProtocolParams, Sequence, errors, summarize
from .run import Track

TRACK_SCHEMA = pa.schema([
    ("frame", pa.int32()),              # sequence frame (0 = the start)
    ("recorded_frame", pa.int32()),     # frame of the recording it shows (the kidnapping jumps)
    ("after_kidnap", pa.bool_()),       # the frame comes after the kidnapping
    ("true_x", pa.float64()), ("true_y", pa.float64()), ("true_yaw_deg", pa.float64()),
    ("x", pa.float64()), ("y", pa.float64()), ("yaw_deg", pa.float64()),  # estimate; NaN: none
    ("position_error_m", pa.float64()),
    ("heading_error_deg", pa.float64()),
    ("within", pa.bool_()),             # within (max_error_m, max_error_deg)
    ("matches", pa.int32()),            # 2D-3D matches of the frame (single-frame: of its search)
    ("used", pa.int32()),               # measurements used (EKF), inliers (single-frame), matches (MCL),
                                        # 1 on locally searched frames (region switching)
    ("searched", pa.int32()),           # database descriptors the frame's images were matched against
])  # each frame's time is in the sidecar <table>.seconds.json
SECONDS_MEANING = "CPU seconds of each frame (tracker plus matching, without SIFT), in the table's row order"


def track_table(seq: Sequence, track: Track, params: ProtocolParams) -> pa.Table:
    pos, yaw = errors(track.estimate, seq.truth)
    n = len(seq.frames)
    within = (pos <= params.max_error_m) & (yaw <= params.max_error_deg)
    after = np.arange(n) >= (seq.kidnapped_at if seq.kidnapped_at is not None else n)
    cols = {
        "frame": np.arange(n, dtype=np.int32), "recorded_frame": seq.frames.astype(np.int32),
        "after_kidnap": after,
        "true_x": seq.truth[:, 0], "true_y": seq.truth[:, 1], "true_yaw_deg": np.degrees(seq.truth[:, 2]),
        "x": track.estimate[:, 0], "y": track.estimate[:, 1], "yaw_deg": np.degrees(track.estimate[:, 2]),
        "position_error_m": pos, "heading_error_deg": yaw, "within": within,
        "matches": track.matches.astype(np.int32), "used": track.used.astype(np.int32),
        "searched": track.searched.astype(np.int32),
    }
    return pa.table(cols, schema=TRACK_SCHEMA)


def tracking_metrics(tracks: Iterable[tuple[str, pa.Table, list[float], dict | None]], protocol: dict) -> dict:
    """The "tracking" metrics fragment: per method, summed over its trajectories and per
    trajectory. ``tracks``: (file stem ``<method>_<trajectory>``, per-frame table of
    ``TRACK_SCHEMA``, its frames' seconds, its database record) of every tracking table."""
    params = ProtocolParams(**protocol)
    runs, databases = defaultdict(dict), {}
    for stem, t, seconds, database in tracks:
        method, trajectory = stem.rsplit("_", 1)
        after = np.asarray(t.column("after_kidnap"))
        runs[method][trajectory] = FrameScores(
            np.asarray(t.column("position_error_m")), np.asarray(t.column("heading_error_deg")),
            np.asarray(seconds), np.asarray(t.column("matches")), int(np.argmax(after)) if after.any() else None,
            np.asarray(t.column("searched")))
        databases[method] = database
    methods = {method: {"database": databases[method],
                        **summarize([by_trajectory[k] for k in sorted(by_trajectory)], params),
                        "trajectories": {k: summarize([v], params) for k, v in sorted(by_trajectory.items())}}
               for method, by_trajectory in sorted(runs.items())}
    return {"tracking": {"protocol": protocol, "methods": methods}}
