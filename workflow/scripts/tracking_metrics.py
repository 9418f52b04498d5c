"""Snakemake script of rule tracking_metrics: the "tracking" metrics fragment (per method, over the
trajectories, and per trajectory) from every per-frame table of the tracking stage."""

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, read_provenance, read_seconds, write_text
from landmarkdb.tracking import FrameScores, ProtocolParams, summarize


def main(snakemake):
    params = ProtocolParams(**snakemake.params.tracking["protocol"])
    runs, databases = defaultdict(dict), {}
    for path in snakemake.input.tables:
        method, trajectory = Path(path).stem.rsplit("_", 1)
        t = read_parquet(path)
        after = np.asarray(t.column("after_kidnap"))
        runs[method][trajectory] = FrameScores(
            np.asarray(t.column("position_error_m")), np.asarray(t.column("heading_error_deg")),
            np.asarray(read_seconds(path, t.num_rows)), np.asarray(t.column("matches")),
            int(np.argmax(after)) if after.any() else None)
        databases[method] = read_provenance(path).get("database")
    out = {}
    for method, by_trajectory in sorted(runs.items()):
        out[method] = {"database": databases[method],
                       **summarize([by_trajectory[k] for k in sorted(by_trajectory)], params),
                       "trajectories": {k: summarize([v], params) for k, v in sorted(by_trajectory.items())}}
    fragment = {"tracking": {"protocol": snakemake.params.tracking["protocol"], "methods": out}}
    write_text(snakemake.output.metrics, json.dumps(fragment, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
