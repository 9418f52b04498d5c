"""Snakemake script of rule features_gather: concatenate the SIFT chunks into features.parquet."""

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, read_provenance, write_parquet
from landmarkdb.dataset import read_poses
from landmarkdb.features import gather_chunks, keypoints_per_image
from landmarkdb.logs import log


def main(snakemake):
    inp = snakemake.input
    table, record = gather_chunks([(p, read_parquet(p), read_provenance(p)) for p in inp.chunks])
    snap = snakemake.config["pose_graph"]["snap_spacing"]  # only the image names are used here
    counts = keypoints_per_image(table, read_poses(inp.poses, snap).column("image").to_pylist())
    log.info("%d keypoints in %d images: mean %.1f, min %d, max %d per image; %d images without any",
             table.num_rows, len(counts), counts.mean(), counts.min(), counts.max(),
             int((counts == 0).sum()))
    write_parquet(table, snakemake.output[0], stage="features", params={}, record=record)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
