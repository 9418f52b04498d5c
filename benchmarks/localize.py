"""Query time against database size: a region database and the full database of ``room``, and
the same databases 10x and 100x larger, against a stored reference run.

The larger databases are synthetic: ``c`` copies of the room's database side by side (points
shifted by one room width per copy, descriptors with Gaussian noise so that no two copies are
equal, regions, poses and overlap graph copied alongside), as a building of ``c`` rooms would be.
The same rig queries (the first ``--queries`` of data/room/queries/) are localized in each with no
prior; the table gives the median and p95 query time (ms) and the ratio to the reference
(benchmarks/reference/localize.json). Needs a finished ``snakemake --cores 2 localize`` on room.

    .venv/bin/python benchmarks/localize.py
    .venv/bin/python benchmarks/localize.py --setting B.2_k6_e1 --queries 30 --save
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import yaml

from landmarkdb.artifacts import read_parquet
from landmarkdb.dataset import read_camera
from landmarkdb.landmarks import LANDMARKS_SCHEMA
from landmarkdb.localize import (LandmarkDatabase, LocalizeParams, Regions, full_database, localize_full,
                                 localize_regions, region_database)
from landmarkdb.localize.queries import read_queries
from landmarkdb.localize.tables import camera_height, read_query_features

from _reference import report

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "benchmarks" / "reference" / "localize.json"


def replicate(db: LandmarkDatabase, copies: int, shift_m: float, rng: np.random.Generator) -> LandmarkDatabase:
    """``copies`` copies of ``db`` side by side along x (module doc)."""
    if copies == 1:
        return db
    n = db.n_points
    noise = lambda: np.clip(db.descriptors + rng.normal(0, 8, db.descriptors.shape), 0, 255)  # noqa: E731
    desc = np.concatenate([db.descriptors] + [noise() for _ in range(copies - 1)]).astype(np.float32)
    xyz = np.concatenate([db.xyz + [c * shift_m, 0, 0] for c in range(copies)])
    regions = None
    if db.regions is not None:
        r, p = len(db.regions), max(int(max((x.max() for x in db.regions.poses if len(x)), default=0)) + 1, 1)
        regions = Regions(
            points=tuple(x + c * n for c in range(copies) for x in db.regions.points),
            size=np.tile(db.regions.size, copies),
            poses=tuple(x + c * p for c in range(copies) for x in db.regions.poses),
            views=db.regions.views * copies,
            neighbours=tuple(x + c * r for c in range(copies) for x in db.regions.neighbours))
    image = None if db.descriptor_image is None else np.tile(db.descriptor_image, copies)
    return replace(db, point_id=np.arange(n * copies), xyz=xyz, descriptors=desc,
                   descriptor_point=np.concatenate([db.descriptor_point + c * n for c in range(copies)]),
                   regions=regions, descriptor_image=image)


def run(data: Path, setting: str, n_queries: int, scales: list[int], max_descriptors: int) -> dict:
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    loc = config["localize"]
    params = LocalizeParams(**loc["localizer"])
    cv2.setNumThreads(1)
    queries = read_queries(data / "queries")
    query_list = read_query_features(str(data / "queries" / "features.parquet"), queries.images,
                                     queries.offset_deg, queries.query, len(queries.pose))
    rig = [q for q in range(len(query_list)) if queries.protocol[q] == "rig"][:n_queries]
    camera = read_camera(data / "queries" / "camera.yaml")
    fitted = read_parquet(data / "poses" / "ours.parquet")
    height = camera_height(fitted)
    members = read_parquet(data / "localization" / "members.parquet")
    points = read_parquet(data / "points.parquet")
    base = {
        "region": region_database(LANDMARKS_SCHEMA.empty_table(),
                                  read_parquet(data / "regions" / f"{setting}.parquet"), points, members,
                                  descriptors=loc["descriptors"]),
        "full": full_database(points, members, descriptors=loc["descriptors"]),
    }
    out: dict = {"setting": setting, "queries": len(rig)}
    for kind, db0 in base.items():
        for c in scales:
            if db0.n_descriptors * c > max_descriptors:
                print(f"{kind} x{c}: skipped ({db0.n_descriptors * c} descriptors > --max-descriptors)")
                continue
            db = replicate(db0, c, 20.0, np.random.default_rng([0, c]))
            solve = localize_regions if kind == "region" else localize_full
            times, ok = [], 0
            for q in rig:
                e = solve(db, query_list[q], camera, height, params, np.random.default_rng([0, q]))
                times.append(e.seconds)
                ok += e.success
            key = f"{kind}_x{c}"
            out[f"{key}_landmarks"] = db.n_points
            out[f"{key}_descriptors"] = db.n_descriptors
            out[f"{key}_ms_median"] = 1e3 * float(np.median(times))
            out[f"{key}_ms_p95"] = 1e3 * float(np.percentile(times, 95))
            out[f"{key}_success"] = ok / len(rig)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(ROOT / "data" / "room"))
    ap.add_argument("--setting", default="B.2_k6_e1", help="region setting <algorithm>_k<k>_e<eps>")
    ap.add_argument("--queries", type=int, default=30, help="rig queries timed per database")
    ap.add_argument("--scales", default="1,10,100", help="database copies, comma-separated")
    ap.add_argument("--max-descriptors", type=int, default=2_000_000,
                    help="skip databases with more descriptors (float32: 512 bytes each)")
    ap.add_argument("--save", action="store_true", help="store this run as the reference")
    args = ap.parse_args()
    result = run(Path(args.data), args.setting, args.queries, [int(s) for s in args.scales.split(",")],
                 args.max_descriptors)
    report(result, REFERENCE, args.save)


if __name__ == "__main__":
    main()
