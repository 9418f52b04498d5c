"""Choosing tau: classes kept and their ground-truth quality for a range of thresholds.

Matches a rendered dataset once at the largest tau (nearest neighbours do not depend on tau, so
every smaller tau is a filter of those matches), then builds the classes and scores them against
the ground truth for each tau. Also prints, for the mutual nearest-neighbour matches, the share
that join two keypoints of one scene feature per distance bin.

    .venv/bin/python benchmarks/classes_tau.py data/room [--eps 5] [--taus 150 200 250 300 350]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.classes import truth as ct
from landmarkdb.classes import equivalence as eq
from landmarkdb.artifacts import read_parquet
from landmarkdb.render.capture import camera_pose
from landmarkdb.classes.tables import descriptor_matrix, feature_poses, pose_graph
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.pose_graph import graph_distances, pairs_within
from landmarkdb.render.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dataset", type=Path, help="data/<dataset> folder of a rendered preset")
    ap.add_argument("--eps", type=int, default=5)
    ap.add_argument("--taus", type=float, nargs="+", default=[150, 200, 225, 250, 275, 300, 350])
    ap.add_argument("--connectivity", type=int, default=4)
    args = ap.parse_args()
    d = args.dataset
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    tol = ct.Tolerances.from_config(cfg["classes"]["truth"])

    poses = read_poses(d / "poses.csv")
    pose_ids, adj = pose_graph(poses, args.connectivity)
    feats = read_parquet(d / "features.parquet", columns=["image", "x", "y", "size", "angle", "descriptor"])
    image = feats.column("image").to_numpy(zero_copy_only=False)
    fp = feature_poses(image, poses, "features")
    desc = descriptor_matrix(feats, "features")
    cams = read_parquet(d / "gt" / "cameras.parquet")
    cam_poses = {n: camera_pose(cams, r) for r, n in enumerate(cams.column("image").to_pylist())}
    truth = ct.keypoint_truth(load_scene(d / "gt" / "scene.json"), read_camera(d / "camera.yaml"), image,
                              np.c_[feats.column("x"), feats.column("y")], np.asarray(feats.column("size")),
                              cam_poses)
    angle = np.asarray(feats.column("angle"))
    same = ct.true_pairs(truth, angle, fp, graph_distances(adj, limit=args.eps), args.eps, tol)

    t0 = time.perf_counter()
    pairs = pairs_within(adj, args.eps)
    matches = eq.match_class_pairs(desc, fp, len(pose_ids), pairs, max(args.taus))
    print(f"{len(desc)} features, {len(pose_ids)} poses, {len(pairs)} pose pairs; matched at "
          f"tau={max(args.taus)} in {time.perf_counter() - t0:.1f} s")

    d_mutual = np.sqrt(matches.mutual_sqdist)
    right = ct.same_feature(truth, angle, matches.mutual[:, 0], matches.mutual[:, 1], tol)
    rep = truth.repeated[matches.mutual[:, 0]] | truth.repeated[matches.mutual[:, 1]]
    print("\nmutual nearest neighbours by descriptor distance: count, share one scene feature "
          "(all / off repeated textures)")
    edges = np.arange(0, max(args.taus) + 25, 25)
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (d_mutual > lo) & (d_mutual <= hi)
        if m.any():
            print(f"  ({lo:3.0f}, {hi:3.0f}]  {m.sum():8d}  {right[m].mean():.3f}  "
                  f"{right[m & ~rep].mean() if (m & ~rep).any() else float('nan'):.3f}")

    cols = ("tau", "kept>=2", "kept>=16", "excl_asym", "excl_pose", "excl_both", "purity", "pur>=16",
            "wrong", "precision", "recall", "rep_kept")
    print("\n" + " ".join(f"{c:>9}" for c in cols))
    for tau in sorted(args.taus):
        c = eq.equivalence_classes(fp, matches.within(tau))
        s = eq.classes_summary(c, fp, len(pose_ids))
        r = ct.evaluate(truth, angle, fp, c.class_id, same, tol)
        ex = s["classes_excluded"]
        row = (tau, s["classes_retained_min2_poses"], s["classes_retained_min16_poses"],
               *ex.values(),
               r["purity"], r["purity_min16_poses"], r["wrong_image_features"], r["pairwise_precision"],
               r["pairwise_recall"], r["repeated_texture_keypoints_retained"])
        print(" ".join(f"{v:9.4f}" if isinstance(v, float) else f"{v!s:>9}" for v in row), flush=True)


if __name__ == "__main__":
    main()
