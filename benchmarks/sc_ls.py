"""SC+LS against B.2 on whole simulated worlds, at the hole threshold --delta and at 0.

Per setting and delta: mean regions, mean coverage of the k-coverable poses, median CPU seconds of
one ``decompose`` call (``time.process_time``, steadier than wall time on a shared machine), and the
ratios SC+LS / B.2 of mean regions and of median seconds. At delta > 0 the hole rule trades regions
for coverage, so the last column compares at equal coverage: the regions B.2 needs to reach
SC+LS's coverage, taking B.2's regions in greedy order of most newly eps-covered k-coverable poses
(mean over worlds; on a world where B.2 covers less than SC+LS, all of B.2's regions count, which
flatters B.2).

    .venv/bin/python benchmarks/sc_ls.py --worlds 50 [--delta 9]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.decomposition import coverage, decompose, k_coverable, shrink_regions
from landmarkdb.sim_runs import algorithm_rng, warm_up
from landmarkdb.simulator import generate_world, settings_from_config, world_rng

ROOT = Path(__file__).resolve().parents[1]
ALGORITHMS = ("B.2", "SC+LS")


def regions_to_reach(world, dec, k: int, eps: int, target: float) -> int:
    """Regions of ``dec`` needed, in greedy max-coverage order, to eps-cover ``target`` of V_k
    (all of them if they cover less)."""
    need = k_coverable(world, k, eps)
    inner = [set(r[need[r]].tolist()) for r in shrink_regions(world, dec.regions, eps)]
    goal, covered, used = target * need.sum(), set(), 0
    while len(covered) < goal - 1e-9 and inner:
        best = max(range(len(inner)), key=lambda i: len(inner[i] - covered))
        covered |= inner.pop(best)
        used += 1
    return used


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=10)
    ap.add_argument("--delta", type=int, default=9)
    args = ap.parse_args()
    sim = yaml.safe_load((ROOT / "config.yaml").read_text())["simulate"]
    k, eps = sim["k"], sim["eps"]
    warm_up(list(ALGORITHMS), k, eps)
    print(f"{args.worlds} worlds per setting, k = {k}, eps = {eps}")
    print("| setting | delta | B.2 regions | SC+LS regions | ratio | B.2 coverage | SC+LS coverage "
          "| B.2 s | SC+LS s | time ratio | B.2 regions at SC+LS's coverage |")
    print("|---" * 11 + "|")
    for name, p in settings_from_config(sim).items():
        rows: dict[int, list] = {args.delta: [], 0: []}
        for w in range(args.worlds):
            world, _ = generate_world(p, world_rng(sim["seed"], p.setting, w))
            for d in rows:
                row = []
                decs = []
                for i, a in enumerate(ALGORITHMS):
                    start = time.process_time()
                    dec = decompose(world, a, k, eps, d, rng=algorithm_rng(sim["seed"], p.setting, w, i))
                    seconds = time.process_time() - start
                    decs.append(dec)
                    row += [len(dec), coverage(world, dec, k, eps), seconds]
                rows[d].append(row + [regions_to_reach(world, decs[0], k, eps, row[4]) if d else 0])
        for d, r in rows.items():
            r = np.array(r, dtype=float)
            mean, median = r.mean(axis=0), np.median(r, axis=0)
            reach = f"{mean[6]:.1f}" if d else "-"
            print(f"| {name} | {d} | {mean[0]:.1f} | {mean[3]:.1f} | {mean[3] / mean[0]:.3f} "
                  f"| {mean[1]:.3f} | {mean[4]:.3f} | {median[2]:.3f} | {median[5]:.3f} "
                  f"| {median[5] / median[2]:.2f} | {reach} |", flush=True)


if __name__ == "__main__":
    main()
