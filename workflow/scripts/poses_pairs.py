"""Snakemake script of rule poses_pairs: candidate image pairs and their robust relative motion."""

import json

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.logs import log
from landmarkdb.poses.motion import HOMOGRAPHY
from landmarkdb.poses.pairs import PairParams, compute_pairs
from landmarkdb.poses.tables import pairs_table


def main(snakemake):
    inp, out, par = snakemake.input, snakemake.output, snakemake.params.pairs
    poses = read_poses(inp.poses, snakemake.config["pose_graph"]["snap_spacing"])
    features = read_parquet(inp.features, columns=["image", "keypoint", "x", "y", "descriptor"])
    classes = read_parquet(inp.classes, columns=["image", "keypoint", "class"])
    pairs = compute_pairs(poses, read_camera(inp.camera), features, classes, PairParams(**par),
                          snakemake.threads, sources=(inp.features, inp.classes))
    corr, est = pairs.corr, pairs.est
    summary = {"candidates": len(corr), "estimated": int(np.count_nonzero(est.weight > 0)),
               "homography_hypotheses": int(np.count_nonzero(est.model == HOMOGRAPHY)),
               "inliers_median": float(np.median(est.inliers)) if len(corr) else None,
               "matches_median": float(np.median(np.diff(corr.ptr))) if len(corr) else None,
               "matching_seconds": pairs.matching_seconds, "seconds": pairs.seconds}
    log.info("%s", summary)
    names, pose_ids = poses.column("image").to_pylist(), np.asarray(poses.column("pose"))
    write_parquet(pairs_table(names, pose_ids, corr, est), out.pairs, stage="poses",
                  params={**par, "match_radius_m": pairs.radius_m},
                  inputs={"classes": inp.classes, "features": inp.features, "poses": inp.poses,
                          "camera": inp.camera})
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
