"""SC+LS against the thesis's six algorithms on whole simulated worlds, at equal hole rules.

Runs (δ, hole mode): complete cover (0, bounded), bounded holes at each ``--deltas``, and the
thesis's rule at ``--thesis-delta``. Per setting and run: mean regions, coverage of the k-coverable
poses and largest hole (connected uncovered patch) of every algorithm, SC+LS's regions over the
best of the six, and its median CPU seconds over B.2's (``time.process_time`` in this process, one
``decompose`` call each). Worlds ``--first-world`` on: 1000+ are held out (config.yaml, simulate).

    .venv/bin/python benchmarks/sc_ls.py --worlds 20 [--first-world 1000] [--deltas 3 9]
    .venv/bin/python benchmarks/sc_ls.py --worlds 60 --rows rows.jsonl   # resumable record
    .venv/bin/python benchmarks/sc_ls.py --rows rows.jsonl --summarise
"""

from __future__ import annotations

import argparse
import io
import json
import time
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.decomposition import coverage, decompose, largest_hole
from landmarkdb.simulator.runs import algorithm_rng, warm_up
from landmarkdb.simulator.summary import OURS, REFERENCE, THESIS_ALGORITHMS
from landmarkdb.simulator import generate_world, settings_from_config, world_rng

ROOT = Path(__file__).resolve().parents[1]


def _rows(args, sim: dict, runs: list, algorithms: list, out) -> None:
    """Measure every run and algorithm world by world (worlds outer, settings inner, so a partial
    file covers every setting equally) and append one JSON line per measurement to ``out``."""
    k, eps = sim["k"], sim["eps"]
    settings = settings_from_config(sim)
    for w in range(args.first_world, args.first_world + args.worlds):
        for name in args.settings or settings:
            p = settings[name]
            world, _ = generate_world(p, world_rng(sim["seed"], p.setting, w))
            for delta, holes in runs:
                for a in algorithms:
                    rng = algorithm_rng(sim["seed"], p.setting, w, sim["algorithms"].index(a))
                    start = time.process_time()
                    dec = decompose(world, a, k, eps, delta, rng=rng, phi=sim["phi"], holes=holes)
                    seconds = time.process_time() - start
                    out.write(json.dumps({
                        "setting": name, "world": w, "delta": delta, "holes": holes, "algorithm": a,
                        "regions": len(dec), "coverage": coverage(world, dec, k, eps),
                        "largest_hole": largest_hole(world, dec, k, eps), "seconds": seconds}) + "\n")
            out.flush()


def summarise(lines: list[dict], algorithms: list) -> None:
    """The table of the module docstring from measurement lines (complete worlds only)."""
    by: dict[tuple, list] = {}
    for r in lines:
        by.setdefault((r["setting"], r["delta"], r["holes"], r["algorithm"]), []).append(r)
    worlds = {}
    for r in lines:
        worlds.setdefault(r["setting"], set()).add(r["world"])
    print("cells: regions / coverage / largest hole (means over worlds)")
    print("| setting | worlds | holes | delta | " + " | ".join(algorithms)
          + f" | {OURS} / best | {OURS} / {REFERENCE} time |")
    print("|---" * (len(algorithms) + 6) + "|")
    runs = sorted({(r["setting"], r["holes"], r["delta"]) for r in lines},
                  key=lambda x: (list(worlds).index(x[0]), x[1] == "thesis", x[2]))
    for name, holes, delta in runs:
        # worlds measured for every algorithm of this run
        done = set.intersection(*[{r["world"] for r in by.get((name, delta, holes, a), [])}
                                  for a in algorithms])
        rs = {a: [r for r in by[name, delta, holes, a] if r["world"] in done] for a in algorithms}
        mean = {a: [np.mean([r[f] for r in rs[a]]) for f in ("regions", "coverage", "largest_hole")]
                for a in algorithms}
        median_s = {a: np.median([r["seconds"] for r in rs[a]]) for a in algorithms}
        best = min(THESIS_ALGORITHMS, key=lambda a: mean[a][0])
        cells = [f"{m[0]:.1f} / {m[1]:.3f} / {m[2]:.1f}" for m in mean.values()]
        print(f"| {name} | {len(done)} | {holes} | {delta} | " + " | ".join(cells)
              + f" | {mean[OURS][0] / mean[best][0]:.3f} ({best}) "
              f"| {median_s[OURS] / median_s[REFERENCE]:.2f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=10)
    ap.add_argument("--first-world", type=int, default=1000)
    ap.add_argument("--deltas", type=int, nargs="+", default=[3, 9])
    ap.add_argument("--thesis-delta", type=int, default=9)
    ap.add_argument("--settings", nargs="*", help="setting names (default: all)")
    ap.add_argument("--rows", type=Path, help="append the measurements to this JSON-lines file "
                    "and summarise it (with --summarise only: summarise it)")
    ap.add_argument("--summarise", action="store_true")
    args = ap.parse_args()
    sim = yaml.safe_load((ROOT / "config.yaml").read_text())["simulate"]
    algorithms = [*THESIS_ALGORITHMS, OURS]
    runs = [(0, "bounded"), *[(d, "bounded") for d in args.deltas], (args.thesis_delta, "thesis")]
    if not (args.summarise and args.rows):
        warm_up(algorithms, sim["k"], sim["eps"])
        with (open(args.rows, "a") if args.rows else io.StringIO()) as out:
            _rows(args, sim, runs, algorithms, out)
            if not args.rows:
                lines = [json.loads(x) for x in out.getvalue().splitlines()]
    if args.rows:
        lines = [json.loads(x) for x in args.rows.read_text().splitlines() if x.strip()]
    print(f"k = {sim['k']}, eps = {sim['eps']}")
    summarise(lines, algorithms)


if __name__ == "__main__":
    main()
