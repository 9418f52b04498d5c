"""Snakemake script of rule decompose: a dataset's filtered visibility for one setting."""

import json

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.classes.tables import VISIBILITY_SCHEMA
from landmarkdb.dataset import pose_rows, read_poses, unique_poses
from landmarkdb.logs import log
from landmarkdb.pose_graph import graph_provenance
from landmarkdb.regions import (decompose_dataset, no_region_message, regions_summary, regions_table,
                                rule_params)


def main(snakemake):
    inp, out, w = snakemake.input, snakemake.output, snakemake.wildcards
    algorithm, k, eps = w.algorithm, int(w.k), int(w.eps)
    p = snakemake.params
    poses = unique_poses(read_poses(inp.poses, p.snap))
    vis = read_parquet(inp.visibility, ["pose", "class"], VISIBILITY_SCHEMA)
    pose_ids = poses["pose"]
    index = pose_rows(pose_ids, vis.column("pose"), inp.visibility)
    setting, counts = rule_params(p, poses)
    delta = setting.delta
    world, classes, dec = decompose_dataset(poses, index, np.asarray(vis.column("class")), algorithm, k, eps,
                                            setting)
    entry = regions_summary(world, dec, algorithm, k, eps, delta, p.holes)
    if entry["regions"] == 0:
        log.warning("%s", no_region_message(world, len(classes), k, eps))
    log.info("%s k=%d eps=%d delta=%d (%s holes): %s", algorithm, k, eps, delta, p.holes, entry)
    params = {"algorithm": algorithm, "k": k, "eps": eps, "delta": p.delta, "holes": p.holes, "seed": p.seed,
              "phi": p.phi, "connectivity": p.connectivity, "snap_spacing": p.snap,
              **graph_provenance(p.graph), **({} if counts is None else {"scaled_counts": counts.metrics()}),
              **({} if setting.improve is None else {"improve": p.improve})}
    write_parquet(regions_table(dec, pose_ids, classes), out.regions, stage="regions", params=params,
                  inputs={"visibility": inp.visibility, "poses": inp.poses})
    write_text(out.metrics, json.dumps({"decomposition": [entry]}, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
