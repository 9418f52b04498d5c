"""Scale benchmark: how each stage grows from `room` (1,200 images) to `room-large`
(the room at 4x the thesis's area: 48 x 24 poses x 4 headings = 4,608 images), and what the whole
run would take on 2 cores, on 32 workers and for a 10,000-pose building.

    python benchmarks/scale.py run room-large            # the affordable stages, nice -n 10, 2 cores
    python benchmarks/scale.py report room-large --reference data/room

`run` makes render, features, classes (with the truth scoring), the pose pairs, our pose fit, the
filter and the decompositions of four settings (regions of SC+LS and B.2 at k 4 and 8, eps 1),
through Snakemake with the overlay benchmarks/results/scale/overlay.yaml; COLMAP, the refinement,
the landmark databases, localize and tracking are not run (hours on 2 shared cores). `report` reads
the benchmark files of both datasets and prints, per rule, CPU seconds on room and on the large
room, the growth exponent (CPU ~ size^e, against images and against pose pairs compared by the
classes stage) and peak memory; rules measured on room only are extrapolated with the exponents of
ASSUMED below, and the script says which. It then predicts the wall time of the whole default
workflow on room-large (Snakemake's job DAG for it, every job's time measured or extrapolated,
list scheduling of landmarkdb.report.schedule) and ranks the rules' largest single jobs at a
10,000-pose building (40,000 images). Another scaled dataset (e.g. a preset of 2x the area) given
after the first is fitted together with it (least squares on log-log).
"""

from __future__ import annotations

import argparse
import copy
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml
from landmarkdb.dataset import read_poses, unique_poses
from landmarkdb.report.inputs import Benchmark, read_benchmark_records
from landmarkdb.report.jobgraph import JobGraph, snakemake_job_graph
from landmarkdb.report.schedule import critical_path, job_dag, predicted_wall
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "scale"
SETTINGS = {"algorithms": ["B.2", "SC+LS"], "k": [4, 8], "eps": [1]}  # the decompositions run
BUILDING_POSES = 10_000

# Growth exponents (CPU ~ images^e) of the rules not measured on the large room, with the reason.
ASSUMED = {
    "render_dataset": (1.0, "ray-casts every pixel of every image: linear"),
    "features_chunk": (1.0, "SIFT per image: linear"),
    "features_gather": (1.0, "concatenates the chunks: linear"),
    "classes_match": (1.1, "kNN matching of every pose pair <= eps hops: linear in pose pairs"),
    "classes_gather": (1.0, "union-find over the matches: linear in pose pairs"),
    "classes_truth": (1.0, "ray-casts every keypoint: linear"),
    "poses_pairs": (1.1, "relative motion of the image pairs of neighbouring poses: linear in pairs"),
    "poses_ours": (1.0, "sparse least squares over the pose graph: about linear"),
    "filter_visibility": (1.0, "per class over its poses: linear"),
    "decompose": (1.0, "no model: assumed linear"),
    "poses_colmap_database": (1.0, "writes every keypoint and match once: linear"),
    "poses_colmap_map": (2.0, ("incremental SfM: each registered image triggers bundle adjustments "
                               "over a model that grows with the images (quadratic; GLOMAP's global "
                               "positioning is cheaper, 2 is the bound for both)")),
    "poses_refine": (1.5, "bundle adjustment: sparse Cholesky over poses and points, superlinear"),
    "poses_gather": (1.0, "one pass over every method's poses"),
    "landmarks": (1.0, "reads features.parquet and the classes once per setting: linear"),
    "points": (1.0, "one triangulation per retained class: linear"),
    "points_truth": (1.0, "ray-casts every member keypoint: linear"),
    "localize_full": (1.0, "matches the fixed query set against a database that grows with the images"),
    "localize_setting": (1.0, "as localize_full, for the region databases and baselines"),
    "render_queries": (0.0, "a fixed query set (localize.queries.counts: 300 + 300, as room's)"),
    "query_features": (0.0, "SIFT of the fixed query set"),
    "render_trajectory": (0.0, "fixed trajectories (3 x 300 frames, as room's)"),
    "trajectory_features": (0.0, "SIFT of the fixed trajectories"),
    "tracking_database": (1.0, "the fixed frames matched against a growing database"),
}


