"""Snakemake script of rule classes_match: nearest-neighbour tau-matches of one block of pose pairs."""

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_parquet
from landmarkdb.classes.tables import descriptor_matrix, feature_poses, matches_table, pose_graph
from landmarkdb.dataset import check_pose_graph, read_poses
from landmarkdb.features import FEATURES_SCHEMA
from landmarkdb.classes.equivalence import match_class_pairs, pair_cost, pose_offsets, split_pairs
from landmarkdb.logs import log, progress
from landmarkdb.pose_graph import PositionGraph, graph_provenance, pairs_within


def main(snakemake):
    inp, par = snakemake.input, snakemake.params
    block = int(snakemake.wildcards.block)
    poses = read_poses(inp.poses, par.snap)
    graph = PositionGraph(**par.graph) if par.graph else None
    check_pose_graph(poses, int(par.connectivity), inp.poses, graph)
    pose_ids, adjacency = pose_graph(poses, int(par.connectivity), graph)
    features = read_parquet(inp.features, ["image", "descriptor"], FEATURES_SCHEMA)
    descriptors = descriptor_matrix(features, inp.features)
    feature_pose = feature_poses(features.column("image").to_numpy(zero_copy_only=False), poses,
                                 inp.features)
    pairs = pairs_within(adjacency, int(par.eps))
    _, offsets = pose_offsets(feature_pose, len(pose_ids))
    mine = pairs[split_pairs(pairs, pair_cost(pairs, offsets), int(par.blocks))[block]]
    log.info("block %d/%d: %d of %d pose pairs within eps=%d; %d features over %d poses",
             block, par.blocks, len(mine), len(pairs), par.eps, len(descriptors), len(pose_ids))
    matches = match_class_pairs(descriptors, feature_pose, len(pose_ids), mine, float(par.tau),
                                progress=lambda it: progress(it, len(mine), f"match block {block}"))
    log.info("block %d: %d mutual and %d one-way tau-matches", block, len(matches.mutual),
             len(matches.one_way))
    write_parquet(matches_table(matches), snakemake.output[0], stage="classes_match",
                  params={"eps": par.eps, "tau": par.tau, "blocks": par.blocks, "block": block,
                          "connectivity": par.connectivity, "snap_spacing": par.snap,
                          **graph_provenance(par.graph)},
                  inputs={"features": inp.features, "poses": inp.poses})


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
