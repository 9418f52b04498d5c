"""A simulated world as one long-form Arrow table, and back, exactly.

One row per visible (pose, feature) pair, plus one row with a null feature for each pose that sees
nothing, so every pose appears. Pose columns repeat on each of its rows: position (x, y) in metres,
grid indices (grid_i, grid_j) and ``links``, a bitmask of the pose-graph edges to its forward grid
neighbours (bit b: offset LINK_OFFSETS[b]); with grid indices it restores the adjacency, including
moves a wall blocks. The feature count (features nobody sees have no row) is in schema metadata.
"""

from __future__ import annotations

import json

import numpy as np
import pyarrow as pa
import scipy.sparse as sp

from ..errors import InputError
from ..world import World
from .generate import WorldGeometry

LINK_OFFSETS = ((1, 0), (0, 1), (1, 1), (1, -1))
META_KEY = b"landmarkdb.world"
SCHEMA = pa.schema([
    ("pose", pa.int32()), ("feature", pa.int32()), ("x", pa.float64()), ("y", pa.float64()),
    ("grid_i", pa.int32()), ("grid_j", pa.int32()), ("links", pa.uint8()),
])


def _cell_index(ij: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A dense grid -> pose lookup (-1 = no pose) with a spare border, and the shifted indices."""
    g = ij - ij.min(axis=0) + 1
    cell = np.full(tuple(g.max(axis=0) + 2), -1, dtype=np.int64)
    cell[g[:, 0], g[:, 1]] = np.arange(len(ij))
    return cell, g


def _links(adjacency: sp.csr_array, ij: np.ndarray) -> np.ndarray:
    """Per-pose bitmask of edges to forward grid neighbours; error if an edge is not a grid move."""
    if len(ij) == 0:
        return np.zeros(0, dtype=np.uint8)
    cell, g = _cell_index(ij)
    links = np.zeros(len(ij), dtype=np.uint8)
    found = 0
    for bit, (di, dj) in enumerate(LINK_OFFSETS):
        q = cell[g[:, 0] + di, g[:, 1] + dj]
        has = q >= 0
        edge = np.zeros(len(ij), dtype=bool)
        edge[has] = adjacency[np.flatnonzero(has), q[has]].astype(bool)
        links[edge] |= np.uint8(1 << bit)
        found += int(edge.sum())
    if 2 * found != adjacency.nnz:
        raise ValueError("the pose graph has edges that are not moves between grid neighbours")
    return links


def world_to_table(world: World, geometry: WorldGeometry) -> pa.Table:
    """Long-form visibility table of a simulated world (see module docstring)."""
    ij = np.asarray(geometry.grid_ij, dtype=np.int64)
    if world.positions is None or len(ij) != world.n_poses:
        raise ValueError("world and geometry disagree: need positions and one grid index per pose")
    vis = sp.csr_array(world.visibility)
    vis.sort_indices()
    per_pose = np.diff(vis.indptr)
    rows = np.maximum(per_pose, 1)
    pose = np.repeat(np.arange(world.n_poses), rows)
    feature = np.full(len(pose), -1, dtype=np.int64)
    first = np.r_[0, np.cumsum(rows)[:-1]]
    seen = np.ones(len(pose), dtype=bool)
    seen[first[per_pose == 0]] = False
    feature[seen] = vis.indices
    links = _links(sp.csr_array(world.adjacency), ij)
    table = pa.table({
        "pose": pa.array(pose, pa.int32()),
        "feature": pa.array(feature, pa.int32(), mask=~seen),
        "x": pa.array(world.positions[pose, 0], pa.float64()),
        "y": pa.array(world.positions[pose, 1], pa.float64()),
        "grid_i": pa.array(ij[pose, 0], pa.int32()),
        "grid_j": pa.array(ij[pose, 1], pa.int32()),
        "links": pa.array(links[pose], pa.uint8()),
    }, schema=SCHEMA)
    return table.replace_schema_metadata({META_KEY: json.dumps({"n_features": world.n_features}).encode()})


def world_from_table(table: pa.Table, source: str = "world table") -> tuple[World, np.ndarray]:
    """The World and its (n_poses, 2) grid indices from :func:`world_to_table`'s table.

    Bad input (missing columns or metadata, poses not numbered 0..n-1, inconsistent pose rows) is an
    InputError naming ``source``.
    """
    missing = [c for c in SCHEMA.names if c not in table.column_names]
    if missing:
        raise InputError(source, f"missing column(s) {', '.join(missing)}")
    meta = table.schema.metadata or {}
    if META_KEY not in meta:
        raise InputError(source, f"no '{META_KEY.decode()}' schema metadata (feature count)")
    n_features = int(json.loads(meta[META_KEY])["n_features"])
    if table.column("pose").null_count:
        raise InputError(source, "column 'pose' has nulls")
    pose = table.column("pose").to_numpy().astype(np.int64)
    order = np.argsort(pose, kind="stable")
    pose = pose[order]
    starts = np.flatnonzero(np.r_[True, pose[1:] != pose[:-1]])
    n = len(starts)
    if n and not np.array_equal(pose[starts], np.arange(n)):
        raise InputError(source, "poses must be numbered 0..n-1 without gaps")
    cols = {c: table.column(c).to_numpy(zero_copy_only=False)[order] for c in ("x", "y", "grid_i", "grid_j", "links")}
    for c, v in cols.items():
        if not np.array_equal(v, np.repeat(v[starts], np.diff(np.r_[starts, len(pose)]))):
            raise InputError(source, f"column '{c}' differs between rows of the same pose")
    feat_col = table.column("feature")
    seen = ~np.asarray(feat_col.is_null().to_numpy(zero_copy_only=False))[order]
    feature = feat_col.fill_null(0).to_numpy().astype(np.int64)[order]
    if seen.any() and (feature[seen].min() < 0 or feature[seen].max() >= n_features):
        raise InputError(source, f"feature ids must lie in [0, {n_features})")
    vis = sp.csr_array((np.ones(int(seen.sum()), dtype=bool), (pose[seen], feature[seen])),
                       shape=(n, n_features), dtype=bool)
    ij = np.column_stack([cols["grid_i"][starts], cols["grid_j"][starts]]).astype(np.int64)
    links = cols["links"][starts].astype(np.uint8)
    rows, nbrs = [], []
    if n:
        cell, g = _cell_index(ij)
        for bit, (di, dj) in enumerate(LINK_OFFSETS):
            has = (links >> bit) & 1 == 1
            q = cell[g[has, 0] + di, g[has, 1] + dj]
            if (q < 0).any():
                raise InputError(source, f"'links' bit {bit} points to a grid cell without a pose")
            rows.append(np.flatnonzero(has))
            nbrs.append(q)
    r = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    c = np.concatenate(nbrs) if nbrs else np.zeros(0, dtype=np.int64)
    adj = sp.csr_array((np.ones(2 * len(r), dtype=bool), (np.r_[r, c], np.r_[c, r])), shape=(n, n), dtype=bool)
    positions = np.column_stack([cols["x"][starts], cols["y"][starts]]).astype(np.float64)
    return World(adjacency=adj, visibility=vis, positions=positions), ij
