"""Snakemake script of rules tracking_database and tracking_odometry: every tracker on one
trajectory, with one landmark database (or odometry alone; the trackers: ``tracking.run``)."""

import cv2
import numpy as np
from threadpoolctl import threadpool_limits

from landmarkdb import stage
from landmarkdb.artifacts import provenance, read_parquet, write_parquet, write_seconds
from landmarkdb.dataset import read_camera, read_poses, unique_poses
from landmarkdb.localize import (LandmarkDatabase, LocalizeParams, Regions, full_database,
                                 region_database)
from landmarkdb.localize.tables import camera_height, read_query_features
from landmarkdb.logs import log
from landmarkdb.tracking import Rig
from landmarkdb.tracking.protocol import kidnap_sequence
from landmarkdb.tracking.recording import read_recording
from landmarkdb.tracking.run import match_frames, run_dead_reckoning, run_trackers
from landmarkdb.tracking.settings import TrackingSettings, dataset_floor, preset_floor
from landmarkdb.tracking.tables import SECONDS_MEANING, track_table


def main(snakemake):
    cv2.setNumThreads(1)  # times are CPU seconds on one core (tracking.run)
    with threadpool_limits(1):
        track(snakemake)


def track(snakemake):
    inp, out, par, wc = snakemake.input, snakemake.output, snakemake.params, snakemake.wildcards
    settings = TrackingSettings.from_config(par.tracking)
    rec = read_recording(par.folder)
    salt = [settings.seed, 17, sum(map(ord, wc.trajectory))]
    seq = kidnap_sequence(rec.truth, rec.odometry, settings.protocol, np.random.default_rng(salt))
    record_inputs = {k: inp[k] for k in inp.keys() if k != "images"}

    def write(path, method, track, extra=None):
        record = provenance("tracking", {"method": method, "tracking": par.tracking}, record_inputs)
        record.update(extra or {})
        write_parquet(track_table(seq, track, settings.protocol), path, stage="tracking", params={},
                      record=record)
        write_seconds(path, track.seconds, SECONDS_MEANING)

    if snakemake.rule == "tracking_odometry":
        write(out[0], "odometry", run_dead_reckoning(seq))
        return

    camera = read_camera(inp.camera)
    fitted = read_parquet(inp.fitted)
    fitted = fitted.filter(fitted.column("method").to_numpy(zero_copy_only=False) == "ours")
    rig = Rig(camera, camera_height(fitted), rec.offsets_deg)
    loc = par.localize
    members, points = read_parquet(inp.members), read_parquet(inp.points)
    if wc.database == "full":
        db = full_database(points, members, descriptors=loc["descriptors"], name="full")
    else:
        regions = read_parquet(inp.regions)
        db = (region_database(read_parquet(inp.landmarks), regions, points, members,
                              descriptors=loc["descriptors"], name=wc.database) if regions.num_rows
              else _empty_database(wc.database))
    images = rec.images.column("image").to_pylist()
    cams = np.asarray(rec.images.column("camera"))
    frames = read_query_features(inp.features, images, np.asarray(rec.offsets_deg)[cams],
                                 np.asarray(rec.images.column("frame")), len(rec.truth))
    frame_cams = [cams[np.asarray(rec.images.column("frame")) == f] for f in range(len(rec.truth))]
    data = match_frames(db, frames, frame_cams, len(rec.offsets_deg), float(loc["localizer"]["ratio"]))
    if par.floor_preset is not None:
        floor = preset_floor(par.floor_preset, par.tracking["floor"],
                             par.tracking["trajectories"][wc.dataset]["margin_m"])
    else:
        up = unique_poses(read_poses(inp.poses, par.snap))
        floor = dataset_floor(np.c_[up["x"], up["y"]], par.tracking["floor"])
    database = {"name": db.name, "landmarks": db.n_points, "descriptors": db.n_descriptors, "bytes": db.nbytes}
    tracks = run_trackers(seq, data, frames, db, camera, rig, floor, settings,
                          LocalizeParams(**loc["localizer"]), int(loc["seed"]), salt)
    for (name, camera_set), track in tracks.items():
        within = np.isfinite(track.estimate[:, 0])
        log.info("%s-%s-%s: %d frames, %.0f %% with an estimate, median %.3f s per frame", name,
                 camera_set, db.name, len(seq.frames), 100 * within.mean(), np.median(track.seconds))
        write(out[f"{name}_{camera_set}"], f"{name}-{camera_set}-{db.name}", track, {"database": database})


def _empty_database(name):
    """A setting without regions: no landmark to match (every tracker then runs on odometry)."""
    return LandmarkDatabase(name, np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 128), np.float32),
                            np.zeros(0, np.int64), Regions((), np.zeros(0, np.int64), (), (), ()))


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
