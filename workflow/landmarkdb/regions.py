"""Region decomposition of an image dataset: its filtered visibility as a World, and back.

The features of the world are the retained (filtered) classes; column c of the visibility matrix
is ``classes[c]``. Decompositions are reported in long form, one row per (region, pose), each row
carrying the region's k landmark classes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import scipy.sparse as sp

from .decomposition import check_decomposition, coverage, decompose, largest_hole
from .pose_graph import PositionGraph, pose_adjacency
from .world import Decomposition, World

REGIONS_SCHEMA = pa.schema([
    ("region", pa.int32()),
    ("pose", pa.int32()),
    ("features", pa.list_(pa.int32())),  # the region's k landmark classes
])


def visibility_world(adjacency: sp.csr_array, positions: np.ndarray, pose_index: np.ndarray,
                     class_id: np.ndarray) -> tuple[World, np.ndarray]:
    """(World over all poses of the pose graph ``adjacency``, class id of each feature column)."""
    classes, column = np.unique(np.asarray(class_id), return_inverse=True)
    n = adjacency.shape[0]
    vis = sp.csr_array((np.ones(len(column), bool), (np.asarray(pose_index), column)),
                       shape=(n, len(classes)), dtype=bool)
    return World(adjacency, vis, positions), classes


def regions_table(dec: Decomposition, pose_ids: np.ndarray, classes: np.ndarray) -> pa.Table:
    """Long-form table of a decomposition in dataset ids (pose ids and class ids)."""
    region = np.repeat(np.arange(len(dec.regions)), [len(r) for r in dec.regions])
    poses = np.concatenate(dec.regions) if dec.regions else np.zeros(0, np.int64)
    feats = [classes[f].astype(np.int32).tolist() for f in dec.features]
    return pa.table({
        "region": pa.array(region.astype(np.int32)),
        "pose": pa.array(pose_ids[poses].astype(np.int32)),
        "features": pa.array([feats[r] for r in region], pa.list_(pa.int32())),
    }, schema=REGIONS_SCHEMA)


def regions_summary(world: World, dec: Decomposition, algorithm: str, k: int, eps: int, delta: int,
                    holes: str = "bounded") -> dict:
    """The decomposition's entry of metrics.json (``holes``: the hole mode; "holes" counts the
    listed holes, "largest_hole" the poses of the largest connected uncovered patch)."""
    sizes = [len(r) for r in dec.regions]
    used = np.unique(np.concatenate(dec.features)) if dec.features else np.zeros(0)
    return {
        "algorithm": algorithm, "k": k, "eps": eps, "delta": delta,
        "regions": len(dec.regions),
        "coverage": coverage(world, dec, k, eps),
        "mean_region_poses": float(np.mean(sizes)) if sizes else None,
        "features_used": int(len(used)),
        "holes": len(dec.holes),
        "hole_mode": holes,
        "largest_hole": largest_hole(world, dec, k, eps),
    }


@dataclass(frozen=True)
class RegionParams:
    """What a setting's decomposition reads besides its algorithm, k and eps (config.yaml
    ``regions`` and the pose graph)."""

    delta: int
    holes: str
    seed: int
    phi: float
    connectivity: int
    graph: PositionGraph | None  # a dataset without a grid: the position graph


def dataset_world(poses: dict[str, np.ndarray], pose_index: np.ndarray, class_id: np.ndarray,
                  connectivity: int, graph: PositionGraph | None = None) -> tuple[World, np.ndarray]:
    """:func:`visibility_world` of a dataset: ``poses`` as ``dataset.unique_poses`` gives them
    (their graph: the grid of ``connectivity``, or the position graph ``graph``),
    ``pose_index``/``class_id`` the visibility rows."""
    xy = np.c_[poses["x"], poses["y"]]
    adjacency = pose_adjacency(poses["grid_i"], poses["grid_j"], xy, connectivity, graph)
    return visibility_world(adjacency, xy, pose_index, class_id)


def decompose_dataset(poses: dict[str, np.ndarray], pose_index: np.ndarray, class_id: np.ndarray,
                      algorithm: str, k: int, eps: int, params: RegionParams
                      ) -> tuple[World, np.ndarray, Decomposition]:
    """The decomposition of one setting of a dataset's filtered visibility: ``poses`` as
    ``dataset.unique_poses`` gives them, ``pose_index``/``class_id`` the visibility rows. Returns
    the world, the class id of each of its feature columns and the checked decomposition; an
    invalid one is a RuntimeError."""
    world, classes = dataset_world(poses, pose_index, class_id, params.connectivity, params.graph)
    dec = decompose(world, algorithm, k, eps, params.delta, np.random.default_rng(params.seed), params.phi,
                    params.holes)
    problems = check_decomposition(world, dec, k, eps, params.delta, params.holes)
    if problems:
        raise RuntimeError(f"{algorithm} produced an invalid decomposition: {problems[:3]}")
    return world, classes, dec
