"""Run trackers on one recorded trajectory of a finished dataset run, without the workflow.

For tuning and diagnosis: the tracking library on the stage's own Parquet inputs (points,
members, regions, the trajectory's features), the same sequence (kidnapping) and seeds as rule
tracking_database, and config overrides on the command line. Matching is done once per database
and cached under ``--cache`` (it does not depend on the tracker settings).

    .venv/bin/python benchmarks/tracking_tune.py data/room walk-c --databases SC+LS_k4_e0_views \\
        --trackers mcl --cameras forward --set mcl.kidnap_prior=0.2
"""

from __future__ import annotations

import argparse
import copy
import pickle
import time
from pathlib import Path

import cv2
import numpy as np
import yaml
from threadpoolctl import threadpool_limits

from landmarkdb.artifacts import read_parquet
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.localize import LocalizeParams
from landmarkdb.localize.tables import camera_height, read_query_features
from landmarkdb.tracking.databases import region_setting, tracking_database
from landmarkdb.tracking.geometry import Rig
from landmarkdb.tracking.protocol import FrameScores, errors, summarize
from landmarkdb.tracking.recording import read_recording
from landmarkdb.tracking.run import TRACKER_NAMES, match_frames, recorded_sequence, run_trackers
from landmarkdb.tracking.settings import TrackingSettings, trajectory_floor

CONFIG = yaml.safe_load((Path(__file__).resolve().parents[1] / "config.yaml").read_text())


def _override(cfg: dict, assignment: str) -> None:
    key, value = assignment.split("=", 1)
    *path, last = key.split(".")
    node = cfg
    for p in path:
        node = node[p]
    node[last] = yaml.safe_load(value)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("root", type=Path, help="dataset folder, e.g. data/room")
    ap.add_argument("trajectory")
    ap.add_argument("--databases", nargs="+", default=CONFIG["tracking"]["databases"])
    ap.add_argument("--trackers", nargs="+", default=list(TRACKER_NAMES))
    ap.add_argument("--cameras", nargs="+", default=["rig", "forward"])
    ap.add_argument("--set", nargs="*", default=[], help="tracking config overrides key.sub=value")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/tracking_tune"))
    ap.add_argument("--frames", action="store_true", help="print per-frame errors of each run")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    cfg = copy.deepcopy(CONFIG["tracking"])
    for a in args.set:
        _override(cfg, a)
    settings = TrackingSettings.from_config(cfg)
    loc = CONFIG["localize"]
    root, name = args.root, args.trajectory
    rec = read_recording(root / "trajectories" / name)
    points, members = read_parquet(root / "points.parquet"), read_parquet(root / "localization/members.parquet")
    poses = read_poses(root / "poses.csv", None)
    images = rec.images.column("image").to_pylist()
    cams = np.asarray(rec.images.column("camera"))
    frame_of_image = np.asarray(rec.images.column("frame"))
    frames = read_query_features(root / "tracking/features" / f"{name}.parquet", images,
                                 np.asarray(rec.offsets_deg)[cams], frame_of_image, len(rec.truth))
    frame_cams = [cams[frame_of_image == f] for f in range(len(rec.truth))]
    camera = read_camera(root / "trajectories" / name / "camera.yaml")
    height = camera_height(read_parquet(root / "poses/ours.parquet"))
    preset = CONFIG["render"]["presets"].get(root.name)
    floor = trajectory_floor(preset, {**cfg, "trajectories": {root.name: cfg["trajectories"].get(root.name)}},
                             root.name, poses)
    rig = Rig(camera, height, rec.offsets_deg)
    localizer = LocalizeParams(**loc["localizer"])
    seq, salt = recorded_sequence(rec, settings, name)
    args.cache.mkdir(parents=True, exist_ok=True)
    for dbname in args.databases:
        setting = region_setting(dbname)
        db = tracking_database(dbname, points, members, loc["descriptors"], poses,
                               read_parquet(root / f"regions/{setting}.parquet") if setting else None,
                               int(loc["seed"]), int(loc["ilp_node_limit"]))
        cache = args.cache / f"{root.name}_{name}_{dbname}.pkl"
        if cache.exists():
            data = pickle.loads(cache.read_bytes())
        else:
            with threadpool_limits(1):
                data = match_frames(db, frames, frame_cams, len(rec.offsets_deg), localizer.ratio)
            cache.write_bytes(pickle.dumps(data))
        start = time.process_time()
        with threadpool_limits(1):
            tracks = run_trackers(seq, data, frames, db, camera, rig, floor, settings, localizer, int(loc["seed"]),
                                  salt, trackers=args.trackers, camera_sets=args.cameras)
        print(f"# {dbname}: {db.n_points} landmarks, {time.process_time() - start:.1f} CPU s")
        for (tracker, camera_set), track in tracks.items():
            pos, yaw = errors(track.estimate, seq.truth)
            s = summarize([FrameScores(pos, yaw, track.seconds, track.matches, seq.kidnapped_at, track.searched)],
                          settings.protocol)
            print(f"{tracker:12s} {camera_set:8s} within {100 * s['within_share']:5.1f} %  converge "
                  f"{s['frames_to_converge'][0]}  recover {s['frames_to_recover'][0]}  median "
                  f"{s['position_error_median_m'] or float('nan'):.3f} m "
                  f"{s['heading_error_median_deg'] or float('nan'):.2f} deg  matches "
                  f"{s['matches_per_frame_median']:.0f}  CPU median {1000 * s['seconds_per_frame_median']:.1f} ms, "
                  f"mean {1000 * s['seconds_per_frame_mean']:.1f} ms")
            if args.frames:
                for t in range(len(pos)):
                    print(f"  {t:4d} {pos[t]:7.3f} {yaw[t]:7.2f} {track.matches[t]:4d} {track.used[t]:4d}")


if __name__ == "__main__":
    main()
