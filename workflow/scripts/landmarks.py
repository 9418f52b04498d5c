"""Snakemake script of rule landmarks: the landmark database of one decomposition setting."""

import json
import os

import numpy as np
import pyarrow.compute as pc

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_poses, unique_poses
from landmarkdb.landmarks import build, observations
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
    n_features = len(np.unique(np.asarray(table.column("feature")))) if table.num_rows else 0
    all_keypoints = read_parquet(inp.features, ["keypoint"]).num_rows
    size = os.path.getsize(out.landmarks)
    full = os.path.getsize(inp.features)
    entry = {"regions": len(np.unique(np.asarray(table.column("region")))) if table.num_rows else 0,
             "features": n_features, "bytes": size,
             "full_keypoints": all_keypoints, "full_bytes": full,
             "feature_ratio": n_features / all_keypoints if all_keypoints else None,
             "byte_ratio": size / full if full else None}
    unposed = table.filter(pc.is_valid(table.column("pose_unregistered_reason")))
    entry["views_without_pose"] = len(set(unposed.column("image").to_pylist()))
    if entry["views_without_pose"]:
        log.warning("%d model views have no %s pose (left null): %s", entry["views_without_pose"],
                    method, sorted(set(unposed.column("pose_unregistered_reason").to_pylist())))
    log.info("landmark database %s: %s", setting, entry)
    write_text(out.metrics, json.dumps({"landmarks": {setting: entry}}, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
