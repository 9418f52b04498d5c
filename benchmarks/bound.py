"""Is "10 % below the best of the six" achievable? Lower bounds on the optimum of whole worlds.

``solve_exact`` on a whole simulated world: the candidate family (every non-dominated component
of a k-feature intersection) is complete, so HiGHS's dual bound L (the LP relaxation at least,
tightened by branch and bound within ``--time-limit``) is a lower bound on the minimum number of
regions, and "optimal" means the whole world's optimum is proven. At δ > 0 the bound comes from
the lazy hole cuts added so far (a relaxation of the bounded-holes problem, so still a lower
bound). The target is impossible on a world where 0.9 x (best of the six) < L. Printed per world:
poses, candidates, seconds of the candidate search and of the MILP, status, optimum (if found),
L, the best of the six, SC+LS; then per setting and δ the means and the worlds where the target
is impossible. The candidate search must finish within ``--node-limit`` nodes (Type 2 features,
seen from large areas, need far more than Type 1: status "candidate limit", no bound).

    .venv/bin/python benchmarks/bound.py --worlds 10 [--first-world 1000] [--deltas 0 3 9]
        [--settings rect-type1 irregular-type1] [--time-limit 60] [--node-limit 5000000]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.decomposition import decompose
from landmarkdb.decomposition.exact import solve_exact
from landmarkdb.simulator.summary import OURS, THESIS_ALGORITHMS
from landmarkdb.simulator.runs import algorithm_rng, warm_up
from landmarkdb.simulator import generate_world, settings_from_config, world_rng

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=10)
    ap.add_argument("--first-world", type=int, default=1000)
    ap.add_argument("--deltas", type=int, nargs="+", default=[0])
    ap.add_argument("--settings", nargs="*", help="setting names (default: all)")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--node-limit", type=int, default=5_000_000)
    args = ap.parse_args()
    sim = yaml.safe_load((ROOT / "config.yaml").read_text())["simulate"]
    k, eps, algorithms = sim["k"], sim["eps"], [*THESIS_ALGORITHMS, OURS]
    settings = settings_from_config(sim)
    warm_up(algorithms, k, eps)
    print(f"k = {k}, eps = {eps}, bounded holes; worlds {args.first_world}-"
          f"{args.first_world + args.worlds - 1}")
    print("| setting | world | delta | poses | candidates | search s | MILP s | status | optimum "
          "| bound L | best of six | 0.9 x best < L | " + OURS + " |")
    print("|---" * 13 + "|")
    summary = []
    for name in args.settings or settings:
        p = settings[name]
        per_delta: dict[int, list] = {d: [] for d in args.deltas}
        for w in range(args.first_world, args.first_world + args.worlds):
            world, _ = generate_world(p, world_rng(sim["seed"], p.setting, w))
            for delta in args.deltas:
                counts = {a: len(decompose(world, a, k, eps, delta, phi=sim["phi"],
                                           rng=algorithm_rng(sim["seed"], p.setting, w,
                                                             sim["algorithms"].index(a))))
                          for a in algorithms}
                best = min(THESIS_ALGORITHMS, key=lambda a: counts[a])
                res = solve_exact(world, k, eps, time_limit=args.time_limit,
                                  node_limit=args.node_limit, delta=delta)
                bound = res.bound
                impossible = bound is not None and 0.9 * counts[best] < bound
                per_delta[delta].append((counts[best], counts[OURS], bound, res.regions,
                                         impossible))
                print(f"| {name} | {w} | {delta} | {world.n_poses} | {res.candidates} "
                      f"| {res.candidate_seconds:.1f} | {res.milp_seconds:.1f} | {res.status} "
                      f"| {res.regions if res.regions is not None else '-'} "
                      f"| {'-' if bound is None else f'{bound:.1f}'} | {best} {counts[best]} "
                      f"| {'yes' if impossible else 'no'} | {counts[OURS]} |", flush=True)
        for delta, rs in per_delta.items():
            bounds = [r[2] for r in rs if r[2] is not None]
            opts = [r[3] for r in rs if r[3] is not None]
            summary.append(
                f"| {name} | {delta} | {np.mean([r[0] for r in rs]):.1f} "
                f"| {np.mean([r[1] for r in rs]):.1f} "
                f"| {np.mean(bounds) if bounds else float('nan'):.1f} ({len(bounds)}) "
                f"| {np.mean(opts) if opts else float('nan'):.1f} ({len(opts)}) "
                f"| {sum(r[4] for r in rs)} / {len(rs)} |")
    print("\n| setting | delta | best of six (mean) | " + OURS + " (mean) | bound L (mean, worlds) "
          "| MILP solution (mean, worlds) | worlds where 0.9 x best < L |")
    print("|---" * 7 + "|")
    print("\n".join(summary))


if __name__ == "__main__":
    main()
