"""Compact arrays of a world for the numba kernels, and reusable set primitives on them.

:class:`Incidence` holds the pose graph and the visibility relation in both directions (pose →
features, CSR; feature → poses, CSC), all rows sorted. It is built once per algorithm run; the
primitives below (``area``, ``common_features``, ``components``) are what candidate-region
generators (e.g. an exact MILP over components of k-feature intersections) need.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import InputError
from ..world import World
from . import _kernels


@dataclass(frozen=True)
class Incidence:
    """Pose graph and visibility of a world as int64 ``*_ptr`` / int32 ``*_idx`` CSR arrays.

    adj_*:  neighbours of each pose.  vis_*: F_v for each pose.  feat_*: A_f for each feature.
    """

    adj_ptr: np.ndarray
    adj_idx: np.ndarray
    vis_ptr: np.ndarray
    vis_idx: np.ndarray
    feat_ptr: np.ndarray
    feat_idx: np.ndarray

    @property
    def n_poses(self) -> int:
        return len(self.adj_ptr) - 1

    @property
    def n_features(self) -> int:
        return len(self.feat_ptr) - 1

    @property
    def degrees(self) -> np.ndarray:
        """|F_v| for every pose."""
        return np.diff(self.vis_ptr)

    @property
    def area_sizes(self) -> np.ndarray:
        """|A_f| for every feature."""
        return np.diff(self.feat_ptr)

    @classmethod
    def from_world(cls, world: World) -> Incidence:
        adj = canonical_adjacency(world)
        vis = canonical_visibility(world)
        vis_ptr, vis_idx = vis.indptr.astype(np.int64), vis.indices.astype(np.int32, copy=False)
        feat_ptr, feat_idx = _kernels.transpose(vis_ptr, vis_idx, vis.shape[1])
        return cls(adj.indptr.astype(np.int64), adj.indices.astype(np.int32, copy=False),
                   vis_ptr, vis_idx, feat_ptr, feat_idx)


def canonical_adjacency(world: World) -> sp.csr_array:
    """The adjacency as a sorted, duplicate-free CSR; InputError unless square and symmetric."""
    adj = world.adjacency
    if not sp.issparse(adj):
        raise InputError("world.adjacency", f"must be a scipy sparse array, not {type(adj).__name__}")
    adj = sp.csr_array(adj, dtype=bool)
    if adj.nnz and not adj.data.all():
        adj.eliminate_zeros()
    if not adj.has_canonical_format:
        adj = adj.copy()
        adj.sum_duplicates()
    if (adj != adj.T).nnz:
        raise InputError("world.adjacency", "must be symmetric (an undirected pose graph)")
    return adj


def canonical_visibility(world: World) -> sp.csr_array:
    """The visibility as a sorted, duplicate-free boolean CSR (no copy when already so)."""
    vis = world.visibility
    if not sp.issparse(vis):
        raise InputError("world.visibility", f"must be a scipy sparse array, not {type(vis).__name__}")
    if vis.dtype != bool or vis.format != "csr":
        vis = sp.csr_array(vis, dtype=bool)
    if vis.nnz and not vis.data.all():
        vis = vis.copy()
        vis.eliminate_zeros()
    if not vis.has_canonical_format:
        vis = vis.copy()
        vis.sum_duplicates()
    return vis


def pattern_csr(ptr: np.ndarray, idx: np.ndarray, shape: tuple[int, int]) -> sp.csr_array:
    """A boolean CSR from sorted rows, with int32 index arrays whenever they fit.

    (scipy upcasts ``indices`` to the dtype of ``indptr``; at 10^8 entries that copy costs GBs.)
    """
    if len(idx) < np.iinfo(np.int32).max and max(shape) < np.iinfo(np.int32).max:
        ptr, idx = ptr.astype(np.int32), idx.astype(np.int32, copy=False)
    out = sp.csr_array((np.ones(len(idx), dtype=bool), idx, ptr), shape=shape)
    out.has_sorted_indices = True
    return out


def as_features(features: np.ndarray | list[int], n_features: int) -> np.ndarray:
    """Validated int32 feature ids."""
    f = np.asarray(features, dtype=np.int64)
    if f.ndim != 1 or len(f) == 0 or f.min() < 0 or f.max() >= n_features:
        raise InputError("features", f"must be a non-empty list of ids in [0, {n_features})")
    return f.astype(np.int32)


def as_poses(poses: np.ndarray | list[int], n_poses: int) -> np.ndarray:
    """Validated, sorted, duplicate-free int32 pose ids."""
    p = np.unique(np.asarray(poses, dtype=np.int64))
    if p.ndim != 1 or (len(p) and (p[0] < 0 or p[-1] >= n_poses)):
        raise InputError("poses", f"must be pose ids in [0, {n_poses})")
    return p.astype(np.int32)


def area(inc: Incidence, features: np.ndarray | list[int]) -> np.ndarray:
    """Sorted poses that see all ``features``: the intersection of their visibility areas."""
    f = as_features(features, inc.n_features)
    poses = _kernels.area_of(f, inc.feat_ptr, inc.feat_idx, inc.vis_ptr, inc.vis_idx)
    return poses.astype(np.int64)


def common_features(inc: Incidence, poses: np.ndarray | list[int]) -> np.ndarray:
    """common(R): sorted features seen from every pose of ``poses`` (all features if empty)."""
    p = as_poses(poses, inc.n_poses)
    if len(p) == 0:
        return np.arange(inc.n_features, dtype=np.int64)
    return _kernels.common_of(p, inc.vis_ptr, inc.vis_idx).astype(np.int64)


def components(inc: Incidence, poses: np.ndarray | list[int]) -> list[np.ndarray]:
    """Connected components of G[poses], each sorted, in order of their smallest pose."""
    p = as_poses(poses, inc.n_poses)
    mark = np.full(inc.n_poses, -1, dtype=np.int64)
    queue = np.empty(inc.n_poses, dtype=np.int32)
    starts = _kernels.label_components(p, inc.adj_ptr, inc.adj_idx, mark, 0, queue)
    return [np.sort(queue[a:b]).astype(np.int64) for a, b in zip(starts[:-1], starts[1:])]


def flatten(regions: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """A list of int arrays as (ptr int64[d+1], values int32) for the kernels."""
    sizes = np.fromiter((len(r) for r in regions), dtype=np.int64, count=len(regions))
    ptr = np.zeros(len(regions) + 1, dtype=np.int64)
    np.cumsum(sizes, out=ptr[1:])
    flat = np.concatenate(regions).astype(np.int32) if regions else np.empty(0, np.int32)
    return ptr, flat


def unflatten(ptr: np.ndarray, flat: np.ndarray) -> list[np.ndarray]:
    """Inverse of :func:`flatten`, as int64 arrays."""
    return [flat[a:b].astype(np.int64) for a, b in zip(ptr[:-1], ptr[1:])]
