"""Snakemake script of rule landmarks: the landmark database of one decomposition setting."""

import json
import os

import pyarrow.compute as pc

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_poses
from landmarkdb.landmarks import landmark_database, landmarks_metrics
from landmarkdb.logs import log


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    setting = snakemake.wildcards.setting
    method = snakemake.params.downstream
    table = landmark_database(read_parquet(inp.regions), read_parquet(inp.classes, ["image", "keypoint", "pose", "class"]),
                              read_parquet(inp.features, ["image", "keypoint", "x", "y", "descriptor"]),
                              read_poses(inp.poses, snakemake.config["pose_graph"]["snap_spacing"]),
                              read_parquet(inp.fitted), method)
    write_parquet(table, out.landmarks, stage="landmarks",
                  params={"setting": setting, "downstream": method},
                  inputs={k: inp[k] for k in inp.keys()})
    entry = landmarks_metrics(table, os.path.getsize(out.landmarks),
                              read_parquet(inp.features, ["keypoint"]).num_rows, os.path.getsize(inp.features))
    if entry["views_without_pose"]:
        reasons = pc.drop_null(table.column("pose_unregistered_reason")).to_pylist()
        log.warning("%d model views have no %s pose (left null): %s", entry["views_without_pose"],
                    method, sorted(set(reasons)))
    log.info("landmark database %s: %s", setting, entry)
    write_text(out.metrics, json.dumps({"landmarks": {setting: entry}}, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
