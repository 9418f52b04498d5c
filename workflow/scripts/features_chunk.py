"""Snakemake script of rule features_chunk: SIFT on one contiguous chunk of a dataset's images."""

from pathlib import Path

import cv2
import pyarrow as pa

from landmarkdb import stage
from landmarkdb.artifacts import checksum, provenance, write_parquet
from landmarkdb.dataset import check_images, read_camera, read_gray, read_poses
from landmarkdb.features import FEATURES_SCHEMA, chunk_members, detect, features_table, sift_detector
from landmarkdb.logs import log, progress


def main(snakemake):
    inp = snakemake.input
    cv2.setNumThreads(1)  # parallelism comes from the chunk jobs
    poses = read_poses(inp.poses)
    camera = read_camera(inp.camera)
    check_images(poses, inp.images, inp.poses)
    names = poses.column("image").to_pylist()
    chunk = int(snakemake.wildcards.chunk)
    members = chunk_members(len(names), int(snakemake.params.chunks), chunk)
    detector = sift_detector(snakemake.params.sift)
    tables, inputs = [], {"poses": inp.poses, "camera": inp.camera}
    for i in progress(members, len(members), f"SIFT chunk {chunk}"):
        path = Path(inp.images) / names[i]
        keypoints, descriptors = detect(detector, read_gray(path, camera))
        tables.append(features_table(names[i], keypoints, descriptors))
    table = pa.concat_tables(tables) if tables else FEATURES_SCHEMA.empty_table()
    record = provenance("features", dict(snakemake.params.sift), inputs)
    record["inputs"].update({f"images/{names[i]}": {"path": str(Path(inp.images) / names[i]),
                                                    "sha256": checksum(Path(inp.images) / names[i])}
                             for i in members})
    log.info("chunk %d: %d images, %d keypoints", chunk, len(members), table.num_rows)
    write_parquet(table, snakemake.output[0], stage="features", params={}, record=record)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
