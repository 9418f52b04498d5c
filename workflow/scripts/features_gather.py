"""Snakemake script of rule features_gather: concatenate the SIFT chunks into features.parquet."""

import numpy as np
import pyarrow as pa

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, read_provenance, write_parquet
from landmarkdb.dataset import read_poses
from landmarkdb.logs import log


def main(snakemake):
    tables, inputs = [], {}
    first = None
    for path in snakemake.input.chunks:
        rec = read_provenance(path)
        if first is None:
            first = rec
        elif rec["params"] != first["params"] or rec["versions"] != first["versions"]:
            raise RuntimeError(f"{path}: made with other parameters or versions than the other chunks")
        inputs.update(rec["inputs"])
        tables.append(read_parquet(path))
    table = pa.concat_tables(tables)
    record = {**first, "inputs": dict(sorted(inputs.items()))}
    snap = snakemake.config["pose_graph"]["snap_spacing"]  # only the image names are used here
    names = read_poses(snakemake.input.poses, snap).column("image").to_pylist()
    per_image = dict(zip(*np.unique(table.column("image").to_numpy(zero_copy_only=False),
                                    return_counts=True)))
    counts = np.array([per_image.get(n, 0) for n in names])
    log.info("%d keypoints in %d images: mean %.1f, min %d, max %d per image; %d images without any",
             table.num_rows, len(counts), counts.mean(), counts.min(), counts.max(),
             int((counts == 0).sum()))
    write_parquet(table, snakemake.output[0], stage="features", params={}, record=record)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
