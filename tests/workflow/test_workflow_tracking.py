"""End to end: the tracking stage on room-tiny (trajectory, trackers, metrics, report)."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from landmarkdb.artifacts import read_seconds
from landmarkdb.tracking.recording import read_recording
from landmarkdb.tracking.tables import TRACK_SCHEMA

TRACKERS = ["mcl", "ekf-active", "ekf-all", "single"]


@pytest.mark.slow
def test_tracking_stage_on_room_tiny(tiny_run, config):
    data = tiny_run / "data" / "room-tiny"
    frames = config["tracking"]["trajectories"]["room-tiny"]["frames"]
    (name, n), = frames.items()
    rec = read_recording(data / "trajectories" / name)
    assert len(rec.truth) == n and rec.images.num_rows == n * len(rec.offsets_deg)
    steps = np.hypot(*np.diff(rec.truth[:, :2], axis=0).T)
    assert steps.max() <= config["tracking"]["path"]["step_max_m"] + 1e-9
    tables = {}
    for db in config["tracking"]["databases"]:
        regional = db != "full" and not db.startswith(("kcover_", "ilp_", "random_"))
        for m in TRACKERS + (["mcl-switch"] if regional else []):  # switching needs regions
            for cam in ("rig", "forward"):
                tables[f"{m}-{cam}-{db}"] = pq.read_table(data / "tracking" / f"{m}-{cam}-{db}_{name}.parquet")
    tables["odometry"] = pq.read_table(data / "tracking" / f"odometry_{name}.parquet")
    for key, t in tables.items():
        assert t.schema.remove_metadata() == TRACK_SCHEMA
        path = data / "tracking" / f"{key}_{name}.parquet"
        assert all(s >= 0 for s in read_seconds(path, t.num_rows))  # timings beside the table
        err = t.column("position_error_m").to_numpy()
        within = t.column("within").to_numpy()
        assert not within[np.isnan(err)].any()
    odo = tables["odometry"]
    assert odo.column("position_error_m")[0].as_py() == 0.0  # dead reckoning starts at the truth
    metrics = json.loads((tiny_run / "reports" / "room-tiny" / "metrics.json").read_text())
    assert set(metrics["tracking"]["methods"]) == set(tables)
    html = (tiny_run / "reports" / "room-tiny" / "index.html").read_text()
    assert "Tracking a moving robot" in html
