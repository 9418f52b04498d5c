"""Our pose fit against COLMAP's mappers on the same features and matches, timed one after another.

Reads a dataset that has been through the classes stage (data/<dataset>/classes.parquet,
features.parquet, poses.csv, camera.yaml, and gt/cameras.parquet for errors) and runs, in this
process and without anything else of ours in parallel:

1. ours: correspondences (class correspondences and descriptor matching of nominally
   overlapping images), pairwise motion (robust E + homography hypotheses) and the rotation +
   translation fit; then, with ``poses.refine.enabled``, its bundle adjustment (ours_refined);
2. COLMAP as the pipeline runs it: two-view verification of the same raw matches while writing
   one database per image-graph component, then the incremental and the global mapper on each
   component (each from its own copy), the components merged.

The target compares end-to-end times from identical raw matches: ours = pairs (including our
descriptor matching, which COLMAP is spared) + fit, COLMAP = verification + mapping; the parts
are printed too, and the load average before and after (the machine is shared). COLMAP's files go
to a temporary folder. Parameters are those of config.yaml's ``poses`` section.

    .venv/bin/python benchmarks/poses.py --dataset room
    .venv/bin/python benchmarks/poses.py --dataset room-tiny --threads 1
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.artifacts import read_parquet
from landmarkdb.poses.colmap import MAPPERS, map_component, merge_components, write_component_databases
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.poses.fit import FitParams, fit_dataset
from landmarkdb.poses.metrics import compare
from landmarkdb.poses.pairs import PairParams, compute_pairs
from landmarkdb.poses.refine import RefineParams, refine_dataset
from landmarkdb.poses.tables import keypoint_xy, poses_table, read_truth

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", default="room")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    cfg = config["poses"]
    data = ROOT / "data" / args.dataset
    poses = read_poses(data / "poses.csv", config["pose_graph"]["snap_spacing"])
    camera = read_camera(data / "camera.yaml")
    names = poses.column("image").to_pylist()
    features = read_parquet(data / "features.parquet",
                            ["image", "keypoint", "x", "y", "descriptor"])
    xy = keypoint_xy(features, names, "features.parquet")
    classes = read_parquet(data / "classes.parquet", ["image", "keypoint", "class"])
    truth = None
    if (data / "gt" / "cameras.parquet").exists():
        truth = read_truth(read_parquet(data / "gt" / "cameras.parquet"), names, "gt")
    p = cfg["pairs"]
    rows, times, model_of = {}, {}, {}

    load_before = os.getloadavg()
    pairs = compute_pairs(poses, camera, features, classes, PairParams(**p), args.threads)
    corr, est = pairs.corr, pairs.est
    times["ours_matching"], times["ours_pairs"] = pairs.matching_seconds, pairs.seconds
    hyp = est.hypotheses(corr)
    start = time.perf_counter()
    fit = fit_dataset(poses, camera, hyp, FitParams.from_config(cfg["rotation"], cfg["translation"],
                                                                cfg["seed"]))
    times["ours_fit"] = time.perf_counter() - start
    rows["ours"] = (fit.q_cam_from_world, fit.centres, fit.registered)
    if cfg["refine"]["enabled"]:
        inliers = [np.c_[corr.keypoint_a[s], corr.keypoint_b[s]][est.inlier[s]]
                   for s in (slice(corr.ptr[k], corr.ptr[k + 1]) for k in range(len(corr)))]
        ok = est.weight > 0
        start = time.perf_counter()
        refined = refine_dataset(
            poses, camera, fit.q_cam_from_world, fit.centres, fit.registered, xy, corr.a[ok], corr.b[ok],
            [m for m, keep in zip(inliers, ok) if keep],
            RefineParams(**{k: v for k, v in cfg["refine"].items() if k != "enabled"}))
        times["ours_refine"] = time.perf_counter() - start
        rows["ours_refined"] = (refined.q_cam_from_world, refined.centres, fit.registered)

    with tempfile.TemporaryDirectory() as tmp:  # the pipeline's jobs, one after another
        tmp = Path(tmp)
        (tmp / "images").mkdir()
        matches = [np.c_[corr.matches(k)] for k in range(len(corr))]
        start = time.perf_counter()
        components, summary = write_component_databases(
            tmp / "databases", camera, names, xy, corr.a, corr.b, matches,
            min_num_inliers=cfg["colmap"]["min_num_inliers"], max_error_px=cfg["colmap"]["max_error_px"],
            seed=cfg["seed"])
        times["colmap_database"] = time.perf_counter() - start
        times["colmap_verify"] = summary["verify_seconds"]
        for mapper in MAPPERS:
            parts = []
            for k, members in enumerate(components):
                part = [names[i] for i in members]
                (q, c, reg, model), mapped = map_component(
                    mapper, tmp / "databases" / f"{k}.db", tmp / "images", tmp / mapper / str(k), part, poses,
                    threads=args.threads, seed=cfg["seed"], options=cfg["colmap"][mapper])
                parts.append((poses_table(f"colmap_{mapper}", part, q, c, reg, model=model), mapped,
                              f"{mapper} component {k}"))
            q, c, reg, model, merged = merge_components(names, parts)
            times[f"colmap_{mapper}_map"] = merged["map_seconds"]
            rows[f"colmap_{mapper}"], model_of[f"colmap_{mapper}"] = (q, c, reg), model

    total = {"ours": times["ours_pairs"] + times["ours_fit"],
             "ours_refined": times["ours_pairs"] + times["ours_fit"] + times.get("ours_refine", 0),
             "colmap_incremental": times["colmap_verify"] + times["colmap_incremental_map"],
             "colmap_global": times["colmap_verify"] + times["colmap_global_map"]}
    print(f"{args.dataset}: {len(names)} images, {len(corr)} candidate pairs "
          f"({np.median(np.diff(corr.ptr)):.0f} matches median), {len(est.pair)} motion "
          f"hypotheses, threads={args.threads}; load average before "
          f"{load_before[0]:.1f}, after {os.getloadavg()[0]:.1f}")
    print(f"{'method':<20}{'registered':>11}{'rot med °':>11}{'rot max °':>11}{'pos med m':>11}"
          f"{'seconds':>10}")
    report = {"dataset": args.dataset, "images": len(names), "pairs": len(corr),
              "times": times, "methods": {}}
    for method, (q, c, reg) in rows.items():
        m = (compare(q, c, reg, *truth, model=model_of.get(method)) if truth is not None
             else {"registered": int(reg.sum()), "rot_err_deg_median": None,
                   "rot_err_deg_max": None, "pos_err_m_median": None})
        m["seconds"] = total[method]
        report["methods"][method] = m
        fmt = lambda x, f: "n/a" if x is None else format(x, f)  # noqa: E731
        print(f"{method:<20}{m['registered']:>11}{fmt(m['rot_err_deg_median'], '.3f'):>11}"
              f"{fmt(m['rot_err_deg_max'], '.3f'):>11}{fmt(m['pos_err_m_median'], '.4f'):>11}"
              f"{m['seconds']:>10.1f}")
    print("parts (s): " + ", ".join(f"{k} {v:.1f}" for k, v in times.items()))
    speedup = total["colmap_incremental"] / total["ours"]
    print(f"speed-up of ours over COLMAP incremental (end to end from the same matches): "
          f"{speedup:.1f}x; mapping alone vs our fit alone: "
          f"{times['colmap_incremental_map'] / times['ours_fit']:.1f}x")
    report["speedup_vs_colmap_incremental"] = speedup
    json.dump(report, sys.stderr, indent=1, default=float)
    sys.stderr.write("\n")


if __name__ == "__main__":
    main()
