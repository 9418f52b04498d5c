"""How far the exact optimum (decomposition/exact.py) scales: square windows of simulated worlds.

The optimum is solved on the original instance (eps-covered sets of valid regions), not the
eps-reduced one.

For each window side and setting, windows centred on a random pose of worlds ``--first-world``
on (as in the ``simulate`` target; 1000+ are held out) are solved at k = 4, eps = 1 and each of
``--deltas`` (0: complete cover; δ > 0: bounded holes, every hole ≤ δ poses, by lazy hole cuts)
with a MILP time limit; printed per window: poses, candidates, seconds of the candidate search and
of the MILP, status and optimum, and every algorithm's regions on the same window (bounded holes at
the same δ); then per setting and δ the mean optimum and each algorithm's mean ratio to it on the
proven windows (MILP status "optimal", or an algorithm's count equal to the MILP's lower bound).

    .venv/bin/python benchmarks/exact.py --sides 16 24 32 --worlds 4 [--time-limit 60]
    .venv/bin/python benchmarks/exact.py --sides 20 --worlds 8 --first-world 1000 --deltas 0 3 9
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.decomposition import check_decomposition, decompose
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
    ap.add_argument("--first-world", type=int, default=0)
    ap.add_argument("--deltas", type=int, nargs="+", default=[0])
    args = ap.parse_args()
    sim = yaml.safe_load((ROOT / "config.yaml").read_text())["simulate"]
    settings = settings_from_config(sim)
    algorithms = sim["algorithms"]
    warm_up(algorithms, sim["k"], sim["eps"])
    print("| side | setting | world | delta | poses | candidates | search s | MILP s | status "
          "| optimum | bound | " + " | ".join(algorithms) + " |")
    print("|---" * (11 + len(algorithms)) + "|")
    ratios: dict[tuple, list] = {}
    for side in args.sides:
        for name in args.settings or settings:
            p = settings[name]
            for w in range(args.first_world, args.first_world + args.worlds):
                world, geo = generate_world(p, world_rng(sim["seed"], p.setting, w))
                rng = np.random.default_rng([sim["seed"], p.setting, w, 0])  # as sim_runs.optimum_rows
                sub = window(world, geo.grid_ij, side, rng)
                for delta in args.deltas:
                    res = solve_exact(sub, sim["k"], sim["eps"], time_limit=args.time_limit,
                                      delta=delta)
                    counts = [len(decompose(sub, a, sim["k"], sim["eps"], delta, phi=sim["phi"],
                                            rng=algorithm_rng(sim["seed"], p.setting, w, i)))
                              for i, a in enumerate(algorithms)]
                    if res.decomposition is not None and check_decomposition(
                            sub, res.decomposition, sim["k"], sim["eps"], delta):
                        raise RuntimeError(f"invalid MILP decomposition: {name} world {w}")
                    optimum = res.regions if res.status == "optimal" else None
                    if optimum is None and res.bound is not None and \
                            min(counts) <= np.ceil(res.bound - 1e-6):
                        optimum = min(counts)  # an algorithm meets the lower bound: proven too
                    if optimum is not None:
                        ratios.setdefault((side, name, delta), []).append(
                            [optimum, *[c / max(optimum, 1) for c in counts]])
                    print(f"| {side} | {name} | {w} | {delta} | {sub.n_poses} | {res.candidates} "
                          f"| {res.candidate_seconds:.1f} | {res.milp_seconds:.1f} | {res.status} "
                          f"| {res.regions} | {res.bound if res.bound is None else round(res.bound, 1)} | "
                          + " | ".join(map(str, counts)) + " |", flush=True)
    print("\nproven windows: mean optimum, then each algorithm's mean ratio regions / optimum")
    print("| side | setting | delta | windows | optimum | " + " | ".join(algorithms) + " |")
    print("|---" * (5 + len(algorithms)) + "|")
    for (side, name, delta), rs in ratios.items():
        m = np.mean(rs, axis=0)
        print(f"| {side} | {name} | {delta} | {len(rs)} | {m[0]:.1f} | "
              + " | ".join(f"{x:.3f}" for x in m[1:]) + " |")


if __name__ == "__main__":
    main()
