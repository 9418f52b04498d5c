"""Snakemake script of rule tracking_metrics: the "tracking" metrics fragment (per method, over the
trajectories, and per trajectory) from every per-frame table of the tracking stage."""

import json
from pathlib import Path

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, read_provenance, read_seconds, write_text
from landmarkdb.tracking.tables import tracking_metrics


def read_track(path):
    table = read_parquet(path)
    return Path(path).stem, table, read_seconds(path, table.num_rows), read_provenance(path).get("database")


def main(snakemake):
    fragment = tracking_metrics([read_track(p) for p in snakemake.input.tables],
                                snakemake.params.tracking["protocol"])
    write_text(snakemake.output.metrics, json.dumps(fragment, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
