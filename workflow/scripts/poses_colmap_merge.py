"""Snakemake script of rule poses_colmap_merge: one mapper's poses of every component in one
table (colmap_<mapper>.parquet; ``model`` numbers its models across components) and one summary
(seconds summed over the component jobs, every model listed)."""

import json
from pathlib import Path

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet, write_text
from landmarkdb.dataset import read_poses
from landmarkdb.logs import log
from landmarkdb.poses.colmap import merge_components
from landmarkdb.poses.tables import poses_table


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    method = f"colmap_{snakemake.wildcards.mapper}"
    snap = snakemake.config["pose_graph"]["snap_spacing"]  # only the image names are used here
    names = read_poses(inp.poses, snap).column("image").to_pylist()
    load = lambda path: json.loads(Path(path).read_text())  # noqa: E731
    q, c, reg, model, summary = merge_components(
        names, [(read_parquet(t), load(s), t) for t, s in zip(inp.models, inp.summaries)])
    log.info("%s", summary)
    write_parquet(poses_table(method, names, q, c, reg, model=model), out.poses, stage="poses",
                  params={"mapper": snakemake.wildcards.mapper},
                  inputs={"poses": inp.poses, **{f"component_{k}": p
                                                 for k, p in enumerate(inp.models)}})
    write_text(out.summary, json.dumps(summary, indent=2, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
