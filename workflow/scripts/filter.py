"""Snakemake script of rule filter_visibility: keep only classes with good visibility areas."""

import json
from dataclasses import replace

import numpy as np
import pyarrow as pa

from landmarkdb import stage
from landmarkdb.capture_scale import dataset_counts
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.classes.tables import VISIBILITY_SCHEMA
from landmarkdb.dataset import pose_rows, read_poses, unique_poses
from landmarkdb.filtering import FilterParams, filter_poses, filtering_metrics, stats_table
from landmarkdb.pose_graph import PositionGraph, graph_provenance
from landmarkdb.logs import log


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    params = FilterParams(**snakemake.params.filter)
    poses = unique_poses(read_poses(inp.poses, snakemake.params.snap))
    vis = read_parquet(inp.visibility, ["pose", "class"], VISIBILITY_SCHEMA)
    index = pose_rows(poses["pose"], vis.column("pose"), inp.visibility)
    graph = snakemake.params.graph
    position_graph = PositionGraph(**graph) if graph else None
    counts = dataset_counts(poses, position_graph, snakemake.params.counts)
    if counts is not None:
        params = replace(params, min_poses=counts.min_poses)
        log.info("%s", counts.why())
    res = filter_poses(poses, index, np.asarray(vis.column("class")), params, position_graph)
    inputs = {"visibility": inp.visibility, "poses": inp.poses}
    prov = {**snakemake.params.filter, "snap_spacing": snakemake.params.snap, **graph_provenance(graph)}
    if counts is not None:
        prov["scaled_counts"] = counts.metrics()
    table = pa.table({"pose": poses["pose"][res["pose_index"]].astype(np.int32),
                      "class": res["class"].astype(np.int32)}, schema=VISIBILITY_SCHEMA)
    write_parquet(table, out.visibility, stage="filter", params=prov, inputs=inputs)
    write_parquet(stats_table(res), out.stats, stage="filter", params=prov, inputs=inputs)
    metrics = filtering_metrics(res, params, len(poses["pose"]),
                                None if counts is None else counts.config_min_poses)
    if counts is not None:
        metrics["scaled_counts"] = counts.metrics()
    log.info("filtering: %d -> %d classes; dropped %s; area mean %s, median %s poses",
             metrics["classes_before"], metrics["classes_after"], metrics["dropped"],
             metrics["region_poses_mean"], metrics["region_poses_median"])
    if "nothing_left" in metrics:
        log.warning("%s", metrics["nothing_left"])  # shown on the report page too
    write_text(out.metrics, json.dumps({"filtering": metrics}, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
