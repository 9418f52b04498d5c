"""Speed and memory of the region-decomposition algorithms on generated sparse worlds.

A world is an s x s grid (4-connected) with m features whose visibility areas are random discs
(centres uniform on the grid, radii uniform in [0.6, 1.4] x r0, r0 set for a target number of
features visible per pose). Each case runs in a fresh subprocess so that its peak RSS
(``resource.getrusage``; numba allocations are invisible to tracemalloc) is its own. Wall and CPU
time (``time.process_time``) are both printed: on a shared machine the CPU time is the steadier.

    .venv/bin/python benchmarks/decomposition.py                 # every case below
    .venv/bin/python benchmarks/decomposition.py --cases small   # the quick ones only
    .venv/bin/python benchmarks/decomposition.py --case 1000000 B.2 4 0 0
    .venv/bin/python benchmarks/decomposition.py --simulator 20    # thesis-like simulator worlds

Cases: every algorithm at 10^4 poses; B.2 at 10^4, 10^5, 10^6 poses (~200 visible features per
pose, n/10 features); and a simulator-sized world (3600 poses, 3000 features, ~100 per pose) at
the thesis's parameters (k = 4, eps = 1, delta = 9), timed as the median of repeated runs.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

from landmarkdb.decomposition import ALGORITHMS, coverage, decompose
from landmarkdb.decomposition._kernels import transpose
from landmarkdb.decomposition.incidence import pattern_csr
from landmarkdb.pose_graph import grid_adjacency
from landmarkdb.world import World


@njit(cache=True)
def _disc_columns(side, cx, cy, radius):
    """Feature -> poses CSC of disc areas; pose id = i * side + j, rows sorted."""
    m = len(cx)
    ptr = np.zeros(m + 1, dtype=np.int64)
    for f in range(m):
        r2 = radius[f] * radius[f]
        count = 0
        for i in range(max(0, int(np.ceil(cx[f] - radius[f]))),
                       min(side, int(cx[f] + radius[f]) + 1)):
            h = np.sqrt(max(0.0, r2 - (i - cx[f]) ** 2))
            lo = max(0, int(np.ceil(cy[f] - h)))
            hi = min(side - 1, int(np.floor(cy[f] + h)))
            if hi >= lo:
                count += hi - lo + 1
        ptr[f + 1] = ptr[f] + count
    idx = np.empty(ptr[m], dtype=np.int32)
    for f in range(m):
        r2 = radius[f] * radius[f]
        pos = ptr[f]
        for i in range(max(0, int(np.ceil(cx[f] - radius[f]))),
                       min(side, int(cx[f] + radius[f]) + 1)):
            h = np.sqrt(max(0.0, r2 - (i - cx[f]) ** 2))
            lo = max(0, int(np.ceil(cy[f] - h)))
            hi = min(side - 1, int(np.floor(cy[f] + h)))
            for j in range(lo, hi + 1):
                idx[pos] = i * side + j
                pos += 1
    return ptr, idx


def disc_world(n_poses: int, n_features: int, per_pose: float, seed: int) -> World:
    """A grid world of about ``n_poses`` poses with disc visibility areas (see module docstring)."""
    rng = np.random.default_rng(seed)
    side = int(round(np.sqrt(n_poses)))
    area = side * side * per_pose / n_features
    r0 = np.sqrt(area / (np.pi * (1.4**3 - 0.6**3) / (3 * 0.8)))
    cx, cy = rng.uniform(0, side, n_features), rng.uniform(0, side, n_features)
    radius = r0 * rng.uniform(0.6, 1.4, n_features)
    c_ptr, c_idx = _disc_columns(side, cx, cy, radius)
    v_ptr, v_idx = transpose(c_ptr, c_idx, side * side)
    del c_ptr, c_idx
    vis = pattern_csr(v_ptr, v_idx, (side * side, n_features))
    gi, gj = np.divmod(np.arange(side * side), side)
    return World(grid_adjacency(gi, gj, 4), vis)


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run_case(n_poses: int, algorithm: str, k: int, eps: int, delta: int, repeats: int,
             per_pose: float, n_features: int) -> dict:
    """Build the world, warm the compiled kernels up on a tiny world, then time ``repeats`` runs."""
    decompose(disc_world(100, 50, 10, seed=0), algorithm, k, eps, delta)
    t = time.perf_counter()
    world = disc_world(n_poses, n_features, per_pose, seed=1)
    build_s = time.perf_counter() - t
    world_mb = _peak_mb()
    seconds, cpu = [], []
    for rep in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        dec = decompose(world, algorithm, k, eps, delta, rng=rep)
        seconds.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return {
        "poses": world.n_poses, "features": world.n_features, "algorithm": algorithm, "k": k,
        "eps": eps, "delta": delta, "visible_per_pose": world.visibility.nnz / world.n_poses,
        "build_s": build_s, "median_s": float(np.median(seconds)), "min_s": min(seconds),
        "median_cpu_s": float(np.median(cpu)),
        "runs": len(seconds), "regions": len(dec), "coverage": coverage(world, dec, k, eps),
        "peak_rss_world_mb": world_mb, "peak_rss_mb": _peak_mb(),
    }


CASES = {
    # (n_poses, algorithm, k, eps, delta, repeats, per_pose, n_features)
    "small": [(10_000, a, 4, 0, 0, 3, 200, 1_000) for a in ALGORITHMS]
    + [(10_000, a, 4, 1, 9, 3, 200, 1_000) for a in ALGORITHMS]
    + [(3_600, "B.2", 4, 1, 9, 21, 100, 3_000), (3_600, "B.2", 4, 0, 0, 21, 100, 3_000)],
    "large": [(100_000, "B.2", 4, 0, 0, 2, 200, 10_000), (100_000, "B.2", 4, 1, 9, 2, 200, 10_000),
              (1_000_000, "B.2", 4, 0, 0, 1, 200, 100_000),
              (1_000_000, "B.2", 4, 1, 9, 1, 200, 100_000)],
}


def run_simulator(n_worlds: int) -> None:
    """Per-world CPU times of every algorithm on simulator worlds (config.yaml's parameters)."""
    import yaml

    from landmarkdb.simulator import generate_world, world_rng
    from landmarkdb.simulator.settings import settings_from_config

    sim = yaml.safe_load(open(Path(__file__).resolve().parents[1] / "config.yaml"))["simulate"]
    k, eps, delta = sim["k"], sim["eps"], sim["delta"]
    print(f"simulator worlds, k={k} eps={eps} delta={delta}: median (max) ms per world, CPU time")
    for name, params in settings_from_config(sim).items():
        worlds = [generate_world(params, world_rng(sim["seed"], params.setting, w))[0]
                  for w in range(n_worlds)]
        poses = np.median([w.n_poses for w in worlds])
        per_pose = np.median([w.visibility.nnz / w.n_poses for w in worlds])
        cells = []
        for algo in ALGORITHMS:
            decompose(worlds[0], algo, k, eps, delta)  # warm-up
            cpu = []
            for w in worlds:
                c = time.process_time()
                decompose(w, algo, k, eps, delta, rng=0, phi=sim["phi"])
                cpu.append(time.process_time() - c)
            cells.append(f"{algo} {1000 * np.median(cpu):.0f} ({1000 * max(cpu):.0f})")
        print(f"  {name}: {len(worlds)} worlds, {poses:.0f} poses, {per_pose:.0f} visible/pose: "
              + ", ".join(cells), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", choices=[*CASES, "all"], default="all")
    parser.add_argument("--case", nargs=5, metavar=("POSES", "ALGO", "K", "EPS", "DELTA"),
                        help="run one case in this process and print it as JSON")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--per-pose", type=float, default=200)
    parser.add_argument("--features", type=int, default=0, help="default: poses / 10")
    parser.add_argument("--simulator", type=int, metavar="WORLDS", default=0,
                        help="time every algorithm on WORLDS simulator worlds per setting instead")
    args = parser.parse_args()
    if args.simulator:
        run_simulator(args.simulator)
        return
    if args.case:
        n, algo, k, eps, delta = args.case
        n = int(n)
        out = run_case(n, algo, int(k), int(eps), int(delta), args.repeats, args.per_pose,
                       args.features or n // 10)
        print(json.dumps(out))
        return
    names = list(CASES) if args.cases == "all" else [args.cases]
    print(f"{'poses':>8} {'feat':>7} {'vis/pose':>8} {'algo':>4} {'k':>2} {'eps':>3} {'delta':>5} "
          f"{'build s':>8} {'median s':>9} {'cpu s':>8} {'runs':>4} {'regions':>7} {'cover':>6} "
          f"{'RSS world MB':>12} {'RSS peak MB':>11}")
    for name in names:
        for n, algo, k, eps, delta, reps, per_pose, m in CASES[name]:
            cmd = [sys.executable, __file__, "--case", str(n), algo, str(k), str(eps), str(delta),
                   "--repeats", str(reps), "--per-pose", str(per_pose), "--features", str(m)]
            res = subprocess.run(cmd, capture_output=True, text=True)
            if res.returncode:
                print(f"{n:>8} {algo:>4} k={k} eps={eps} delta={delta}: FAILED")
                print(res.stderr[-2000:])
                continue
            r = json.loads(res.stdout.strip().splitlines()[-1])
            print(f"{r['poses']:>8} {r['features']:>7} {r['visible_per_pose']:>8.1f} {algo:>4} "
                  f"{k:>2} {eps:>3} {delta:>5} {r['build_s']:>8.2f} {r['median_s']:>9.4f} "
                  f"{r['median_cpu_s']:>8.4f} {r['runs']:>4} {r['regions']:>7} "
                  f"{r['coverage']:>6.3f} {r['peak_rss_world_mb']:>12.0f} "
                  f"{r['peak_rss_mb']:>11.0f}", flush=True)


if __name__ == "__main__":
    main()
