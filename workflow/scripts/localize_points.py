"""Snakemake script of rule points: every retained class triangulated from the fitted poses."""

import json

from landmarkdb import stage
from landmarkdb.artifacts import write_parquet, write_text
from landmarkdb.dataset import read_camera
from landmarkdb.localize.points import PointParams, triangulate_dataset
from landmarkdb.localize.tables import read_point_inputs
from landmarkdb.logs import log


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    params = PointParams.from_config(snakemake.params.points)
    classes, features, fitted, names = read_point_inputs(inp.classes, inp.features, inp.fitted, inp.poses,
                                                         snakemake.params.snap)
    points, summary = triangulate_dataset(read_camera(inp.camera), classes, features, fitted, names, params,
                                          inp.fitted)
    log.info("points: %s", summary)
    write_parquet(points.table, out.points, stage="points", params=vars(params),
                  inputs={k: inp[k] for k in inp.keys()})
    write_text(out.metrics, json.dumps({"points": summary}, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
