"""Snakemake script of rule points: every retained class triangulated from the fitted poses."""

import json

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import write_parquet, write_text
from landmarkdb.dataset import read_camera
from landmarkdb.localize.points import PointParams, member_inputs, triangulate
from landmarkdb.localize.tables import read_point_inputs
from landmarkdb.logs import log


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    params = PointParams.from_config(snakemake.params.points)
    classes, features, fitted, names = read_point_inputs(inp.classes, inp.features, inp.fitted, inp.poses,
                                                         snakemake.params.snap)
    _, cls, kwargs = member_inputs(classes, features, fitted, names, inp.fitted)
    points = triangulate(read_camera(inp.camera), cls, params=params, **kwargs)
    err = np.asarray(points.table.column("reprojection_error_px"))
    used = np.asarray(points.table.column("members_used"))
    entry = {"classes": int(len(np.unique(cls))), "points": points.table.num_rows,
             "members": int(len(cls)), "members_used": int(points.used.sum()),
             "reprojection_error_px_median": float(np.median(err)) if len(err) else None,
             "members_used_median": float(np.median(used)) if len(used) else None,
             **vars(params)}
    log.info("points: %s", entry)
    write_parquet(points.table, out.points, stage="points", params=vars(params),
                  inputs={k: inp[k] for k in inp.keys()})
    write_text(out.metrics, json.dumps({"points": entry}, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
