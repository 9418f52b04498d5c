"""The cost of a query against map size: the full database, K-cover of the region database's size
(global search) and the region database's on-line mode, on a dataset's own databases and on the
same databases replicated 10x and 100x, against a stored reference run.

Per query it reports what the localizer itself counts (``localize.localizer``): descriptors
searched, payload bytes touched and one-thread CPU seconds (``time.process_time`` with OpenCV on
one thread, so that other work on the machine does not enter), and the share of queries
localized within (0.25 m, 2 deg). The replicated databases are ``c`` copies of the dataset's
databases side by side (points shifted by ``--shift`` metres per copy along x, descriptors with
Gaussian noise so that no two copies are equal; regions, nodes, overlap graph and pose
visibility copied alongside), as a building of ``c`` such rooms would be; the queries stay in
copy 0. The on-line mode runs the rig queries along a nearest-neighbour path with the previous
estimate as prior, as the localize stage does. Needs ``snakemake --cores 2 localize`` (or the
points, members, regions and query features) of each dataset.

    .venv/bin/python benchmarks/localize.py                        # room
    .venv/bin/python benchmarks/localize.py --data data/room data/room-large --save
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import scipy.sparse as sp
import yaml

from landmarkdb.artifacts import read_parquet
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.landmarks import LANDMARKS_SCHEMA
from landmarkdb.localize import (LandmarkDatabase, LocalizeParams, Prior, Seen, full_database, k_cover,
                                 localize_full, localize_regions, make_regions, region_database, subset,
                                 visibility_rows, with_seen)
from landmarkdb.localize.metrics import hits, pose_errors
from landmarkdb.localize.queries import path_order, read_queries
from landmarkdb.localize.runs import SETTING
from landmarkdb.localize.tables import camera_height, read_query_features

from _reference import report

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "benchmarks" / "reference" / "localize.json"


def replicate(db: LandmarkDatabase, copies: int, shift_m: float, rng: np.random.Generator) -> LandmarkDatabase:
    """``copies`` copies of ``db`` side by side along x (module doc)."""
    if copies == 1:
        return db
    n = db.n_points
    noisy = [np.clip(db.descriptors + rng.normal(0, 8, db.descriptors.shape), 0, 255) for _ in range(copies - 1)]
    desc = np.concatenate([db.descriptors, *noisy]).astype(np.float32)
    xyz = np.concatenate([db.xyz + [c * shift_m, 0, 0] for c in range(copies)])
    shift = lambda xy: np.concatenate([xy + [c * shift_m, 0] for c in range(copies)])  # noqa: E731
    regions = seen = None
    if db.regions is not None:
        reg, m = db.regions, len(db.regions.node_pose)
        regions = make_regions(tuple(p + c * n for c in range(copies) for p in reg.points),
                               np.tile(reg.size, copies), tuple(x + c * m for c in range(copies) for x in reg.nodes),
                               np.concatenate([reg.node_pose + c * (reg.node_pose.max() + 1) for c in range(copies)]),
                               shift(reg.node_xy), np.tile(reg.node_yaw, copies))
    if db.seen is not None:
        seen = Seen(shift(db.seen.pose_xy), sp.csr_array(sp.block_diag([db.seen.incidence] * copies, format="csr")))
    return replace(db, point_id=np.arange(n * copies), xyz=xyz, descriptors=desc,
                   descriptor_point=np.concatenate([db.descriptor_point + c * n for c in range(copies)]),
                   regions=regions, descriptor_image=None, images=(), seen=seen)


def databases(data: Path, setting: str, descriptors: str) -> dict[str, LandmarkDatabase]:
    """The full database, the region database of ``setting`` and K-cover of its size."""
    members = read_parquet(data / "localization" / "members.parquet")
    points = read_parquet(data / "points.parquet")
    poses = read_poses(data / "poses.csv", None)
    full = with_seen(full_database(points, members, descriptors=descriptors), members, poses)
    region = region_database(LANDMARKS_SCHEMA.empty_table(), read_parquet(data / "regions" / f"{setting}.parquet"),
                             points, members, poses, descriptors=descriptors, name=setting)
    node, cls = visibility_rows(members, full, "views" if setting.endswith("_views") else "poses")
    kcover = subset(full, k_cover(node, cls, region.n_points, int(SETTING.search(setting)[1])), "kcover")
    return {"full": full, "kcover": kcover, "online": region}


def run_one(db: LandmarkDatabase, method: str, queries, query_list, rig: np.ndarray, camera, height: float,
            params: LocalizeParams) -> dict:
    """Per-query cost and accuracy of one method on the rig queries ``rig`` (path order on-line)."""
    order = rig[path_order(queries.truth_xy[rig])] if method == "online" else rig
    cpu, searched, touched, est = [], [], [], {}
    prior = None
    for q in order:
        rng = np.random.default_rng([0, int(q)])
        if method == "online":
            e = localize_regions(db, query_list[q], camera, height, params, rng, prior)
            prior = Prior(e.x, e.y, np.nan) if e.success else None
        else:
            e = localize_full(db, query_list[q], camera, height, params, rng)
        cpu.append(e.cpu_seconds)
        searched.append(e.descriptors_searched)
        touched.append(e.bytes_touched)
        est[int(q)] = e
    e = [est[int(q)] for q in rig]
    pos, yaw = pose_errors(np.c_[[x.x for x in e], [x.y for x in e]], np.array([x.yaw_deg for x in e]),
                           queries.truth_xy[rig], queries.truth_yaw_deg[rig])
    ok = hits(np.array([x.success for x in e]), pos, yaw, 0.25, 2.0)
    return {"descriptors": db.n_descriptors, "searched_mean": float(np.mean(searched)),
            "searched_median": float(np.median(searched)), "kib_touched_mean": float(np.mean(touched)) / 1024,
            "kib_touched_median": float(np.median(touched)) / 1024, "cpu_ms_mean": 1e3 * float(np.mean(cpu)),
            "cpu_ms_median": 1e3 * float(np.median(cpu)), "recall": float(ok.mean())}


def run(data_dirs: list[Path], setting: str, n_queries: int, scales: list[int], max_descriptors: int,
        shift_m: float) -> dict:
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    loc = config["localize"]
    params = LocalizeParams(**loc["localizer"])
    cv2.setNumThreads(1)
    out: dict = {"setting": setting, "queries": n_queries}
    for data in data_dirs:
        queries = read_queries(data / "queries")
        query_list = read_query_features(str(data / "queries" / "features.parquet"), queries.images,
                                         queries.offset_deg, queries.query, len(queries.pose))
        rig = np.flatnonzero(np.array(queries.protocol) == "rig")[:n_queries]
        camera = read_camera(data / "queries" / "camera.yaml")
        height = camera_height(read_parquet(data / "poses" / "ours.parquet"))
        base = databases(data, setting, loc["descriptors"])
        for c in scales:
            for method, db0 in base.items():
                key = f"{data.name}_x{c}_{method}"
                if db0.n_descriptors * c > max_descriptors:
                    print(f"{key}: skipped ({db0.n_descriptors * c} descriptors > --max-descriptors)")
                    continue
                db = replicate(db0, c, shift_m, np.random.default_rng([0, c]))
                for measure, value in run_one(db, method, queries, query_list, rig, camera, height, params).items():
                    out[f"{key}_{measure}"] = value
                print(f"{key}: {db.n_descriptors} descriptors, CPU {out[f'{key}_cpu_ms_mean']:.1f} ms, "
                      f"searched {out[f'{key}_searched_mean']:.0f}, recall {out[f'{key}_recall']:.3f}", flush=True)
            full, online = f"{data.name}_x{c}_full", f"{data.name}_x{c}_online"
            if f"{full}_cpu_ms_mean" in out and f"{online}_cpu_ms_mean" in out:
                out[f"{online}_cpu_share_of_full"] = out[f"{online}_cpu_ms_mean"] / out[f"{full}_cpu_ms_mean"]
                out[f"{online}_searched_share_of_full"] = out[f"{online}_searched_mean"] / out[f"{full}_searched_mean"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", nargs="+", default=[str(ROOT / "data" / "room")], help="dataset folders")
    ap.add_argument("--setting", default="B.2_k10_e1", help="region setting <algorithm>_k<k>_e<eps>[_views]")
    ap.add_argument("--queries", type=int, default=60, help="rig queries per database")
    ap.add_argument("--scales", default="1,10,100", help="database copies, comma-separated")
    ap.add_argument("--shift", type=float, default=20.0, help="metres between copies along x")
    ap.add_argument("--max-descriptors", type=int, default=2_000_000,
                    help="skip databases with more descriptors (float32: 512 bytes each)")
    ap.add_argument("--save", action="store_true", help="store this run as the reference")
    args = ap.parse_args()
    result = run([Path(d) for d in args.data], args.setting, args.queries,
                 [int(s) for s in args.scales.split(",")], args.max_descriptors, args.shift)
    report(result, REFERENCE, args.save)


if __name__ == "__main__":
    main()
