"""Snakemake script of rule landmarks: the landmark database of one decomposition setting."""

import json
import os

import pyarrow.compute as pc

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_poses, unique_poses
from landmarkdb.landmarks import build, landmarks_metrics, observations
from landmarkdb.logs import log


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    setting = snakemake.wildcards.setting
    poses = unique_poses(read_poses(inp.poses, snakemake.config["pose_graph"]["snap_spacing"]))
    pose_xy = {int(p): (float(x), float(y)) for p, x, y in zip(poses["pose"], poses["x"], poses["y"])}
    fitted = read_parquet(inp.fitted)
    method = snakemake.params.downstream
    fitted = fitted.filter(pc.equal(fitted.column("method"), method))
    obs = observations(read_parquet(inp.classes, ["image", "keypoint", "pose", "class"]),
                       read_parquet(inp.features, ["image", "keypoint", "x", "y", "descriptor"]))
    table = build(read_parquet(inp.regions), obs, pose_xy, fitted)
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
