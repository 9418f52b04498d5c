"""Snakemake script of rule classes_gather: classes, visibility sets and counts from all match blocks."""

import json

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.classes.gather import GeometryParams, gather_classes
from landmarkdb.classes.tables import (classes_table, feature_image_rows, matches_from_table,
                                       pose_graph, visibility_table)
from landmarkdb.dataset import image_pose_index, read_camera, read_poses
from landmarkdb.classes.equivalence import Matches, visibility_pairs
from landmarkdb.logs import log
from landmarkdb.pose_graph import PositionGraph, graph_provenance


def main(snakemake):
    inp, out, par = snakemake.input, snakemake.output, snakemake.params
    poses = read_poses(inp.poses, par.snap)
    pose_ids, _ = pose_graph(poses, int(par.connectivity), PositionGraph(**par.graph) if par.graph else None)
    camera = read_camera(inp.camera)
    features = read_parquet(inp.features, columns=["image", "keypoint", "x", "y", "size"])
    rows = feature_image_rows(features.column("image").to_numpy(zero_copy_only=False), poses,
                              inp.features)
    feature_pose = image_pose_index(poses)[rows]
    matches = Matches.concatenate([matches_from_table(read_parquet(p)) for p in inp.blocks])
    geo = par.geometry
    classes, counts = gather_classes(features, poses, rows, feature_pose, len(pose_ids), matches, camera,
                                     GeometryParams(**geo))
    if "geometry_check_off" in counts:
        log.warning("%s", counts["geometry_check_off"])
    counts.update(eps=par.eps, tau=par.tau, mutual_matches=len(matches.mutual),
                  one_way_matches=len(matches.one_way))
    for key, value in counts.items():
        log.info("%s: %s", key, value)
    params = {"eps": par.eps, "tau": par.tau, "connectivity": par.connectivity, "geometry": dict(geo),
              "snap_spacing": par.snap, **graph_provenance(par.graph)}
    inputs = {"features": inp.features, "poses": inp.poses, "camera": inp.camera}
    write_parquet(classes_table(features, pose_ids, feature_pose, classes), out.classes,
                  stage="classes", params=params, inputs=inputs)
    pose_index, class_id = visibility_pairs(feature_pose, classes.class_id)
    write_parquet(visibility_table(pose_ids, pose_index, class_id), out.visibility, stage="classes",
                  params=params, inputs=inputs)
    write_text(out.metrics, json.dumps({"classes": counts}, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
