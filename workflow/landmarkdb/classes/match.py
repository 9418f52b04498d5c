"""The classes stage's match step composed: the tau-matches of one block of the pose pairs within
eps hops, the blocks balanced by their matching cost (``equivalence.split_pairs``)."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

from ..dataset import check_pose_graph
from ..logs import log, progress
from ..pose_graph import PositionGraph, pairs_within
from .equivalence import Matches, match_class_pairs, pair_cost, pose_offsets, split_pairs
from .tables import descriptor_matrix, feature_poses, pose_graph


@dataclass(frozen=True)
class MatchParams:
    """config.yaml ``classes`` (eps, tau, blocks) and the pose graph it matches over."""

    eps: int                          # pose pairs up to this graph distance (hops)
    tau: float                        # largest descriptor distance of a match
    blocks: int                       # blocks the pose pairs are cut into
    connectivity: int                 # grid connectivity of the pose graph
    graph: PositionGraph | None = None  # the position graph of a dataset without a grid


def match_block(poses: pa.Table, features: pa.Table, params: MatchParams, block: int, *,
                poses_source: str = "poses.csv", features_source: str = "features.parquet") -> Matches:
    """The tau-matches of block ``block`` of the pose pairs within ``eps`` (features: image and
    descriptor columns, every image in ``poses``)."""
    check_pose_graph(poses, params.connectivity, poses_source, params.graph)
    pose_ids, adjacency = pose_graph(poses, params.connectivity, params.graph)
    descriptors = descriptor_matrix(features, features_source)
    feature_pose = feature_poses(features.column("image").to_numpy(zero_copy_only=False), poses, features_source)
    pairs = pairs_within(adjacency, params.eps)
    _, offsets = pose_offsets(feature_pose, len(pose_ids))
    mine = pairs[split_pairs(pairs, pair_cost(pairs, offsets), params.blocks)[block]]
    log.info("block %d/%d: %d of %d pose pairs within eps=%d; %d features over %d poses",
             block, params.blocks, len(mine), len(pairs), params.eps, len(descriptors), len(pose_ids))
    matches = match_class_pairs(descriptors, feature_pose, len(pose_ids), mine, params.tau,
                                progress=lambda it: progress(it, len(mine), f"match block {block}"))
    log.info("block %d: %d mutual and %d one-way tau-matches", block, len(matches.mutual), len(matches.one_way))
    return matches
