"""Retaining only good features (thesis §6.2.2 and §8.3.2; SPEC §3.9).

A class whose visibility area is small, fragmented or ragged passes those defects on to every
region built from it. Per class c with area A_c (poses on the floor grid):

1. drop c if |A_c| < min_poses;
2. keep only the largest connected component K of A_c (``component_connectivity``, SPEC U1);
3. drop c unless K contains a complete ``block`` x ``block`` square of grid poses (SPEC R20);
4. convexity trimming (SPEC R21): remove every pose of K that has no 8-neighbour q with at least
   ``trim_min_neighbours`` of q's own 8 neighbours in K, counted against the untrimmed K in one
   pass. ``trim_include_self`` lets p itself serve as q (SPEC's alternative reading, our default):
   read literally, the rule removes the centre of a lone 3 x 3 block, whose neighbours have at most
   5 of 8 neighbours inside, and so punches holes into the convex shapes it is meant to produce;
5. drop c if nothing is left.

All classes are processed at once as a stack of boolean grid images with scipy.ndimage, whose
structuring elements never connect two classes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

_EIGHT = np.ones((3, 3), bool)
_FOUR = ndimage.generate_binary_structure(2, 1)


@dataclass(frozen=True)
class FilterParams:
    min_poses: int = 16
    component_connectivity: int = 8
    block: int = 3
    trim_min_neighbours: int = 7
    trim_include_self: bool = True


def _planar(structure2d: np.ndarray) -> np.ndarray:
    """A 3-D structuring element acting only within each class's grid image (axis 0 = class)."""
    out = np.zeros((3, *structure2d.shape), bool)
    out[1] = structure2d
    return out


def area_grids(grid_i: np.ndarray, grid_j: np.ndarray, pose_index: np.ndarray, class_index: np.ndarray,
               n_classes: int) -> np.ndarray:
    """(n_classes, ni, nj) boolean images of the visibility areas, from long-form (pose, class)."""
    gi, gj = np.asarray(grid_i) - np.min(grid_i), np.asarray(grid_j) - np.min(grid_j)
    grids = np.zeros((n_classes, gi.max() + 1, gj.max() + 1), bool)
    grids[class_index, gi[pose_index], gj[pose_index]] = True
    return grids


def component_stats(grids: np.ndarray, connectivity: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per class: area (poses), number of connected components, number of holes.

    A hole is a connected set of non-visible grid cells (4-connected, the dual of 8) that does
    not reach the border of the grid.
    """
    area = grids.sum(axis=(1, 2))
    structure = _planar(_EIGHT if connectivity == 8 else _FOUR)
    labels, _ = ndimage.label(grids, structure=structure)
    comps = np.array([len(np.unique(lab[lab > 0])) for lab in labels])
    padded = np.pad(~grids, ((0, 0), (1, 1), (1, 1)), constant_values=True)
    bg, _ = ndimage.label(padded, structure=_planar(_FOUR if connectivity == 8 else _EIGHT))
    holes = np.array([len(np.unique(b[b > 0])) - 1 for b in bg])  # minus the outside
    return area, comps, holes


def largest_component(grids: np.ndarray, connectivity: int) -> np.ndarray:
    """Each class's largest connected component (ties: the one met first in row-major order)."""
    labels, n = ndimage.label(grids, structure=_planar(_EIGHT if connectivity == 8 else _FOUR))
    if n == 0:
        return np.zeros_like(grids)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    sizes[0] = 0
    flat = labels.reshape(len(grids), -1)
    best = np.zeros(len(grids), np.int64)
    for c in range(len(grids)):
        ids = np.unique(flat[c][flat[c] > 0])
        if len(ids):
            best[c] = ids[np.argmax(sizes[ids])]  # argmax keeps the first (lowest label) on ties
    return (labels == best[:, None, None]) & (best[:, None, None] > 0)


def has_block(grids: np.ndarray, block: int) -> np.ndarray:
    """Whether each class's image contains a complete block x block square."""
    square = np.zeros((1, block, block), bool)
    square[0] = True
    return ndimage.binary_erosion(grids, structure=square, border_value=0).any(axis=(1, 2))


def convexity_trim(grids: np.ndarray, min_neighbours: int, include_self: bool) -> np.ndarray:
    """Remove poses with no (8-)neighbour q having >= min_neighbours of its 8 neighbours inside."""
    ring = _EIGHT.copy()
    ring[1, 1] = False
    kernel = np.zeros((1, 3, 3), np.int32)
    kernel[0] = ring
    count = ndimage.convolve(grids.astype(np.int32), kernel, mode="constant", cval=0)
    good = count >= min_neighbours
    reach = _EIGHT if include_self else ring
    near_good = ndimage.binary_dilation(good, structure=_planar(reach))
    return grids & near_good


def filter_areas(grids: np.ndarray, params: FilterParams) -> tuple[np.ndarray, np.ndarray]:
    """Filtered area images and the reason each class was dropped ('' when kept)."""
    reason = np.full(len(grids), "", dtype=object)
    small = grids.sum(axis=(1, 2)) < params.min_poses
    reason[small] = "fewer_poses"
    comp = largest_component(grids & ~small[:, None, None], params.component_connectivity)
    no_block = ~small & ~has_block(comp, params.block)
    reason[no_block] = "no_block"
    comp[no_block] = False
    trimmed = convexity_trim(comp, params.trim_min_neighbours, params.trim_include_self)
    empty = (reason == "") & ~trimmed.any(axis=(1, 2))
    reason[empty] = "trimmed_away"
    return trimmed, reason


def filter_visibility(grid_i: np.ndarray, grid_j: np.ndarray, pose_index: np.ndarray,
                      class_id: np.ndarray, params: FilterParams) -> dict[str, np.ndarray]:
    """Filter long-form visibility (pose_index into the grid arrays, class id per row).

    Returns the kept rows as ``pose_index``/``class`` arrays and per-class statistics before and
    after (area, components, holes) with the drop reason.
    """
    classes, class_index = np.unique(np.asarray(class_id), return_inverse=True)
    grids = area_grids(grid_i, grid_j, pose_index, class_index, len(classes))
    before = component_stats(grids, params.component_connectivity)
    kept, reason = filter_areas(grids, params)
    after = component_stats(kept, params.component_connectivity)
    gi, gj = np.asarray(grid_i) - np.min(grid_i), np.asarray(grid_j) - np.min(grid_j)
    cell_pose = np.full(grids.shape[1:], -1, np.int64)
    cell_pose[gi, gj] = np.arange(len(gi))
    c, i, j = np.nonzero(kept)
    order = np.lexsort((classes[c], cell_pose[i, j]))  # by pose, then class
    return {
        "pose_index": cell_pose[i, j][order],
        "class": classes[c][order],
        "stats_class": classes,
        "area_before": before[0], "components_before": before[1], "holes_before": before[2],
        "area_after": after[0], "components_after": after[1], "holes_after": after[2],
        "reason": reason.astype(str),
    }
