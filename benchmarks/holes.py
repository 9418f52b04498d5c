"""Bounded holes: which start is better for ``bound_holes`` (decomposition/holes.py)?

Per algorithm, on tuning worlds (default 900-903 of each setting; reporting uses 1000+), two ways
to reach "every connected uncovered patch <= delta poses": start from the thesis's rule at delta
("rule", the library's choice) or from a complete cover ("complete"); both then go through
``bound_holes`` (repair, prune) and redundancy elimination as in ``decompose``. Prints mean
regions per (setting, delta, algorithm) as rule / complete.

    .venv/bin/python benchmarks/holes.py [--worlds 4] [--first-world 900] [--deltas 3 9]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.decomposition import (ALGORITHMS, SolverParams, bound_holes, eliminate_redundant,
                                      expand, largest_hole, shrink_visibility)
from landmarkdb.simulator.runs import algorithm_rng, warm_up
from landmarkdb.simulator import generate_world, settings_from_config, world_rng

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=4)
    ap.add_argument("--first-world", type=int, default=900)
    ap.add_argument("--deltas", type=int, nargs="+", default=[3, 9])
    args = ap.parse_args()
    sim = yaml.safe_load((ROOT / "config.yaml").read_text())["simulate"]
    k, eps, algorithms = sim["k"], sim["eps"], sim["algorithms"]
    solver = SolverParams(phi=sim["phi"])
    warm_up(algorithms, k, eps)
    print("| setting | delta | " + " | ".join(algorithms) + " |")
    print("|---" * (len(algorithms) + 2) + "|")
    for name, p in settings_from_config(sim).items():
        counts: dict[tuple, list[int]] = {}
        for w in range(args.first_world, args.first_world + args.worlds):
            world, _ = generate_world(p, world_rng(sim["seed"], p.setting, w))
            reduced = shrink_visibility(world, eps)
            for delta in args.deltas:
                for i, a in enumerate(algorithms):
                    for start, run_delta in (("rule", delta), ("complete", 0)):
                        rng = algorithm_rng(sim["seed"], p.setting, w, i)
                        dec = eliminate_redundant(ALGORITHMS[a](reduced, k, run_delta, rng, solver),
                                                  world.n_poses)
                        dec = expand(world, bound_holes(reduced, dec, k, delta, rng), eps)
                        assert largest_hole(world, dec, k, eps) <= delta
                        counts.setdefault((delta, a, start), []).append(len(dec))
        for delta in args.deltas:
            cells = [f"{np.mean(counts[delta, a, 'rule']):.1f} / "
                     f"{np.mean(counts[delta, a, 'complete']):.1f}" for a in algorithms]
            print(f"| {name} | {delta} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
