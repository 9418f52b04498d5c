"""Snakemake script of rule query_features: SIFT on the query images, exactly as stage features."""

from pathlib import Path

import pyarrow as pa

from landmarkdb import stage
from landmarkdb.artifacts import checksum, provenance, write_parquet
from landmarkdb.dataset import read_camera, read_gray
from landmarkdb.features import FEATURES_SCHEMA, detect, features_table, sift_detector
from landmarkdb.localize.queries import read_queries
from landmarkdb.logs import log, progress


def main(snakemake):
    inp = snakemake.input
    camera = read_camera(inp.camera)
    queries = read_queries(Path(inp.images).parent)
    detector = sift_detector(snakemake.params.sift)
    tables = []
    for name in progress(queries.images, len(queries.images), "SIFT queries"):
        keypoints, descriptors = detect(detector, read_gray(Path(inp.images) / name, camera))
        tables.append(features_table(name, keypoints, descriptors))
    table = pa.concat_tables(tables) if tables else FEATURES_SCHEMA.empty_table()
    record = provenance("features", dict(snakemake.params.sift), {"camera": inp.camera})
    record["inputs"].update({f"images/{n}": {"path": str(Path(inp.images) / n),
                                             "sha256": checksum(Path(inp.images) / n)}
                             for n in queries.images})
    log.info("%d query images, %d keypoints", len(queries.images), table.num_rows)
    write_parquet(table, snakemake.output[0], stage="features", params={}, record=record)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
