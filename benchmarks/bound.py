"""How far from optimal are the decompositions of whole worlds? Proven lower bounds per world.

For each world and δ (bounded holes): B.2, SC+LS without and with the improvement phase
(config.yaml ``decomposition.improve``: price and branch, ``decomposition/colgen.py``), and the
column-generation lower bound L (``colgen``, computed by the improvement phase itself, seeded with SC+LS's
decomposition): a proven lower bound on the minimum number of regions of the whole
world, whatever the size of the candidate family. Its own gap: ``lp`` is Σy / U of the best
round, ``master`` the last restricted LP's optimum (the LP relaxation over the rows used lies in
[lp, master]; equal when ``converged``). CPU seconds by ``time.process_time``. One line per world
(a resumable record with ``--out``), then per setting and δ the means and ratios to L.

    nice -n 10 .venv/bin/python benchmarks/bound.py --worlds 10 [--first-world 1000]
        [--deltas 0 3] [--settings rect-type1 ...] [--out record.jsonl]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np
import yaml

from landmarkdb.decomposition import check_decomposition, decompose, hole_components, k_coverable
from landmarkdb.decomposition.colgen import ColgenParams
from landmarkdb.decomposition.colgen import improve as colgen_improve
from landmarkdb.world import Decomposition
from landmarkdb.simulator import generate_world, settings_from_config, world_rng
from landmarkdb.simulator.runs import _stats, algorithm_rng, warm_up

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("B.2", "SC+LS", "SC+LS+PB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=10)
    ap.add_argument("--first-world", type=int, default=1000)
    ap.add_argument("--deltas", type=int, nargs="+", default=[0, 3])
    ap.add_argument("--settings", nargs="*", help="setting names (default: all)")
    ap.add_argument("--out", type=Path, help="JSON lines record; worlds already in it are skipped")
    args = ap.parse_args()
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    sim = config["simulate"]
    improve = ColgenParams.from_config(config["decomposition"]["improve"])
    k, eps = sim["k"], sim["eps"]
    settings = settings_from_config(sim)
    warm_up(["B.2", "SC+LS"], k, eps)
    done = []
    if args.out and args.out.exists():
        done = [json.loads(line) for line in args.out.read_text().splitlines() if line.strip()]
    have = {(r["setting"], r["world"], r["delta"]) for r in done}
    records = list(done)
    for name in args.settings or settings:
        p = settings[name]
        for w in range(args.first_world, args.first_world + args.worlds):
            if all((name, w, d) in have for d in args.deltas):
                continue
            world, _ = generate_world(p, world_rng(sim["seed"], p.setting, w))
            need = k_coverable(world, k, eps)
            for delta in args.deltas:
                if (name, w, delta) in have:
                    continue
                rec = {"setting": name, "world": w, "delta": delta, "poses": world.n_poses}
                decs = {}
                for algorithm in ("B.2", "SC+LS"):
                    rng = algorithm_rng(sim["seed"], p.setting, w, sim["algorithms"].index(algorithm))
                    start = time.process_time()
                    decs[algorithm] = decompose(world, algorithm, k, eps, delta, rng=rng,
                                                phi=sim["phi"])
                    rec[algorithm] = {"seconds": time.process_time() - start}
                # decompose(..., improve=improve) runs exactly this on SC+LS's result; called
                # directly, it also returns the bound it computed on the way
                start = time.process_time()
                better, b = colgen_improve(world, k, eps, delta, decs["SC+LS"], improve)
                rec["SC+LS+PB"] = {"seconds": rec["SC+LS"]["seconds"] + time.process_time() - start}
                decs["SC+LS+PB"] = Decomposition(better.regions, better.features,
                                                 hole_components(world, better.regions, k, eps), [])
                for name_, dec in decs.items():
                    problems = check_decomposition(world, dec, k, eps, delta)
                    if problems:
                        raise RuntimeError(f"{name_} invalid: {problems}")
                    stats = _stats(world, need, dec, eps)
                    rec[name_].update({"regions": stats["regions"], "coverage": stats["coverage"],
                                       "largest_hole": stats["largest_hole"]})
                rec["bound"] = dataclasses.asdict(b)
                records.append(rec)
                print(json.dumps(rec), flush=True)
                if args.out:
                    with args.out.open("a") as fh:
                        fh.write(json.dumps(rec) + "\n")
    summary(records)


def summary(records: list[dict]) -> None:
    names = NAMES
    print("\n| setting | delta | worlds | " + " | ".join(
        f"{n} regions / ratio to L / coverage / largest hole / CPU s" for n in names)
        + " | L (mean) | L's gap: mean master / L | converged |")
    print("|---" * (6 + len(names)) + "|")
    keys = sorted({(r["setting"], r["delta"]) for r in records})
    for setting, delta in keys:
        rs = [r for r in records if r["setting"] == setting and r["delta"] == delta]
        bounds = np.array([r["bound"]["bound"] for r in rs], dtype=float)
        cells = []
        for n in names:
            regions = np.array([r[n]["regions"] for r in rs], dtype=float)
            cells.append(f"{regions.mean():.1f} / {regions.sum() / bounds.sum():.3f} / "
                         f"{np.mean([r[n]['coverage'] for r in rs]):.3f} / "
                         f"{max(r[n]['largest_hole'] for r in rs)} / "
                         f"{np.median([r[n]['seconds'] for r in rs]):.1f}")
        gap = np.mean([r["bound"]["master"] / max(r["bound"]["bound"], 1) for r in rs])
        print(f"| {setting} | {delta} | {len(rs)} | " + " | ".join(cells)
              + f" | {bounds.mean():.1f} | {gap:.3f} | {sum(r['bound']['converged'] for r in rs)}"
              f" / {len(rs)} |")


if __name__ == "__main__":
    main()
