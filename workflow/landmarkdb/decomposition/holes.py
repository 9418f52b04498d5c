"""Holes: the connected patches of k-coverable poses that no region ε-covers, and bounding them.

A robot inside a hole cannot localise, so what matters is the size of each *connected* patch of
uncovered k-coverable poses (a component of G[V_k \\ covered]). Two hole modes (``HOLE_MODES``):

* ``"bounded"`` (the guarantee): every such component has at most δ poses. Each algorithm runs
  with the thesis's rule at δ; then :func:`bound_holes` repairs: while a component has > δ poses it
  adds the region covering most of their poses, and prunes: it drops regions while every component
  stays ≤ δ, fewest uniquely covered poses first (the bound inside the removal loop). Starting
  from a complete cover (δ = 0) instead was measured on tuning worlds 900–903 of each setting
  (``benchmarks/holes.py``, δ 3 and 9): within -4.3 % to +4.4 % for the six algorithms (rule start
  fewer in 22, more in 21, equal in 5 of 48), 5–13 % more regions for SC+LS, whose δ-aware local
  search the complete start throws away.
* ``"thesis"`` ([D0] §5.5, SPEC §2.7): ACCEPT rejects a region that newly covers ≤ δ poses. This
  bounds each *rejected candidate's* group, not a hole: groups adjoin into patches of any size
  (20-pose holes at δ = 2 on a path). Kept, clearly named, so Table 8.2 is reproducible.

Both operate on the reduced 0-instance (SPEC §1.8); a component of the original instance's holes
after EXPAND_REGION lies inside one of the reduced instance's (expansion only covers more), so the
bound carries over. :func:`hole_components` measures the original instance.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..world import Decomposition, World
from . import _kernels
from .incidence import Incidence, canonical_visibility, components
from .ours import _beam, _workspace
from .reduction import eps_covered, shrink_visibility

HOLE_MODES = ("bounded", "thesis")


def check_holes(holes: object) -> str:
    """The hole mode, one of ``HOLE_MODES``."""
    if holes not in HOLE_MODES:
        raise InputError("holes", f"must be one of {', '.join(HOLE_MODES)}, got {holes!r}")
    return str(holes)


def uncovered_mask(world: World, regions: list[np.ndarray], k: int, eps: int) -> np.ndarray:
    """k-coverable poses (|F̃_v| ≥ k) with no ε-ball inside a region."""
    need = np.diff(canonical_visibility(shrink_visibility(world, eps)).indptr) >= k
    return need & ~eps_covered(world, list(regions), eps)


def hole_components(world: World, regions: list[np.ndarray], k: int, eps: int = 0
                    ) -> list[np.ndarray]:
    """Connected components of G[uncovered k-coverable poses], each sorted, by smallest pose."""
    return components(Incidence.from_world(world),
                      np.flatnonzero(uncovered_mask(world, regions, k, eps)))


def largest_hole(world: World, decomposition: Decomposition, k: int, eps: int = 0) -> int:
    """Poses of the largest hole component (0 for a complete cover)."""
    return max((len(c) for c in hole_components(world, decomposition.regions, k, eps)), default=0)


def bound_holes(world: World, decomposition: Decomposition, k: int, delta: int,
                rng: np.random.Generator, beam: int = 5) -> Decomposition:
    """A decomposition of the 0-instance ``world`` whose holes all have ≤ δ poses (module
    docstring): repair components > δ, then drop regions while the bound holds.

    Repair: while some component has > δ poses, add the region covering most of their poses (the
    unseeded beam search of ``ours``: a connected component of a k-feature area). Every pose of a
    component is k-coverable, so each step covers ≥ 1 of them and the loop ends.
    """
    inc = Incidence.from_world(world)
    n = inc.n_poses
    need = inc.degrees >= k
    regions = [np.asarray(r, dtype=np.int64) for r in decomposition.regions]
    features = [np.asarray(f, dtype=np.int64) for f in decomposition.features]
    arrays = (inc.adj_ptr, inc.adj_idx, inc.vis_ptr, inc.vis_idx, inc.feat_ptr, inc.feat_idx)
    key = rng.permutation(inc.n_features)
    ws = _workspace(n, inc.n_features, k, beam)
    weight = np.ones(n, dtype=np.float64)
    while True:
        covered = np.zeros(n, dtype=bool)
        for r in regions:
            covered[r] = True
        big = [c for c in components(inc, np.flatnonzero(need & ~covered)) if len(c) > delta]
        if not big:
            break
        target = np.zeros(n, dtype=bool)
        target[np.concatenate(big)] = True
        cnt_t = np.bincount(inc.vis_idx[np.repeat(target, inc.degrees)],
                            minlength=inc.n_features).astype(np.float64)
        best, landmarks, found = _beam(-1, k, beam, arrays, target, weight, cnt_t, key, ws)
        regions.append(np.asarray(found[best], dtype=np.int64))
        features.append(np.sort(landmarks[best]).astype(np.int64))
    keep = _prune(regions, need, delta, inc)
    regions = [r for r, kept in zip(regions, keep) if kept]
    features = [f for f, kept in zip(features, keep) if kept]
    covered = np.zeros(n, dtype=bool)
    for r in regions:
        covered[r] = True
    return Decomposition(regions, features, components(inc, np.flatnonzero(need & ~covered)), [])


def _prune(regions: list[np.ndarray], need: np.ndarray, delta: int, inc: Incidence) -> np.ndarray:
    """Keep-mask: visit the regions by fewest uniquely covered k-coverable poses (ties: smaller,
    then later-added) and drop each one whose removal leaves every hole component ≤ δ."""
    n = inc.n_poses
    cover = np.zeros(n, dtype=np.int64)
    for r in regions:
        cover[r] += 1
    unique = [int((need[r] & (cover[r] == 1)).sum()) for r in regions]
    order = sorted(range(len(regions)), key=lambda i: (unique[i], len(regions[i]), -i))
    keep = np.ones(len(regions), dtype=bool)
    mark = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int32)
    stamp = 0
    for i in order:
        r = regions[i]
        opened = r[need[r] & (cover[r] == 1)]
        if len(opened) > delta:
            continue
        if len(opened):  # every hole is ≤ δ before, so a larger one now contains ``opened``
            open_ = need & (cover == 0)
            open_[opened] = True
            starts = _kernels.label_components(np.flatnonzero(open_).astype(np.int32),
                                               inc.adj_ptr, inc.adj_idx, mark, stamp, queue)
            stamp += 2
            if np.diff(starts).max() > delta:
                continue
        cover[r] -= 1
        keep[i] = False
    return keep

