"""Snakemake script of rules localize_setting and localize_full: localize every query.

The methods of each rule are composed in :mod:`landmarkdb.localize.runs` (``run_database``);
this script reads the inputs, calls it and writes one table per method.
"""

import cv2
import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import provenance, read_parquet, write_parquet, write_seconds
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.localize.queries import read_queries
from landmarkdb.localize.runs import RunParams, query_scene, run_database
from landmarkdb.localize.tables import SECONDS_MEANING, estimates_table, read_query_features
from landmarkdb.logs import log


def main(snakemake):
    inp, out, par = snakemake.input, snakemake.output, snakemake.params
    cv2.setNumThreads(1)  # the CPU seconds per query are one thread's
    cfg = par.localize
    queries = read_queries(par.queries)
    query_list = read_query_features(inp.query_features, queries.images, queries.offset_deg,
                                     queries.query, len(queries.pose))
    db_poses = read_poses(inp.poses, par.snap)
    scene = query_scene(queries, query_list, read_camera(inp.query_camera), read_parquet(inp.fitted), db_poses)
    database = "full" if snakemake.rule == "localize_full" else snakemake.wildcards.setting
    runs = run_database(database, read_parquet(inp.points), read_parquet(inp.members), db_poses,
                        read_parquet(inp.regions) if database != "full" else None, scene,
                        RunParams.from_config(cfg))
    record_inputs = {k: inp[k] for k in inp.keys() if k != "images"}
    for key, run in runs.items():
        db, estimates = run.db, run.estimates
        table = estimates_table(queries.pose, queries.protocol, estimates, run.region_has_nearest)
        record = provenance("localize", {"method": run.name, "localize": cfg}, record_inputs)
        record["database"] = {"name": run.name, "landmarks": db.n_points, "descriptors": db.n_descriptors,
                              "bytes": db.nbytes,
                              "regions": len(db.regions) if db.regions is not None else None}
        ok = np.mean([e.success for e in estimates]) if estimates else 0.0
        log.info("%s: %d landmarks, %d descriptors, %d queries, %.1f %% with a pose", run.name,
                 db.n_points, db.n_descriptors, len(estimates), 100 * ok)
        path = out[key.replace("-", "_")]  # output names are identifiers: kcover-online -> kcover_online
        write_parquet(table, path, stage="localize", params={}, record=record)
        write_seconds(path, [e.seconds for e in estimates], SECONDS_MEANING,
                      cpu_seconds=[e.cpu_seconds for e in estimates])


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
