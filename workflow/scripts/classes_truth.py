"""Snakemake script of rule classes_truth: score the feature classes against the rendered truth."""

import json

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_text
from landmarkdb.classes.tables import class_ids
from landmarkdb.classes.truth import Tolerances, score_dataset
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.logs import log
from landmarkdb.pose_graph import PositionGraph
from landmarkdb.render.scene import load_scene


def main(snakemake):
    inp, par = snakemake.input, snakemake.params
    features = read_parquet(inp.features, columns=["image", "keypoint", "x", "y", "size", "angle"])
    ids = class_ids(read_parquet(inp.classes, columns=["image", "keypoint", "class"]), features, inp.classes)
    scores = score_dataset(load_scene(inp.scene), read_camera(inp.camera), read_parquet(inp.cameras),
                           read_poses(inp.poses, par.snap), features, {"classes": ids},
                           Tolerances.from_config(par.truth), int(par.eps), int(par.connectivity),
                           PositionGraph(**par.graph) if par.graph else None, features_source=inp.features,
                           cameras_source=inp.cameras)["classes"]
    for key, value in scores.items():
        log.info("%s: %s", key, value)
    write_text(snakemake.output.metrics, json.dumps({"classes": scores}, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
