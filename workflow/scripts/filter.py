"""Snakemake script of rule filter_visibility: keep only classes with good visibility areas."""

import json

import numpy as np
import pyarrow as pa

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.classes.tables import VISIBILITY_SCHEMA
from landmarkdb.dataset import pose_rows, read_poses, unique_poses
from landmarkdb.filtering import (FilterParams, filter_visibility, filter_visibility_graph,
                                  nothing_left_message, stats_table)
from landmarkdb.thesis import LAB_FILTERING
from landmarkdb.pose_graph import PositionGraph, graph_provenance, pose_adjacency
from landmarkdb.logs import log


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    params = FilterParams(**snakemake.params.filter)
    poses = unique_poses(read_poses(inp.poses, snakemake.params.snap))
    vis = read_parquet(inp.visibility, ["pose", "class"], VISIBILITY_SCHEMA)
    index = pose_rows(poses["pose"], vis.column("pose"), inp.visibility)
    graph = snakemake.params.graph
    if graph:
        xy = np.c_[poses["x"], poses["y"]]
        adjacency = pose_adjacency(None, None, xy, 4, PositionGraph(**graph))
        res = filter_visibility_graph(adjacency, xy, index, np.asarray(vis.column("class")), params)
    else:
        res = filter_visibility(poses["grid_i"], poses["grid_j"], index, np.asarray(vis.column("class")),
                                params)
    inputs = {"visibility": inp.visibility, "poses": inp.poses}
    prov = {**snakemake.params.filter, "snap_spacing": snakemake.params.snap, **graph_provenance(graph)}
    table = pa.table({"pose": poses["pose"][res["pose_index"]].astype(np.int32),
                      "class": res["class"].astype(np.int32)}, schema=VISIBILITY_SCHEMA)
    write_parquet(table, out.visibility, stage="filter", params=prov, inputs=inputs)
    write_parquet(stats_table(res), out.stats, stage="filter", params=prov, inputs=inputs)
    kept = res["reason"] == ""
    area = res["area_after"][kept]
    reasons, counts = np.unique(res["reason"][~kept], return_counts=True)
    metrics = {"filtering": {
        "classes_before": int(len(kept)),
        "classes_after": int(kept.sum()),
        "dropped": {str(r): int(n) for r, n in zip(reasons, counts)},
        "region_poses_mean_before": float(res["area_before"].mean()) if len(kept) else None,
        "region_poses_median_before": float(np.median(res["area_before"])) if len(kept) else None,
        "region_poses_mean": float(area.mean()) if len(area) else None,
        "region_poses_median": float(np.median(area)) if len(area) else None,
        "thesis": dict(LAB_FILTERING),
    }}
    log.info("filtering: %d -> %d classes; dropped %s; area mean %s, median %s poses",
             len(kept), kept.sum(), metrics["filtering"]["dropped"], metrics["filtering"]["region_poses_mean"],
             metrics["filtering"]["region_poses_median"])
    if len(kept) and not kept.any():
        message = nothing_left_message(res["reason"], res["area_before"], params, len(poses["pose"]))
        metrics["filtering"]["nothing_left"] = message  # shown on the report page
        log.warning("%s", message)
    write_text(out.metrics, json.dumps(metrics, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
