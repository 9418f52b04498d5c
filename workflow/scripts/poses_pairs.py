"""Snakemake script of rule poses_pairs: candidate image pairs and their robust relative motion."""

import json
import time

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.poses.image_matching import match_radius_m
from landmarkdb.logs import log
from landmarkdb.poses.image_matching import pair_correspondences
from landmarkdb.poses.motion import HOMOGRAPHY, estimate_pairs
from landmarkdb.poses.tables import class_rows, keypoint_descriptors, keypoint_xy, pairs_table


def main(snakemake):
    inp, out, par = snakemake.input, snakemake.output, snakemake.params.pairs
    poses = read_poses(inp.poses, snakemake.config["pose_graph"]["snap_spacing"])
    camera = read_camera(inp.camera)
    names = poses.column("image").to_pylist()
    pose_ids = np.asarray(poses.column("pose"))
    pose_index = np.unique(pose_ids, return_inverse=True)[1]
    features = read_parquet(inp.features, columns=["image", "keypoint", "x", "y", "descriptor"])
    xy = keypoint_xy(features, names, inp.features)
    descriptors = keypoint_descriptors(features, names, inp.features)
    img, kp, cls = class_rows(read_parquet(inp.classes, columns=["image", "keypoint", "class"]),
                              names, inp.classes)
    radius_m = match_radius_m(par["match_radius"], poses)
    log.info("match radius %g m: poses.pairs.match_radius %g x the median neighbour spacing",
             radius_m, par["match_radius"])
    start = time.perf_counter()
    corr = pair_correspondences(
        img, kp, cls, descriptors, pose_index,
        np.c_[np.asarray(poses.column("x")), np.asarray(poses.column("y"))],
        np.asarray(poses.column("yaw_deg")), min_correspondences=par["min_correspondences"],
        max_partners=par["max_partners"], radius_m=radius_m,
        max_yaw_deg=par["match_max_yaw_deg"], ratio=par["match_ratio"],
        threads=snakemake.threads)
    matching = time.perf_counter() - start
    log.info("%d candidate pairs of %d images", len(corr), len(names))
    est = estimate_pairs(corr, xy, camera.K, method=par["method"],
                         threshold_px=par["threshold_px"], confidence=par["confidence"],
                         max_iters=par["max_iterations"], sigma0_px=par["sigma0_px"],
                         homography_ratio=par["homography_ratio"], threads=snakemake.threads)
    seconds = time.perf_counter() - start
    summary = {"candidates": len(corr), "estimated": int(np.count_nonzero(est.weight > 0)),
               "homography_hypotheses": int(np.count_nonzero(est.model == HOMOGRAPHY)),
               "inliers_median": float(np.median(est.inliers)) if len(corr) else None,
               "matches_median": float(np.median(np.diff(corr.ptr))) if len(corr) else None,
               "matching_seconds": matching, "seconds": seconds}
    log.info("%s", summary)
    write_parquet(pairs_table(names, pose_ids, corr, est), out.pairs, stage="poses",
                  params={**par, "match_radius_m": radius_m},
                  inputs={"classes": inp.classes, "features": inp.features, "poses": inp.poses,
                          "camera": inp.camera})
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
