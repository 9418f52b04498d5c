"""Snakemake script of rule poses_ours: the thesis's rotation and translation fit (SPEC §3.3-4)."""

import json
import time

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.logs import log
from landmarkdb.poses.fit import FitParams, fit_dataset
from landmarkdb.poses.tables import poses_table, read_pairs


def main(snakemake):
    inp, out, par = snakemake.input, snakemake.output, snakemake.params
    poses = read_poses(inp.poses, snakemake.config["pose_graph"]["snap_spacing"])
    camera = read_camera(inp.camera)
    names = poses.column("image").to_pylist()
    pairs = read_pairs(read_parquet(inp.pairs), names, inp.pairs)
    start = time.perf_counter()
    fit = fit_dataset(poses, camera, pairs, FitParams.from_config(par.rotation, par.translation, par.seed))
    summary = {"fit_seconds": time.perf_counter() - start, **fit.diagnostics}
    log.info("%s", summary)
    pose_ids = np.asarray(poses.column("pose"))
    for reason in summary["unregistered_images"]:
        at = fit.reason == reason
        ids = np.unique(pose_ids[at]).tolist()
        log.warning("%d images of %d poses unregistered: %s; poses %s%s", at.sum(), len(ids),
                    reason, ", ".join(map(str, ids[:30])), " ..." if len(ids) > 30 else "")
    if summary["poses_fixed_by_distance_prior"]:
        log.info("%d poses placed with the nominal distances (directions alone leave them "
                 "free)", summary["poses_fixed_by_distance_prior"])
    write_parquet(poses_table("ours", names, fit.q_cam_from_world, fit.centres, fit.registered,
                              fit.reason),
                  out.poses, stage="poses",
                  params={"rotation": par.rotation, "translation": par.translation,
                          "seed": par.seed},
                  inputs={"pairs": inp.pairs, "poses": inp.poses, "camera": inp.camera})
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
