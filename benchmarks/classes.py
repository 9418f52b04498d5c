"""How the time of the classes stage grows with the number of poses, at fixed eps.

Synthetic SIFT-like data on an nx x ny 4-connected grid: scene features with random uint8
descriptors of norm ~512, each seen from the poses within a random radius of a random centre,
with per-view noise; every pose also gets unmatched clutter, so each holds ``--per-pose``
features. Matching runs single-threaded (one match job's share of work); the gather step
(components and exclusions) is timed separately. Each grid size runs in a fresh subprocess with
OPENBLAS_NUM_THREADS=1 so its timing is its own.

    .venv/bin/python benchmarks/classes.py                       # 50..1200 poses, 1000 features/pose
    .venv/bin/python benchmarks/classes.py --per-pose 2000 --eps 5 --sizes 10x5 25x12
    .venv/bin/python benchmarks/classes.py --case 25x12          # one size, one JSON line
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time


def synthetic(nx: int, ny: int, per_pose: int, seed: int = 0):
    """(descriptors (N, 128) uint8, feature_pose (N,), adjacency) of a synthetic grid dataset."""
    import numpy as np

    from landmarkdb.pose_graph import grid_adjacency

    rng = np.random.default_rng(seed)
    n_poses = nx * ny
    gi, gj = np.divmod(np.arange(n_poses), ny)
    n_scene = max(1, n_poses * per_pose // 40)  # a scene feature is seen from ~20 poses on average
    centre = rng.integers(0, n_poses, n_scene)
    radius = rng.uniform(1.0, 3.5, n_scene)
    base = rng.gamma(0.6, 1.0, (n_scene, 128))
    base *= 512 / np.linalg.norm(base, axis=1, keepdims=True)
    rows, poses = [], []
    for f in range(n_scene):
        d2 = (gi - gi[centre[f]]) ** 2 + (gj - gj[centre[f]]) ** 2
        seen = np.flatnonzero(d2 <= radius[f] ** 2)
        rows.append(np.repeat(f, len(seen)))
        poses.append(seen)
    scene_id, pose = np.concatenate(rows), np.concatenate(poses)
    keep = np.zeros(len(pose), bool)
    for p in range(n_poses):  # at most per_pose * 0.6 matched features per pose, rest clutter
        idx = np.flatnonzero(pose == p)
        keep[rng.permutation(idx)[: int(per_pose * 0.6)]] = True
    scene_id, pose = scene_id[keep], pose[keep]
    desc = base[scene_id] + rng.normal(0, 10, (len(scene_id), 128))  # match distance ~110
    n_clutter = np.maximum(per_pose - np.bincount(pose, minlength=n_poses), 0)
    clutter = rng.gamma(0.6, 1.0, (int(n_clutter.sum()), 128))
    clutter *= 512 / np.linalg.norm(clutter, axis=1, keepdims=True)
    desc = np.clip(np.r_[desc, clutter], 0, 255).round().astype(np.uint8)
    pose = np.r_[pose, np.repeat(np.arange(n_poses), n_clutter)]
    return desc, pose, grid_adjacency(gi, gj)


def case(size: str, per_pose: int, eps: int, tau: float) -> dict:
    import numpy as np

    from landmarkdb.classes import equivalence as eq
    from landmarkdb.pose_graph import pairs_within

    nx, ny = (int(v) for v in size.split("x"))
    desc, pose, adj = synthetic(nx, ny, per_pose)
    n_poses = nx * ny
    pairs = pairs_within(adj, eps)
    eq.match_class_pairs(desc, pose, n_poses, pairs[:1], tau)  # compile the numba kernel
    t0 = time.perf_counter()
    matches = eq.match_class_pairs(desc, pose, n_poses, pairs, tau)
    t1 = time.perf_counter()
    classes = eq.equivalence_classes(pose, matches)
    t2 = time.perf_counter()
    return {"grid": size, "poses": n_poses, "features": int(len(desc)), "pose_pairs": int(len(pairs)),
            "match_s": round(t1 - t0, 2), "ms_per_pair": round(1000 * (t1 - t0) / max(1, len(pairs)), 2),
            "gather_s": round(t2 - t1, 3), "mutual": int(len(matches.mutual)),
            "classes": classes.n_classes,
            "classes_multi": int(np.count_nonzero(np.bincount(classes.class_id[classes.class_id >= 0]) > 1))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", nargs="+", default=["10x5", "10x10", "20x10", "25x12", "30x20", "40x30"])
    ap.add_argument("--per-pose", type=int, default=1000, help="features per pose (all its images)")
    ap.add_argument("--eps", type=int, default=5)
    ap.add_argument("--tau", type=float, default=250.0)
    ap.add_argument("--case", help="run one grid size (NXxNY) in this process and print JSON")
    args = ap.parse_args()
    if args.case:
        print(json.dumps(case(args.case, args.per_pose, args.eps, args.tau)))
        return
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    print(f"eps={args.eps}, tau={args.tau}, {args.per_pose} features per pose, one thread")
    head = ("grid", "poses", "features", "pose_pairs", "match_s", "ms_per_pair", "gather_s", "classes_multi")
    print(" ".join(f"{h:>12}" for h in head))
    for size in args.sizes:
        out = subprocess.run([sys.executable, __file__, "--case", size, "--per-pose", str(args.per_pose),
                              "--eps", str(args.eps), "--tau", str(args.tau)],
                             capture_output=True, text=True, env=env, check=True)
        row = json.loads(out.stdout.strip().splitlines()[-1])
        print(" ".join(f"{row[h]!s:>12}" for h in head), flush=True)


if __name__ == "__main__":
    main()
