"""Snakemake script of rules tracking_database, tracking_switching and tracking_odometry: every
tracker on one trajectory with one landmark database (region switching on a region database; or
odometry alone; the trackers: ``tracking.run``)."""

import cv2
import numpy as np
from threadpoolctl import threadpool_limits

from landmarkdb import stage
from landmarkdb.artifacts import provenance, read_parquet, write_parquet, write_seconds
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.localize import LocalizeParams
from landmarkdb.localize.tables import camera_height, read_query_features
from landmarkdb.logs import log
from landmarkdb.tracking.databases import tracking_database
from landmarkdb.tracking.recording import read_recording
from landmarkdb.tracking.run import (SWITCHING, TRACKER_NAMES, recorded_sequence, run_dead_reckoning,
                                    track_recording)
from landmarkdb.tracking.settings import TrackingSettings, trajectory_floor
from landmarkdb.tracking.tables import SECONDS_MEANING, track_table


def main(snakemake):
    cv2.setNumThreads(1)  # times are CPU seconds on one core (tracking.run)
    with threadpool_limits(1):
        track(snakemake)


def track(snakemake):
    inp, out, par, wc = snakemake.input, snakemake.output, snakemake.params, snakemake.wildcards
    settings = TrackingSettings.from_config(par.tracking)
    rec = read_recording(par.folder)
    record_inputs = {k: inp[k] for k in inp.keys() if k != "images"}

    def write(path, method, seq, track, extra=None):
        record = provenance("tracking", {"method": method, "tracking": par.tracking}, record_inputs)
        record.update(extra or {})
        write_parquet(track_table(seq, track, settings.protocol), path, stage="tracking", params={},
                      record=record)
        write_seconds(path, track.seconds, SECONDS_MEANING)

    if snakemake.rule == "tracking_odometry":
        seq, _ = recorded_sequence(rec, settings, wc.trajectory)
        write(out[0], "odometry", seq, run_dead_reckoning(seq))
        return

    loc = par.localize
    db_poses = read_poses(inp.poses, par.snap)
    db = tracking_database(wc.database, read_parquet(inp.points), read_parquet(inp.members), loc["descriptors"],
                           db_poses, read_parquet(inp.regions) if "regions" in inp.keys() else None,
                           int(loc["seed"]), int(loc["ilp_node_limit"]))
    images = rec.images.column("image").to_pylist()
    cams = np.asarray(rec.images.column("camera"))
    frames = read_query_features(inp.features, images, np.asarray(rec.offsets_deg)[cams],
                                 np.asarray(rec.images.column("frame")), len(rec.truth))
    floor = trajectory_floor(par.floor_preset, par.tracking, wc.dataset, db_poses)
    trackers = (SWITCHING,) if snakemake.rule == "tracking_switching" else TRACKER_NAMES
    seq, tracks = track_recording(rec, frames, db, read_camera(inp.camera), camera_height(read_parquet(inp.fitted)),
                                  floor, settings, LocalizeParams(**loc["localizer"]), int(loc["seed"]),
                                  wc.trajectory, trackers)
    database = {"name": db.name, "landmarks": db.n_points, "descriptors": db.n_descriptors, "bytes": db.nbytes}
    for (name, camera_set), track in tracks.items():
        within = np.isfinite(track.estimate[:, 0])
        log.info("%s-%s-%s: %d frames, %.0f %% with an estimate, median %.3f s per frame", name,
                 camera_set, db.name, len(seq.frames), 100 * within.mean(), np.median(track.seconds))
        write(out[f"{name.replace('-', '_')}_{camera_set}"], f"{name}-{camera_set}-{db.name}", seq, track, {"database": database})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
