"""Snakemake script of rule classes_truth: score the feature classes against the rendered truth."""

import json

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_text
from landmarkdb.render.capture import camera_pose
from landmarkdb.classes.tables import feature_poses, pose_graph
from landmarkdb.classes.truth import Tolerances, evaluate, keypoint_truth, true_pairs
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.errors import InputError
from landmarkdb.logs import log
from landmarkdb.pose_graph import PositionGraph, graph_distances
from landmarkdb.render.scene import load_scene


def main(snakemake):
    inp, par = snakemake.input, snakemake.params
    poses = read_poses(inp.poses, par.snap)
    _, adjacency = pose_graph(poses, int(par.connectivity), PositionGraph(**par.graph) if par.graph else None)
    features = read_parquet(inp.features, columns=["image", "keypoint", "x", "y", "size", "angle"])
    classes = read_parquet(inp.classes, columns=["image", "keypoint", "class"])
    if not (classes.column("image").equals(features.column("image"))
            and classes.column("keypoint").equals(features.column("keypoint"))):
        raise InputError(inp.classes, "rows do not match features.parquet (rerun the classes stage)")
    cameras = read_parquet(inp.cameras)
    names = cameras.column("image").to_pylist()
    image = features.column("image").to_numpy(zero_copy_only=False)
    feature_pose = feature_poses(image, poses, inp.features)
    cam_poses = {name: camera_pose(cameras, row) for row, name in enumerate(names)}
    missing = set(np.unique(image)) - set(cam_poses)
    if missing:
        raise InputError(inp.cameras, f"no true camera for {len(missing)} image(s), e.g. {min(missing)!r}")
    uv = np.c_[features.column("x"), features.column("y")]
    truth = keypoint_truth(load_scene(inp.scene), read_camera(inp.camera), image, uv,
                           np.asarray(features.column("size")), cam_poses)
    class_id = classes.column("class").fill_null(-1).to_numpy().astype(np.int64)
    angle, tol, eps = np.asarray(features.column("angle")), Tolerances.from_config(par.truth), int(par.eps)
    same = true_pairs(truth, angle, feature_pose, graph_distances(adjacency, limit=eps), eps, tol)
    scores = evaluate(truth, angle, feature_pose, class_id, same, tol)
    for key, value in scores.items():
        log.info("%s: %s", key, value)
    write_text(snakemake.output.metrics, json.dumps({"classes": scores}, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
