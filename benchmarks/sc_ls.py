"""SC+LS against the thesis's six algorithms on whole simulated worlds, at equal hole rules.

Runs (δ, hole mode): complete cover (0, bounded), bounded holes at each ``--deltas``, and the
thesis's rule at ``--thesis-delta``. Per setting and run: mean regions, coverage of the k-coverable
poses and largest hole (connected uncovered patch) of every algorithm, SC+LS's regions over the
best of the six, and its median CPU seconds over B.2's (``time.process_time`` in this process, one
``decompose`` call each). Worlds ``--first-world`` on: 1000+ are held out (config.yaml, simulate).

    .venv/bin/python benchmarks/sc_ls.py --worlds 20 [--first-world 1000] [--deltas 3 9]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.decomposition import coverage, decompose, largest_hole
from landmarkdb.simulator.runs import algorithm_rng, warm_up
from landmarkdb.simulator.summary import OURS, REFERENCE, THESIS_ALGORITHMS
from landmarkdb.simulator import generate_world, settings_from_config, world_rng

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=10)
    ap.add_argument("--first-world", type=int, default=1000)
    ap.add_argument("--deltas", type=int, nargs="+", default=[3, 9])
    ap.add_argument("--thesis-delta", type=int, default=9)
    args = ap.parse_args()
    sim = yaml.safe_load((ROOT / "config.yaml").read_text())["simulate"]
    k, eps, algorithms = sim["k"], sim["eps"], [*THESIS_ALGORITHMS, OURS]
    runs = [(0, "bounded"), *[(d, "bounded") for d in args.deltas], (args.thesis_delta, "thesis")]
    warm_up(algorithms, k, eps)
    worlds = range(args.first_world, args.first_world + args.worlds)
    print(f"worlds {worlds.start}-{worlds.stop - 1} per setting, k = {k}, eps = {eps}; cells: "
          "regions / coverage / largest hole (means)")
    print("| setting | holes | delta | " + " | ".join(algorithms)
          + f" | {OURS} / best | {OURS} / {REFERENCE} time |")
    print("|---" * (len(algorithms) + 5) + "|")
    for name, p in settings_from_config(sim).items():
        stats = {(run, a): [] for run in runs for a in algorithms}
        for w in worlds:
            world, _ = generate_world(p, world_rng(sim["seed"], p.setting, w))
            for delta, holes in runs:
                for i, a in enumerate(algorithms):
                    rng = algorithm_rng(sim["seed"], p.setting, w, sim["algorithms"].index(a))
                    start = time.process_time()
                    dec = decompose(world, a, k, eps, delta, rng=rng, phi=sim["phi"], holes=holes)
                    seconds = time.process_time() - start
                    stats[(delta, holes), a].append((len(dec), coverage(world, dec, k, eps),
                                                     largest_hole(world, dec, k, eps), seconds))
        for run in runs:
            mean = {a: np.mean(stats[run, a], axis=0) for a in algorithms}
            median_s = {a: np.median([x[3] for x in stats[run, a]]) for a in algorithms}
            best = min(THESIS_ALGORITHMS, key=lambda a: mean[a][0])
            cells = [f"{m[0]:.1f} / {m[1]:.3f} / {m[2]:.1f}" for m in mean.values()]
            print(f"| {name} | {run[1]} | {run[0]} | " + " | ".join(cells)
                  + f" | {mean[OURS][0] / mean[best][0]:.3f} ({best}) "
                  f"| {median_s[OURS] / median_s[REFERENCE]:.2f} |", flush=True)


if __name__ == "__main__":
    main()
