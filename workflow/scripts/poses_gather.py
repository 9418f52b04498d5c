"""Snakemake script of rule poses_gather: poses.parquet (every method) and the poses metrics."""

import json

import pyarrow as pa

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_poses
from landmarkdb.logs import log
from landmarkdb.poses.metrics import COLMAP_METHODS, OPTIONAL, poses_metrics
from landmarkdb.poses.tables import (poses_table, read_method, read_models, read_reason,
                                     read_truth)


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    snap = snakemake.config["pose_graph"]["snap_spacing"]  # only the image names are used here
    names = read_poses(inp.poses, snap).column("image").to_pylist()
    colmap = [m for m in COLMAP_METHODS if m in inp.keys()]  # config poses.colmap.mappers
    present = ["ours", *colmap, *(m for m in OPTIONAL if m in inp.keys())]
    tables = {m: read_parquet(inp[m]) for m in present}
    methods = {m: read_method(tables[m], names, inp[m]) for m in present}
    models = {m: read_models(tables[m], names, inp[m]) for m in present}
    if "truth" in inp.keys():
        methods["truth"] = read_truth(read_parquet(inp.truth), names, inp.truth)
    load = lambda path: json.loads(open(path).read())  # noqa: E731
    timings = {"pairs": load(inp.pairs), "colmap_database": load(inp.database),
               "ours": load(inp.ours_summary)} | {m: load(inp[f"{m}_summary"]) for m in colmap}
    if "ours_refined" in methods:
        timings["ours_refined"] = load(inp.ours_refined_summary)
    metrics = poses_metrics(methods, timings, {m: models[m] for m in colmap})
    for method, m in metrics.items():
        log.info("%s: %s", method, m)
    table = pa.concat_tables([poses_table(m, names, *methods[m],
                                          read_reason(tables[m], names, inp[m])
                                          if m in tables else None, models.get(m))
                              for m in methods])
    # the table's inputs; the JSON summaries feed only the metrics (and hold timings, which
    # would make the provenance, and so the file, differ from run to run)
    write_parquet(table, out.poses, stage="poses", params={},
                  inputs={k: inp[k] for k in ("poses", *methods)})
    write_text(out.metrics, json.dumps({"poses": metrics}, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
