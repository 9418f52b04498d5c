"""The ε-MORDP → 0-MORDP reduction (SPEC §1.6, [D0] Theorems 4.1 and 4.2).

* :func:`shrink_visibility` (SHRINK_VIS): F̃_v = ∩_{w ∈ N_ε(v)} F_w.
* :func:`expand_regions` (EXPAND_REGION): R' = ∪_{v ∈ R} N_ε(v).
* :func:`shrink_regions` (SHRINK_REGION): R̃ = {v ∈ R : N_ε(v) ⊆ R}.

All three are computed as ε one-step operations (intersection with the neighbours' sets,
dilation, erosion), which is exact on any graph because N_{ρ+1}(v) = ∪_{u ∈ N_1(v)} N_ρ(u); balls
are truncated at the border of G (the thesis's footnote). A 0-solution {R_i, L_i} of the shrunken
instance expands to an ε-overlapping solution of the original one with the same landmarks:
L_i ⊆ ∩_{v ∈ R_i} F̃_v = common(R'_i) (Lemma 4.3), and expansion keeps regions connected because
every ball is connected and contains its centre.
SHRINK_REGION can disconnect a region with a thin neck (SPEC [U2]); it is used here only to test
ε-coverage (a pose is ε-covered iff it lies in the shrunken version of some region).
"""

from __future__ import annotations

import numpy as np

from ..world import World
from . import _kernels
from .incidence import canonical_adjacency, canonical_visibility, flatten, pattern_csr, unflatten
from .params import check_eps


def _graph(world: World) -> tuple[np.ndarray, np.ndarray]:
    adj = canonical_adjacency(world)
    return adj.indptr.astype(np.int64), adj.indices.astype(np.int32, copy=False)


def shrink_visibility(world: World, eps: int) -> World:
    """The reduced instance ⟨G, F, {F̃_v}⟩: each pose keeps what its whole ε-ball sees."""
    eps = check_eps(eps)
    if eps == 0:
        return world
    adj_ptr, adj_idx = _graph(world)
    vis = canonical_visibility(world)
    ptr, idx = vis.indptr.astype(np.int64), vis.indices.astype(np.int32, copy=False)
    for _ in range(eps):
        ptr, idx = _kernels.shrink_once(ptr, idx, adj_ptr, adj_idx)
    return World(world.adjacency, pattern_csr(ptr, idx, vis.shape), world.positions)


def expand_regions(world: World, regions: list[np.ndarray], eps: int) -> list[np.ndarray]:
    """EXPAND_REGION of each region (sorted int64 arrays)."""
    eps = check_eps(eps)
    if eps == 0 or not regions:
        return [np.asarray(r, dtype=np.int64) for r in regions]
    adj_ptr, adj_idx = _graph(world)
    ptr, flat = flatten(regions)
    out_ptr, out = _kernels.dilate_regions(ptr, flat, eps, adj_ptr, adj_idx, world.n_poses)
    return [np.sort(r) for r in unflatten(out_ptr, out)]


def shrink_regions(world: World, regions: list[np.ndarray], eps: int) -> list[np.ndarray]:
    """SHRINK_REGION of each region (sorted int64 arrays, possibly empty or disconnected)."""
    eps = check_eps(eps)
    regions = [np.unique(np.asarray(r, dtype=np.int64)) for r in regions]
    if eps == 0 or not regions:
        return regions
    adj_ptr, adj_idx = _graph(world)
    ptr, flat = flatten(regions)
    return unflatten(*_kernels.erode_regions(ptr, flat, eps, adj_ptr, adj_idx, world.n_poses))


def eps_covered(world: World, regions: list[np.ndarray], eps: int) -> np.ndarray:
    """Boolean mask of the poses v with N_ε(v) inside at least one region."""
    mask = np.zeros(world.n_poses, dtype=bool)
    if regions:
        inner = shrink_regions(world, regions, eps)
        mask[np.concatenate(inner).astype(np.int64)] = True
    return mask
