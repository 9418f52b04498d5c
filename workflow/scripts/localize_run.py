"""Snakemake script of rules localize_setting and localize_full: localize every query.

localize_setting (one region setting): the region database, kidnapped (no prior) and on-line
(previous query's region first, queries along a nearest-neighbour path), and the same-budget
baselines K-cover, random and summarization ILP with as many points as the region database,
localized like the full database. localize_full: the full database and the nearest database pose.
Every database is built once per job from the shared inputs (members.parquet, points.parquet).
"""

import re

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import provenance, read_parquet, write_parquet, write_seconds
from landmarkdb.dataset import read_camera, read_poses, unique_poses
from landmarkdb.landmarks import LANDMARKS_SCHEMA
from landmarkdb.localize import (LocalizeParams, full_database, image_poses, k_cover, localize_full,
                                 localize_regions, nearest_pose, random_subset, region_database,
                                 subset, summarization_ilp, visibility_rows)
from landmarkdb.localize.queries import path_order, read_queries
from landmarkdb.localize.tables import (SECONDS_MEANING, camera_height, estimates_table,
                                        nearest_grid_pose, read_query_features)
from landmarkdb.logs import log, progress


def main(snakemake):
    inp, out, par = snakemake.input, snakemake.output, snakemake.params
    cfg = par.localize
    params = LocalizeParams(**cfg["localizer"])
    queries = read_queries(par.queries)
    query_list = read_query_features(inp.query_features, queries.images, queries.offset_deg,
                                     queries.query, len(queries.pose))
    camera = read_camera(inp.query_camera)
    fitted = read_parquet(inp.fitted)
    fitted = fitted.filter(fitted.column("method").to_numpy(zero_copy_only=False) == "ours")
    height = camera_height(fitted)
    members = read_parquet(inp.members)
    points = read_parquet(inp.points)
    db_poses = read_poses(inp.poses, par.snap)
    up = unique_poses(db_poses)
    nearest = nearest_grid_pose(up["pose"], np.c_[up["x"], up["y"]], queries.truth_xy)
    full = full_database(points, members, descriptors=cfg["descriptors"], name="full")
    seed = int(cfg["seed"])
    record_inputs = {k: inp[k] for k in inp.keys() if k != "images"}

    def run(name, db, solve):
        estimates = []
        for q in progress(range(len(query_list)), len(query_list), name):
            estimates.append(solve(db, q))
        return estimates

    def write(path, name, db, estimates, region_db=None):
        hit = [None] * len(estimates)
        if region_db is not None:
            hit = [bool(nearest[q] in region_db.regions.poses[e.region]) if e.region >= 0 and nearest[q] >= 0
                   else None for q, e in enumerate(estimates)]
        table = estimates_table(queries.pose, queries.protocol, estimates, hit)
        record = provenance("localize", {"method": name, "localize": cfg}, record_inputs)
        record["database"] = {"name": name, "landmarks": db.n_points, "descriptors": db.n_descriptors,
                              "bytes": db.nbytes,
                              "regions": len(db.regions) if db.regions is not None else None}
        ok = np.mean([e.success for e in estimates]) if estimates else 0.0
        log.info("%s: %d landmarks, %d descriptors, %d queries, %.1f %% with a pose", name,
                 db.n_points, db.n_descriptors, len(estimates), 100 * ok)
        write_parquet(table, path, stage="localize", params={}, record=record)
        write_seconds(path, [e.seconds for e in estimates], SECONDS_MEANING)

    def rng(q, salt):
        return np.random.default_rng([seed, salt, q])

    def full_solver(db, q):
        return localize_full(db, query_list[q], camera, height, params, rng(q, 1))

    if snakemake.rule == "localize_full":
        write(out.full, "full", full, run("full", full, full_solver))
        # retrieval votes for database images: it needs every member's descriptor and image
        members_db = full if cfg["descriptors"] == "members" else full_database(
            points, members, descriptors="members", name="nearest")
        images = image_poses(members_db, db_poses)
        write(out.nearest, "nearest", members_db,
              run("nearest", members_db, lambda db, q: nearest_pose(db, images, query_list[q], params)))
        return

    setting = snakemake.wildcards.setting
    k = int(re.search(r"_k(\d+)_e\d+$", setting).group(1))
    region_db = region_database(LANDMARKS_SCHEMA.empty_table(), read_parquet(inp.regions), points, members,
                                descriptors=cfg["descriptors"], name=setting)
    kidnapped = run(setting, region_db, lambda db, q: localize_regions(db, query_list[q], camera, height,
                                                                       params, rng(q, 2)))
    write(out.regions, f"regions_{setting}", region_db, kidnapped, region_db)

    # on-line: each protocol's queries along a nearest-neighbour path (file order without truth),
    # the previous query's chosen region tried first
    online = [None] * len(query_list)
    xy = queries.truth_xy if queries.has_truth else np.c_[np.arange(len(query_list)), np.zeros(len(query_list))]
    for protocol in sorted(set(queries.protocol)):
        idx = np.flatnonzero(np.array(queries.protocol) == protocol)
        prior = None
        for q in idx[path_order(xy[idx])]:
            est = localize_regions(region_db, query_list[q], camera, height, params, rng(q, 3), prior)
            online[q] = est
            prior = est.region if est.success else None
    write(out.online, f"online_{setting}", region_db, online, region_db)

    n = region_db.n_points
    pose, cls = visibility_rows(members, full)
    choices = {
        "kcover": lambda: k_cover(pose, cls, n, k),
        "random": lambda: random_subset(cls, n, np.random.default_rng([seed, 4])),
        "ilp": lambda: summarization_ilp(pose, cls, n, k, int(cfg["ilp_node_limit"])),
    }
    for method, choose in choices.items():
        chosen = choose() if n > 0 else np.zeros(0, np.int64)
        db = subset(full, chosen, f"{method}_{setting}")
        write(out[method], f"{method}_{setting}", db, run(db.name, db, full_solver))


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
