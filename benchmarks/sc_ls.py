"""SC+LS against B.2 on whole simulated worlds, including a comparison at equal coverage.

At delta > 0 the hole rule trades regions for coverage, and the algorithms stop at different
coverages, so region counts alone flatter whoever leaves more holes. Besides regions, coverage and
seconds at ``--delta`` and at 0, this prints the regions SC+LS needs to reach B.2's coverage:
SC+LS's complete cover (delta 0) taken region by region in greedy order of most newly eps-covered
k-coverable poses, counted until B.2's coverage at ``--delta`` is reached (and the same for B.2's
own complete cover, as a reference).

    .venv/bin/python benchmarks/sc_ls.py --worlds 10 [--delta 9]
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


def regions_to_reach(world, dec, k: int, eps: int, target: float) -> int:
    """Regions of ``dec`` needed, in greedy max-coverage order, to eps-cover ``target`` of V_k."""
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
    warm_up(["B.2", "SC+LS"], k, eps)
    print(f"| setting | B.2 regions@{args.delta} | SC+LS regions@{args.delta} | B.2 cov | SC+LS cov | "
          "SC+LS regions at B.2's cov | B.2 (own delta-0 cover) at B.2's cov | B.2 regions@0 | "
          "SC+LS regions@0 | B.2 s | SC+LS s |")
    print("|---" * 11 + "|")
    for name, p in settings_from_config(sim).items():
        rows = []
        for w in range(args.worlds):
            world, _ = generate_world(p, world_rng(sim["seed"], p.setting, w))
            out = {}
            for i, a in enumerate(("B.2", "SC+LS")):
                for d in (args.delta, 0):
                    start = time.perf_counter()
                    dec = decompose(world, a, k, eps, d, rng=algorithm_rng(sim["seed"], p.setting, w, i))
                    out[a, d] = (dec, time.perf_counter() - start)
            cov_b2 = coverage(world, out["B.2", args.delta][0], k, eps)
            rows.append([len(out["B.2", args.delta][0]), len(out["SC+LS", args.delta][0]), cov_b2,
                         coverage(world, out["SC+LS", args.delta][0], k, eps),
                         regions_to_reach(world, out["SC+LS", 0][0], k, eps, cov_b2),
                         regions_to_reach(world, out["B.2", 0][0], k, eps, cov_b2),
                         len(out["B.2", 0][0]), len(out["SC+LS", 0][0]),
                         out["B.2", args.delta][1], out["SC+LS", args.delta][1]])
        r = np.array(rows, dtype=float)
        mean = r.mean(axis=0)
        print(f"| {name} | {mean[0]:.1f} | {mean[1]:.1f} | {mean[2]:.3f} | {mean[3]:.3f} | {mean[4]:.1f} | "
              f"{mean[5]:.1f} | {mean[6]:.1f} | {mean[7]:.1f} | {np.median(r[:, 8]):.3f} | "
              f"{np.median(r[:, 9]):.3f} |", flush=True)


if __name__ == "__main__":
    main()
