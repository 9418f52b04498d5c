"""Snakemake script of rule points_truth: class purity before and after the refinement of rule
points (members whose ray misses the point under the fitted poses dropped), scored against the
rendered truth exactly as rule classes_truth scores the classes."""

import json
import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_text
from landmarkdb.render.capture import camera_pose
from landmarkdb.classes.tables import feature_poses, pose_graph
from landmarkdb.classes.truth import Tolerances, evaluate, keypoint_truth, true_pairs
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.localize.points import PointParams, member_inputs, triangulate
from landmarkdb.localize.tables import read_point_inputs
from landmarkdb.logs import log
from landmarkdb.pose_graph import graph_distances
from landmarkdb.render.scene import load_scene

KEYS = ("purity", "purity_min16_poses", "purity_majority", "impure_classes", "wrong_image_features",
        "truth_classes_evaluated", "pairwise_precision", "pairwise_recall")


def main(snakemake):
    inp, par = snakemake.input, snakemake.params
    classes, features, fitted, names = read_point_inputs(inp.classes, inp.features, inp.fitted, inp.poses,
                                                         par.snap)
    camera = read_camera(inp.camera)
    rows, cls, kwargs = member_inputs(classes, features, fitted, names, inp.fitted)
    points = triangulate(camera, cls, params=PointParams.from_config(par.points), **kwargs)
    before = classes.column("class").fill_null(-1).to_numpy().astype(np.int64)
    after = np.full_like(before, -1)
    after[rows[points.used]] = before[rows[points.used]]

    poses = read_poses(inp.poses, par.snap)
    _, adjacency = pose_graph(poses, int(par.connectivity))
    image = features.column("image").to_numpy(zero_copy_only=False)
    feature_pose = feature_poses(image, poses, inp.features)
    cameras = read_parquet(inp.cameras)
    cam_poses = {name: camera_pose(cameras, row) for row, name in enumerate(cameras.column("image").to_pylist())}
    uv = np.c_[features.column("x"), features.column("y")]
    truth = keypoint_truth(load_scene(inp.scene), camera, image, uv, np.asarray(features.column("size")),
                           cam_poses)
    angle, tol, eps = np.asarray(features.column("angle")), Tolerances.from_config(par.truth), int(par.eps)
    same = true_pairs(truth, angle, feature_pose, graph_distances(adjacency, limit=eps), eps, tol)
    scores = {}
    for name, class_id in (("classes", before), ("points", after)):
        s = evaluate(truth, angle, feature_pose, class_id, same, tol)
        scores[name] = {k: s[k] for k in KEYS}
        log.info("%s: %s", name, scores[name])
    write_text(snakemake.output.metrics, json.dumps({"points_truth": scores}, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
