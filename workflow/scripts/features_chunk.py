"""Snakemake script of rule features_chunk: SIFT on one contiguous chunk of a dataset's images."""

from pathlib import Path

import cv2
import pyarrow as pa

from landmarkdb import stage
from landmarkdb.artifacts import checksum, provenance, write_parquet
from landmarkdb.dataset import has_grid_indices, probe_image, read_dataset, read_gray
from landmarkdb.pose_graph import PositionGraph, position_graph_settings
from landmarkdb.features import FEATURES_SCHEMA, chunk_members, detect, features_table, sift_detector
from landmarkdb.logs import log, progress


def main(snakemake):
    inp = snakemake.input
    cv2.setNumThreads(1)  # parallelism comes from the chunk jobs
    # Every chunk validates the whole dataset (and fully checks its own image files) before any
    # SIFT. The pose graph (connectivity, snap spacing) is read for the checks only: it does not
    # shape the features, so it is no param (a param would rerun SIFT whenever it changes).
    graph = snakemake.config["pose_graph"]
    gridded = (Path(inp.poses).is_file() and has_grid_indices(inp.poses)) or graph["snap_spacing"] is not None
    position = position_graph_settings(graph, gridded)
    poses, camera = read_dataset(inp.poses, inp.camera, inp.images, int(graph["connectivity"]),
                                 graph["snap_spacing"], PositionGraph(**position) if position else None,
                                 graph.get("max_grid_offset"))
    names = poses.column("image").to_pylist()
    chunk = int(snakemake.wildcards.chunk)
    members = chunk_members(len(names), int(snakemake.params.chunks), chunk)
    for i in members:
        probe_image(Path(inp.images) / names[i], camera)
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
