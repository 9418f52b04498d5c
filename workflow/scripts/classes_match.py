"""Snakemake script of rule classes_match: nearest-neighbour tau-matches of one block of pose pairs."""

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet
from landmarkdb.classes.match import MatchParams, match_block
from landmarkdb.classes.tables import matches_table
from landmarkdb.dataset import read_poses
from landmarkdb.features import FEATURES_SCHEMA
from landmarkdb.pose_graph import PositionGraph, graph_provenance


def main(snakemake):
    inp, par = snakemake.input, snakemake.params
    block = int(snakemake.wildcards.block)
    params = MatchParams(int(par.eps), float(par.tau), int(par.blocks), int(par.connectivity),
                         PositionGraph(**par.graph) if par.graph else None)
    matches = match_block(read_poses(inp.poses, par.snap),
                          read_parquet(inp.features, ["image", "descriptor"], FEATURES_SCHEMA), params, block,
                          poses_source=inp.poses, features_source=inp.features)
    write_parquet(matches_table(matches), snakemake.output[0], stage="classes_match",
                  params={"eps": par.eps, "tau": par.tau, "blocks": par.blocks, "block": block,
                          "connectivity": par.connectivity, "snap_spacing": par.snap,
                          **graph_provenance(par.graph)},
                  inputs={"features": inp.features, "poses": inp.poses})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
