"""Snakemake script of rule points_truth: class purity before and after the refinement of rule
points (members whose ray misses the point under the fitted poses dropped), scored against the
rendered truth exactly as rule classes_truth scores the classes."""

import json

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_text
from landmarkdb.classes.truth import Tolerances, score_dataset
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.localize.points import PointParams, refined_class_ids
from landmarkdb.localize.tables import read_point_inputs
from landmarkdb.logs import log
from landmarkdb.render.scene import load_scene

KEYS = ("purity", "purity_min16_poses", "purity_majority", "impure_classes", "wrong_image_features",
        "truth_classes_evaluated", "pairwise_precision", "pairwise_recall")


def main(snakemake):
    inp, par = snakemake.input, snakemake.params
    classes, features, fitted, names = read_point_inputs(inp.classes, inp.features, inp.fitted, inp.poses,
                                                         par.snap)
    camera = read_camera(inp.camera)
    before, after = refined_class_ids(camera, classes, features, fitted, names,
                                      PointParams.from_config(par.points), inp.fitted)
    scores = score_dataset(load_scene(inp.scene), camera, read_parquet(inp.cameras), read_poses(inp.poses, par.snap),
                           features, {"classes": before, "points": after}, Tolerances.from_config(par.truth),
                           int(par.eps), int(par.connectivity), features_source=inp.features,
                           cameras_source=inp.cameras)
    scores = {name: {k: s[k] for k in KEYS} for name, s in scores.items()}
    for name, s in scores.items():
        log.info("%s: %s", name, s)
    write_text(snakemake.output.metrics, json.dumps({"points_truth": scores}, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
