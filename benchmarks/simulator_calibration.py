"""Calibration of the simulator's settings against thesis Table 8.4 (features visible per pose).

Generates ``--worlds`` worlds of each setting in config.yaml's ``simulate`` section (the same seeds
the pipeline uses) and prints, per setting, the mean and spread of features visible per pose next
to the target, plus world size, pose count and build time. With ``--fit`` it also prints the
``features.per_metre`` that would hit the target: the expected count per pose is proportional to
the density, so one rescaling step suffices up to sampling noise.

    .venv/bin/python benchmarks/simulator_calibration.py --worlds 50 [--fit] [--seed N]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.simulator import generate_world, settings_from_config, world_rng

ROOT = Path(__file__).resolve().parents[1]


def measure(params, seed: int, worlds: int) -> dict[str, np.ndarray]:
    """Per-world statistics of ``worlds`` worlds of one setting."""
    rows = []
    for w in range(worlds):
        start = time.perf_counter()
        world, geo = generate_world(params, world_rng(seed, params.setting, w))
        seconds = time.perf_counter() - start
        per_pose = np.diff(world.visibility.indptr)
        rows.append((per_pose.mean(), world.n_poses, world.n_features, geo.free_area_m2, geo.diameter_m,
                     len(geo.obstacles), geo.obstacles_requested, geo.dropped_poses,
                     np.mean(per_pose < 4), seconds))
    names = ("fpp", "poses", "features", "area", "diameter", "obstacles", "requested", "dropped",
             "below_k", "seconds")
    return dict(zip(names, np.array(rows).T))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=ROOT / "config.yaml")
    ap.add_argument("--worlds", type=int, default=50)
    ap.add_argument("--seed", type=int, help="override simulate.seed (an out-of-sample check)")
    ap.add_argument("--fit", action="store_true", help="print the density that would hit the target")
    args = ap.parse_args()
    sim = yaml.safe_load(args.config.read_text())["simulate"]
    settings = settings_from_config(sim)
    seed = sim["seed"] if args.seed is None else args.seed
    generate_world(next(iter(settings.values())), np.random.default_rng(0))  # compile numba kernels
    print(f"{args.worlds} worlds per setting, seed {seed}\n")
    print("| setting | per_metre | features/pose (target) | sd over worlds | min-max | poses | free area m2 "
          "| diameter m | obstacles placed/asked | dropped poses | poses < 4 features | s/world (max) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, p in settings.items():
        m = measure(p, seed, args.worlds)
        fit = f" -> fit {p.features.per_metre * p.target_features_per_pose / m['fpp'].mean():.3f}" if args.fit else ""
        print(f"| {p.setting} {name} | {p.features.per_metre:g}{fit} | {m['fpp'].mean():.1f} ({p.target_features_per_pose:g}) "
              f"| {m['fpp'].std(ddof=1):.1f} | {m['fpp'].min():.0f}-{m['fpp'].max():.0f} | {m['poses'].mean():.0f} "
              f"| {m['area'].mean():.0f} | {m['diameter'].mean():.1f} | {m['obstacles'].sum():.0f}/{m['requested'].sum():.0f} "
              f"| {m['dropped'].mean():.1f} | {100 * m['below_k'].mean():.1f} % "
              f"| {np.median(m['seconds']):.2f} ({m['seconds'].max():.2f}) |", flush=True)


if __name__ == "__main__":
    main()
