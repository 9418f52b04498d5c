"""Snakemake script of rule poses_colmap_merge: one mapper's poses of every component in one
table (colmap_<mapper>.parquet; ``model`` numbers its models across components) and one summary
(seconds summed over the component jobs, every model listed)."""

import json
from pathlib import Path

import numpy as np

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_poses
from landmarkdb.logs import log
from landmarkdb.poses.tables import poses_table, read_method, read_models


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    method = f"colmap_{snakemake.wildcards.mapper}"
    snap = snakemake.config["pose_graph"]["snap_spacing"]  # only the image names are used here
    names = read_poses(inp.poses, snap).column("image").to_pylist()
    load = lambda path: json.loads(Path(path).read_text())  # noqa: E731
    n = len(names)
    q, c = np.full((n, 4), np.nan), np.full((n, 3), np.nan)
    model = np.full(n, -1, dtype=np.int64)
    models, seconds = [], []
    for k, (table_path, summary_path) in enumerate(zip(inp.models, inp.summaries)):
        table, summary = read_parquet(table_path), load(summary_path)
        qk, ck, reg = read_method(table, names, table_path)  # NaN / False outside the component
        local = read_models(table, names, table_path)
        q[reg], c[reg], model[reg] = qk[reg], ck[reg], local[reg] + len(models)
        models += [{"component": k} | m for m in summary["models"]]
        seconds.append(summary["map_seconds"])
    reg = model >= 0
    summary = {"map_seconds": float(sum(seconds)), "map_seconds_max": max(seconds, default=0.0),
               "registered": int(reg.sum()), "points3D": sum(m["points3D"] for m in models),
               "components": len(seconds), "models": models}
    log.info("%s", summary)
    write_parquet(poses_table(method, names, q, c, reg, model=model), out.poses, stage="poses",
                  params={"mapper": snakemake.wildcards.mapper},
                  inputs={"poses": inp.poses, **{f"component_{k}": p
                                                 for k, p in enumerate(inp.models)}})
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
