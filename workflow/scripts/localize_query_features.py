"""Snakemake script of rules query_features and trajectory_features: SIFT on the query (or
trajectory) images, exactly as stage features, after checking that none is a database image."""

from pathlib import Path

from landmarkdb import stage
from landmarkdb.artifacts import write_parquet
from landmarkdb.dataset import read_camera
from landmarkdb.features import sift_images
from landmarkdb.localize.queries import check_not_in_database, read_queries
from landmarkdb.logs import log


def main(snakemake):
    inp = snakemake.input
    names = read_queries(Path(inp.images).parent).images
    check_not_in_database(inp.images, names, inp.database)
    table = sift_images(inp.images, names, read_camera(inp.camera), snakemake.params.sift, "SIFT queries")
    log.info("%d query images, %d keypoints", len(names), table.num_rows)
    images = {f"images/{name}": Path(inp.images) / name for name in names}
    write_parquet(table, snakemake.output[0], stage="features", params=dict(snakemake.params.sift),
                  inputs={"camera": inp.camera, **images})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
