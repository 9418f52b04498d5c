"""Snakemake script of rule localize_metrics: the "localization" metrics fragment from every
per-query table of the localize stage and the query set's truth (localize.metrics)."""

import json
from pathlib import Path

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, read_provenance, read_seconds, write_text
from landmarkdb.localize.metrics import localization_metrics
from landmarkdb.localize.queries import read_queries
from landmarkdb.dataset import read_poses, unique_poses
from landmarkdb.logs import log
from landmarkdb.pose_graph import median_spacing


def main(snakemake):
    queries = read_queries(snakemake.params.queries)
    tables, databases = {}, {}
    for path in snakemake.input.tables:
        name = Path(path).stem
        table = read_parquet(path)
        col = {c: table.column(c).to_numpy(zero_copy_only=False) for c in table.column_names}
        col["seconds"] = np.asarray(read_seconds(path, table.num_rows))
        col["cpu_seconds"] = np.asarray(read_seconds(path, table.num_rows, "cpu_seconds"))
        tables[name], databases[name] = col, read_provenance(path)["database"]
    spacing = None
    if snakemake.params.graph is not None:  # a capture: recall also at thresholds scaled to it
        poses = unique_poses(read_poses(snakemake.input.poses, snakemake.params.snap))
        spacing = median_spacing(np.c_[poses["x"], poses["y"]])
    fragment = localization_metrics(tables, databases, queries, spacing)
    log.info("aims: %s", fragment["aims"])
    write_text(snakemake.output.metrics,
               json.dumps({"localization": fragment}, indent=1, sort_keys=True, allow_nan=False) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
