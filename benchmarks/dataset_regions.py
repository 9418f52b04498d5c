"""Every algorithm on an image dataset's filtered visibility, beside the exact optimum.

For each (k, eps) of config.yaml's ``regions`` section: regions / coverage of the k-coverable
poses / largest hole (a connected patch of uncovered k-coverable poses) of every algorithm at
delta 0 (complete cover), with bounded holes at ``--deltas`` and with the thesis's rule at the same
deltas. Then, on ``--windows`` square windows of ``--window`` x ``--window`` grid cells (the
simulator's ``window``: centred on a seeded random pose), the exact optimum at delta 0
(``solve_exact`` on the original instance; "optimal" when proven within ``--time-limit``) beside
every algorithm at delta 0. Every decomposition is verified with ``check_decomposition``.

    .venv/bin/python benchmarks/dataset_regions.py --dataset data/room [--deltas 3 9]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.artifacts import read_parquet
from landmarkdb.classes.tables import VISIBILITY_SCHEMA
from landmarkdb.dataset import configured_position_graph, pose_rows, read_poses, unique_poses
from landmarkdb.decomposition import (ALGORITHMS, check_decomposition, coverage, decompose,
                                      largest_hole)
from landmarkdb.decomposition.exact import solve_exact
from landmarkdb.regions import dataset_world
from landmarkdb.simulator.runs import window

ROOT = Path(__file__).resolve().parents[1]


def load(dataset: Path, pose_graph: dict):
    """The dataset's filtered visibility as the regions stage builds its world."""
    poses = unique_poses(read_poses(str(dataset / "poses.csv"), pose_graph["snap_spacing"]))
    source = str(dataset / "visibility_filtered.parquet")
    vis = read_parquet(source, ["pose", "class"], VISIBILITY_SCHEMA)
    index = pose_rows(poses["pose"], vis.column("pose"), source)
    world, _ = dataset_world(poses, index, np.asarray(vis.column("class")), pose_graph["connectivity"],
                             configured_position_graph(dataset / "poses.csv", pose_graph))
    return world, np.c_[poses["grid_i"], poses["grid_j"]]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", type=Path, default=ROOT / "data" / "room")
    ap.add_argument("--deltas", type=int, nargs="+", default=[3, 9])
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--window", type=int, default=12)
    ap.add_argument("--windows", type=int, default=2)
    args = ap.parse_args()
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    reg, graph = config["regions"], config["pose_graph"]
    world, grid_ij = load(args.dataset, graph)
    print(f"{args.dataset}: {world.n_poses} poses, {world.n_features} classes; cells: regions / "
          "coverage / largest hole")
    runs = [(0, "bounded"), *[(d, "bounded") for d in args.deltas],
            *[(d, "thesis") for d in args.deltas]]
    names = list(ALGORITHMS)
    print("| k | eps | holes | delta | " + " | ".join(names) + " |")
    print("|---" * (4 + len(names)) + "|")
    for k in reg["k"]:
        for eps in reg["eps"]:
            for delta, holes in runs:
                print(f"| {k} | {eps} | {holes} | {delta} | "
                      + " | ".join(_cell(world, n, k, eps, delta, holes, reg) for n in names) + " |",
                      flush=True)
    print(f"\nWindows of {args.window} x {args.window} cells, delta 0: optimum (status, poses) "
          "and every algorithm's regions / coverage / largest hole")
    print("| k | eps | window | poses | optimum | " + " | ".join(names) + " |")
    print("|---" * (5 + len(names)) + "|")
    for k in reg["k"]:
        for eps in reg["eps"]:
            for i in range(args.windows):
                sub = window(world, grid_ij, args.window, np.random.default_rng([reg["seed"], i]))
                res = solve_exact(sub, k, eps, time_limit=args.time_limit)
                print(f"| {k} | {eps} | {i} | {sub.n_poses} | {res.regions} ({res.status}) | "
                      + " | ".join(_cell(sub, n, k, eps, 0, "bounded", reg) for n in names) + " |",
                      flush=True)


def _cell(world, name: str, k: int, eps: int, delta: int, holes: str, reg: dict) -> str:
    dec = decompose(world, name, k, eps, delta, np.random.default_rng(reg["seed"]), reg["phi"], holes)
    problems = check_decomposition(world, dec, k, eps, delta, holes)
    if problems:
        raise RuntimeError(f"{name} k={k} eps={eps} delta={delta} {holes}: {problems[:2]}")
    return f"{len(dec)} / {coverage(world, dec, k, eps):.3f} / {largest_hole(world, dec, k, eps)}"

if __name__ == "__main__":
    main()
