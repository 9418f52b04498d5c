"""How far the exact optimum (decomposition/exact.py) scales: square windows of simulated worlds.

The optimum is solved on the original instance (eps-covered sets of valid regions), not the
eps-reduced one.

For each window side and setting, windows centred on a random pose of the first ``--worlds``
worlds (as in the ``simulate`` target) are solved at k = 4, eps = 1, delta = 0 with a MILP time
limit; printed per window: poses, candidates, seconds of the candidate search and of the MILP,
status and optimum, and every algorithm's regions on the same window.

    .venv/bin/python benchmarks/exact.py --sides 16 24 32 --worlds 4 [--time-limit 60]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.decomposition import decompose
from landmarkdb.decomposition.exact import solve_exact
from landmarkdb.simulator.runs import algorithm_rng, warm_up, window
from landmarkdb.simulator import generate_world, settings_from_config, world_rng

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sides", type=int, nargs="+", default=[16, 24, 32])
    ap.add_argument("--worlds", type=int, default=4)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--settings", nargs="*", help="setting names (default: all)")
    args = ap.parse_args()
    sim = yaml.safe_load((ROOT / "config.yaml").read_text())["simulate"]
    settings = settings_from_config(sim)
    algorithms = sim["algorithms"]
    warm_up(algorithms, sim["k"], sim["eps"])
    print("| side | setting | world | poses | candidates | search s | MILP s | status | optimum | "
          + " | ".join(algorithms) + " |")
    print("|---" * (9 + len(algorithms)) + "|")
    for side in args.sides:
        for name in args.settings or settings:
            p = settings[name]
            for w in range(args.worlds):
                world, geo = generate_world(p, world_rng(sim["seed"], p.setting, w))
                rng = np.random.default_rng([sim["seed"], p.setting, w, 0])  # as sim_runs.optimum_rows
                sub = window(world, geo.grid_ij, side, rng)
                res = solve_exact(sub, sim["k"], sim["eps"], time_limit=args.time_limit)
                counts = [len(decompose(sub, a, sim["k"], sim["eps"], 0,
                                        rng=algorithm_rng(sim["seed"], p.setting, w, i)))
                          for i, a in enumerate(algorithms)]
                print(f"| {side} | {name} | {w} | {sub.n_poses} | {res.candidates} "
                      f"| {res.candidate_seconds:.1f} | {res.milp_seconds:.1f} | {res.status} "
                      f"| {res.regions} | " + " | ".join(map(str, counts)) + " |", flush=True)


if __name__ == "__main__":
    main()
