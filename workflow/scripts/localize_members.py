"""Snakemake script of rule localize_members: the retained class members with their keypoints and
descriptors, the one table every localize job builds its databases from (so that no job reads
the whole features.parquet)."""

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet
from landmarkdb.landmarks import observations
from landmarkdb.logs import log


def main(snakemake):
    inp = snakemake.input
    table = observations(read_parquet(inp.classes, ["image", "keypoint", "pose", "class"]),
                         read_parquet(inp.features, ["image", "keypoint", "x", "y", "descriptor"]))
    log.info("%d retained class members", table.num_rows)
    write_parquet(table, snakemake.output[0], stage="localize", params={},
                  inputs={"classes": inp.classes, "features": inp.features})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