def overlay(path: Path) -> Path:
    """The config overlay of `run`: the four decomposition settings."""
    cfg = {"regions": dict(SETTINGS)}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return path


def settings() -> list[str]:
    return [f"{a}_k{k}_e{e}" for a in SETTINGS["algorithms"] for k in SETTINGS["k"] for e in SETTINGS["eps"]]


def run(dataset: str, cores: int) -> None:
    """The affordable stages of ``dataset`` through Snakemake (nice -n 10)."""
    d = f"data/{dataset}"
    targets = [f"{d}/poses/ours.parquet", f"{d}/visibility_filtered.parquet", f"{d}/metrics/classes_truth.json"]
    targets += [f"{d}/regions/{s}.parquet" for s in settings()]
    cmd = ["nice", "-n", "10", str(Path(sys.executable).with_name("snakemake")), *targets, "--cores", str(cores),
           "--configfile", str(overlay(OUT / "overlay.yaml")), "--config", f"dataset={dataset}"]
    print(" ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True)


def sizes(data: Path, eps: int, presets: dict) -> dict[str, float]:
    """Images, poses and pose pairs at most ``eps`` grid hops apart (the classes stage's pairs), from
    poses.csv or, for a preset not rendered yet, from its grid."""
    preset = presets.get(data.name)
    if (data / "poses.csv").is_file() or preset is None:
        poses = read_poses(data / "poses.csv")
        u = unique_poses(poses)
        images, grid = poses.num_rows, np.c_[u["grid_i"], u["grid_j"]].astype(float)
    else:
        nx, ny = preset["grid"]["shape"]
        grid = np.argwhere(np.ones((nx, ny), bool)).astype(float)
        images = len(grid) * len(preset["headings_deg"])
    pairs = len(cKDTree(grid).query_pairs(eps + 0.5, p=1))
    return {"images": float(images), "poses": float(len(grid)), "pose pairs": float(pairs)}


def exponent(x: list[float], y: list[float]) -> float | None:
    """e of y ~ x^e, least squares on logs (None without two positive sizes and times)."""
    pts = [(math.log(a), math.log(b)) for a, b in zip(x, y) if a > 0 and b and b > 0]
    if len(pts) < 2:
        return None
    lx, ly = np.array(pts).T
    return float(np.polyfit(lx, ly, 1)[0])


def rule_of(graph: JobGraph) -> dict[str, str]:
    return {j.id: j.rule for j in graph.jobs if j.benchmarked}


def per_rule(records: dict[str, Benchmark], rules: dict[str, str], jobs: set[str]) -> dict[str, dict]:
    """CPU seconds (sum) and peak memory (max) per rule over the given job ids."""
    out: dict[str, dict] = {}
    for job in sorted(jobs):
        r = records[job]
        e = out.setdefault(rules[job], {"jobs": 0, "cpu": 0.0, "wall": 0.0, "rss": 0.0})
        e["jobs"] += 1
        e["cpu"] += r.cpu_s or 0.0
        e["wall"] += r.wall_s
        e["rss"] = max(e["rss"], r.max_rss_mb or 0.0)
    return out


def growth_class(e_img: float | None, pairs_per_image: float) -> str:
    """In words: which size a rule's CPU follows (pairs_per_image: pose pairs' own exponent in images)."""
    if e_img is None:
        return "not measured"
    if e_img < 0.6:
        return "sublinear (fixed part)"
    if e_img <= 1.15:
        return "linear in images" if abs(e_img - 1) <= abs(e_img - pairs_per_image) else "linear in pose pairs"
    if e_img <= pairs_per_image + 0.15:
        return "linear in pose pairs"
    return f"worse (images^{e_img:.2f})"


def fmt(v: float | None, digits: int = 1) -> str:
    return "-" if v is None else f"{v:,.{digits}f}"


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def report(scaled: list[str], reference: Path, reference_benchmarks: Path | None) -> str:
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    eps = int(cfg["classes"]["eps"])
    ref_name = reference.name
    ref_bench = read_benchmark_records(reference_benchmarks or reference / "benchmarks")
    names = [ref_name, *scaled]
    presets = cfg["render"]["presets"]
    size = {ref_name: sizes(reference, eps, presets)} | {d: sizes(ROOT / "data" / d, eps, presets) for d in scaled}
    bench = {ref_name: ref_bench} | {d: read_benchmark_records(ROOT / "data" / d / "benchmarks") for d in scaled}

    def graph(dataset: str) -> JobGraph:
        c = copy.deepcopy(cfg) | {"dataset": dataset}
        return snakemake_job_graph(ROOT / "Snakefile", c, [f"reports/{dataset}/metrics.json"],
                                   f"data/{dataset}/benchmarks", ROOT)

    big = scaled[0]
    full_graph = graph(big)  # the whole default workflow on the large room
    rules = rule_of(graph(ref_name)) | rule_of(full_graph)
    common = set(bench[ref_name]) & set.intersection(*(set(bench[d]) for d in scaled))
    measured = {d: per_rule(bench[d], rules, {j for j in common if j in rules}) for d in names}
    ref_all = per_rule(ref_bench, rules, {j for j in ref_bench if j in rules})
    x_img = [size[d]["images"] for d in names]
    x_pairs = [size[d]["pose pairs"] for d in names]
    pairs_per_image = exponent(x_img, x_pairs) or 1.0
    image_ratio = size[big]["images"] / size[ref_name]["images"]
    pair_ratio = size[big]["pose pairs"] / size[ref_name]["pose pairs"]

    out = [f"# Scale benchmark: {', '.join(names)}", "",
           table(["dataset", "images", "poses", f"pose pairs <= {eps} hops"],
                 [[d, fmt(size[d]["images"], 0), fmt(size[d]["poses"], 0), fmt(size[d]["pose pairs"], 0)]
                  for d in names]), "",
           (f"Pose pairs grow as images^{pairs_per_image:.2f}: on a grid with fixed eps they are nearly "
            "proportional to the images, so 'linear in images' and 'linear in pose pairs' differ by "
            f"{100 * (pair_ratio / image_ratio - 1):.0f} % at {big}."), "",
           "## Measured on both (the same jobs: CPU seconds summed over them)", ""]
    exps: dict[str, float] = {}
    rows = []
    for rule in sorted(measured[ref_name], key=lambda r: -measured[big].get(r, {}).get("cpu", 0)):
        cpu = [measured[d][rule]["cpu"] for d in names]
        e_img, e_pairs = exponent(x_img, cpu), exponent(x_pairs, cpu)
        if e_img is not None:
            exps[rule] = e_img
        rows.append([rule, str(measured[big][rule]["jobs"]), *[fmt(c) for c in cpu], fmt(cpu[-1] / cpu[0], 2),
                     fmt(e_img, 2), fmt(e_pairs, 2), growth_class(e_img, pairs_per_image),
                     *[fmt(measured[d][rule]["rss"], 0) for d in names]])
    out += [table(["rule", "jobs", *[f"CPU s {d}" for d in names], "ratio", "e (images)", "e (pose pairs)",
                   "growth", *[f"peak MB {d}" for d in names]], rows), ""]

    out += ["## Measured on the reference only: extrapolated", ""]
    rows = []
    for rule, e in sorted(ref_all.items(), key=lambda kv: -kv[1]["cpu"]):
        if rule in exps:
            continue
        a, why = ASSUMED.get(rule, (1.0, "no model: assumed linear"))
        exps[rule] = a
        factor = image_ratio ** a
        rows.append([rule, fmt(e["cpu"]), fmt(a, 1), fmt(e["cpu"] * factor), fmt(e["rss"], 0), why])
    out += [table(["rule", f"CPU s {ref_name}", "assumed e", f"CPU s {big} (extrapolated)",
                   f"peak MB {ref_name}", "why"], rows), ""]

    # Whole default workflow on the large room: every job measured there, else scaled from the reference.
    seconds, cores, source = {}, {}, {"measured": 0, "extrapolated": 0, "none": 0}
    for job in full_graph.jobs:
        ref = ref_bench.get(job.id) or _like(job, full_graph, ref_bench)
        if ref is None:
            seconds[job.id] = 0.0
            source["none"] += 1
            continue
        parallel = (ref.cpu_s or ref.wall_s) / ref.wall_s if ref.wall_s > 0 else 1.0
        if job.id in bench[big] and bench[big][job.id].cpu_s:  # idle wall = CPU / the job's parallelism
            seconds[job.id], kind = bench[big][job.id].cpu_s / parallel, "measured"
        else:
            seconds[job.id], kind = ref.wall_s * image_ratio ** exps.get(job.rule, 1.0), "extrapolated"
        cores[job.id] = max(1.0, parallel)
        source[kind] += 1
    dag = job_dag(seconds, full_graph.edges, cores)
    cp = critical_path(dag)
    out += [(f"## The whole default workflow on {big} ({len(full_graph.jobs)} jobs: {source['measured']} "
             f"measured there, {source['extrapolated']} extrapolated from {ref_name}, {source['none']} "
             "without a benchmark, counted as 0 s)"), "",
            f"- sum of job wall times: {sum(seconds.values()) / 60:,.1f} min",
            f"- predicted wall time on 2 cores: {predicted_wall(dag, 2) / 60:,.1f} min",
            f"- predicted wall time on 32 workers: {predicted_wall(dag, 32) / 60:,.1f} min",
            f"- critical path ({cp.seconds / 60:,.1f} min): " + " -> ".join(
                f"{j} ({seconds[j]:,.0f} s)" for j in cp.jobs if seconds[j] > 0), ""]

    # A building of 10,000 poses: each rule's largest single job (what no cluster can split).
    b = BUILDING_POSES * 4 / size[ref_name]["images"]
    rows = []
    for rule, e in exps.items():
        jobs = [j for j, r in rules.items() if r == rule and j in ref_bench]
        if not jobs:
            continue
        longest = max(ref_bench[j].wall_s for j in jobs)
        rss = max(ref_bench[j].max_rss_mb or 0.0 for j in jobs)
        e_mem = exponent(x_img, [measured[d][rule]["rss"] for d in names]) if rule in measured[big] else None
        rows.append((longest * b ** e, rule, e, longest, rss, e_mem, rss * b ** (1.0 if e_mem is None else e_mem)))
    rows.sort(reverse=True)
    out += [(f"## A building of {BUILDING_POSES:,} poses ({BUILDING_POSES * 4:,} images, {b:.1f}x {ref_name}): "
             "the largest single job of each rule"), "",
            table(["rule", "e (CPU)", f"longest job s {ref_name}", "longest job (extrapolated)",
                   f"peak MB {ref_name}", "e (memory)", "peak memory (extrapolated)"],
                  [[rule, fmt(e, 2), fmt(t0), _duration(t), fmt(m0, 0), "1 (assumed)" if em is None else fmt(em, 2),
                    f"{m / 1024:,.1f} GB"] for t, rule, e, t0, m0, em, m in rows]), ""]
    return "\n".join(out)


def _like(job, graph: JobGraph, ref_bench: dict[str, Benchmark]) -> Benchmark | None:
    """A job of the same rule measured on the reference (a setting or chunk it did not run)."""
    same = [j.id for j in graph.jobs if j.rule == job.rule and j.id in ref_bench]
    return ref_bench[max(same, key=lambda j: ref_bench[j].wall_s)] if same else None


def _duration(seconds: float) -> str:
    for unit, s in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= s:
            return f"{seconds / s:,.1f} {unit}"
    return f"{seconds:,.0f} s"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the affordable stages of a scaled preset")
    r.add_argument("dataset")
    r.add_argument("--cores", type=int, default=2)
    p = sub.add_parser("report", help="compare the benchmark files with the reference dataset's")
    p.add_argument("scaled", nargs="+", help="scaled datasets under data/, largest first")
    p.add_argument("--reference", type=Path, default=ROOT / "data" / "room",
                   help="the reference dataset folder (poses.csv, benchmarks/)")
    p.add_argument("--reference-benchmarks", type=Path, help="its benchmark folder, if elsewhere")
    args = ap.parse_args()
    if args.command == "run":
        run(args.dataset, args.cores)
    else:
        text = report(args.scaled, args.reference, args.reference_benchmarks)
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / "report.md").write_text(text + "\n")
        print(text)


if __name__ == "__main__":
    main()
