"""Snakemake script of rule poses_refine: bundle adjustment of our fitted poses (ours_refined)."""

import json
import time

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.logs import log
from landmarkdb.poses.refine import RefineParams, refine_dataset
from landmarkdb.poses.tables import (keypoint_xy, poses_table, read_method, read_pair_inliers,
                                     read_reason)


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    params = RefineParams(**{k: v for k, v in snakemake.params.refine.items() if k != "enabled"})
    poses = read_poses(inp.poses, snakemake.config["pose_graph"]["snap_spacing"])
    camera = read_camera(inp.camera)
    names = poses.column("image").to_pylist()
    ours = read_parquet(inp.ours)
    q, c, registered = read_method(ours, names, inp.ours)
    reason = read_reason(ours, names, inp.ours)
    xy = keypoint_xy(read_parquet(inp.features, columns=["image", "keypoint", "x", "y"]), names,
                     inp.features)
    a, b, inliers = read_pair_inliers(read_parquet(inp.pairs), names, inp.pairs)
    start = time.perf_counter()
    refined = refine_dataset(poses, camera, q, c, registered, xy, a, b, inliers, params)
    summary = {"refine_seconds": time.perf_counter() - start, **refined.diagnostics}
    log.info("%s", summary)
    if summary["images_not_refined"]:
        log.warning("%d registered images observe no triangulated point and keep our fitted "
                    "pose: %s", summary["images_not_refined"],
                    ", ".join(np.asarray(names)[registered & ~refined.refined][:20]))
    write_parquet(poses_table("ours_refined", names, refined.q_cam_from_world, refined.centres,
                              registered, reason),
                  out.poses, stage="poses", params={"refine": dict(snakemake.params.refine)},
                  inputs={"ours": inp.ours, "pairs": inp.pairs, "features": inp.features,
                          "poses": inp.poses, "camera": inp.camera})
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
