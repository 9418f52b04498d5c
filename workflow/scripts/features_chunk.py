"""Snakemake script of rule features_chunk: SIFT on one contiguous chunk of a dataset's images."""

from pathlib import Path

import cv2

from landmarkdb import stage
from landmarkdb.artifacts import write_parquet
from landmarkdb.dataset import read_configured_dataset
from landmarkdb.features import chunk_members, sift_images
from landmarkdb.logs import log


def main(snakemake):
    inp = snakemake.input
    cv2.setNumThreads(1)  # parallelism comes from the chunk jobs
    # Every chunk validates the whole dataset (and fully checks its own image files) before any
    # SIFT (sift_images checks its own image files first). The pose graph section is read for the checks only: it does not shape the features,
    # so it is no param (a param would rerun SIFT whenever it changes).
    poses, camera = read_configured_dataset(inp.poses, inp.camera, inp.images, snakemake.config["pose_graph"])
    chunk = int(snakemake.wildcards.chunk)
    names = poses.column("image").to_pylist()
    names = [names[i] for i in chunk_members(len(names), int(snakemake.params.chunks), chunk)]
    table = sift_images(inp.images, names, camera, snakemake.params.sift, f"SIFT chunk {chunk}")
    log.info("chunk %d: %d images, %d keypoints", chunk, len(names), table.num_rows)
    images = {f"images/{name}": Path(inp.images) / name for name in names}
    write_parquet(table, snakemake.output[0], stage="features", params=dict(snakemake.params.sift),
                  inputs={"poses": inp.poses, "camera": inp.camera, **images})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
