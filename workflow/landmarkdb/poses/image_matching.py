"""Descriptor matches between images whose nominal views overlap ([D0] Alg. 6.1 line 4, SPEC §3.1).

The feature classes give correspondences only for the keypoints that survive the classes stage's
exclusions (on the room preset about one keypoint in ten, and none at all for a third of the
images), too few for the pose fit. The thesis's Algorithm 6.1 matches the features of image
pairs directly; we do so for the pairs whose nominal poses (poses.csv) make an overlap likely:
centres within ``radius_m`` and headings within ``max_yaw_deg``. Two keypoints match when each
is the other's nearest neighbour by descriptor distance and both pass Lowe's ratio test (nearest
closer than ``ratio`` times the second nearest, in each direction). The nearest neighbours are
exact (brute force over one BLAS product; ~300 keypoints per image).

``merge`` joins these matches with the class correspondences pair by pair; the classes are
multi-view consistent, so on a conflict (a keypoint matched to two different keypoints) the
class correspondence is kept.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pyarrow as pa
from scipy.spatial import cKDTree
from threadpoolctl import threadpool_limits

from ..dataset import unique_poses
from .motion import Correspondences, class_correspondences, select_pairs
from ..pose_graph import median_spacing


def overlapping_pairs(pose_of_image: np.ndarray, xy: np.ndarray, yaw_deg: np.ndarray, *,
                      radius_m: float, max_yaw_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Image pairs (a < b, sorted) of different poses with nominal centres within ``radius_m``
    and nominal headings within ``max_yaw_deg`` of each other.

    xy (n, 2): nominal position of every image (its pose's); yaw_deg (n,) nominal heading.
    """
    pairs = cKDTree(np.asarray(xy, dtype=np.float64)).query_pairs(radius_m, output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    a, b = pairs.min(axis=1).astype(np.int64), pairs.max(axis=1).astype(np.int64)
    turn = np.abs((np.asarray(yaw_deg)[b] - np.asarray(yaw_deg)[a] + 180.0) % 360.0 - 180.0)
    keep = (pose_of_image[a] != pose_of_image[b]) & (turn <= max_yaw_deg)
    a, b = a[keep], b[keep]
    order = np.lexsort((b, a))
    return a[order], b[order]


def mutual_ratio_matches(da: np.ndarray, db: np.ndarray, ratio: float
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Indices (ia, ib) of mutual nearest neighbours that pass the ratio test both ways.

    da (Na, d), db (Nb, d) descriptors. A side with a single descriptor has no second nearest
    neighbour; its ratio test passes.
    """
    da, db = np.asarray(da, np.float32), np.asarray(db, np.float32)
    d2 = (np.einsum("ij,ij->i", da, da)[:, None] + np.einsum("ij,ij->i", db, db)[None, :]
          - 2.0 * (da @ db.T))
    return _mutual_ratio(d2, ratio)


def _mutual_ratio(d2: np.ndarray, ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Mutual nearest neighbours passing the ratio test both ways, from squared distances."""
    na, nb = d2.shape
    if na == 0 or nb == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    ab, ba = np.argmin(d2, axis=1), np.argmin(d2, axis=0)
    ia = np.flatnonzero(ba[ab] == np.arange(na))
    ib = ab[ia]
    best = np.maximum(d2[ia, ib], 0.0)
    r2 = ratio * ratio
    ok = np.ones(len(ia), dtype=bool)
    if nb > 1:
        row = d2[ia]
        row[np.arange(len(ia)), ib] = np.inf
        ok &= best < r2 * row.min(axis=1)
    if na > 1:
        col = d2[:, ib]
        col[ia, np.arange(len(ia))] = np.inf
        ok &= best < r2 * col.min(axis=0)
    return ia[ok].astype(np.int64), ib[ok].astype(np.int64)


def match_image_pairs(a: np.ndarray, b: np.ndarray, descriptors: list[np.ndarray], ratio: float,
                threads: int = 1) -> Correspondences:
    """Descriptor matches of the image pairs (a[k], b[k]); descriptors[i] (N_i, d) of image i,
    indexed by keypoint. Pairs keep their order, including those without a match.

    The descriptors of all partners of an image are multiplied in one BLAS call, and images are
    spread over ``threads`` threads, each with a single-threaded BLAS: products of this size
    (~300 x 3000) run slower on a multi-threaded BLAS, several times so on a loaded machine.
    """
    a, b = np.asarray(a, np.int64), np.asarray(b, np.int64)
    desc = [np.ascontiguousarray(d, dtype=np.float32) for d in descriptors]
    norms = [np.einsum("ij,ij->i", d, d) for d in desc]
    order = np.argsort(a, kind="stable")
    cuts = np.flatnonzero(np.r_[True, a[order][1:] != a[order][:-1], True]) if len(a) else [0]
    groups = [order[lo:hi] for lo, hi in zip(cuts[:-1], cuts[1:])]

    def one(ks: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        i = int(a[ks[0]])
        partners = b[ks].tolist()
        gram = desc[i] @ np.concatenate([desc[j] for j in partners]).T
        out, offset = [], 0
        for j in partners:
            width = len(desc[j])
            d2 = norms[i][:, None] + norms[j][None, :] - 2.0 * gram[:, offset:offset + width]
            out.append(_mutual_ratio(d2, ratio))
            offset += width
        return out

    found: list[tuple[np.ndarray, np.ndarray]] = [None] * len(a)  # type: ignore[list-item]
    with threadpool_limits(limits=1, user_api="blas"), ThreadPoolExecutor(max(1, threads)) as pool:
        for ks, result in zip(groups, pool.map(one, groups)):
            for k, m in zip(ks.tolist(), result):
                found[k] = m
    return _pack(a, b, found)


def merge(first: Correspondences, second: Correspondences) -> Correspondences:
    """Per image pair the union of both sets of matches (pairs of either, sorted by (a, b)).

    A match of ``second`` whose keypoint in a or in b already has a partner in ``first`` (or in
    an earlier match of ``second``) is dropped, so that every keypoint has at most one partner.
    """
    n = int(max(first.a.max(initial=-1), first.b.max(initial=-1), second.a.max(initial=-1),
                second.b.max(initial=-1))) + 1
    counts = [np.diff(c.ptr) for c in (first, second)]
    pair_key = np.concatenate([np.repeat(c.a * n + c.b, k)
                               for c, k in zip((first, second), counts)])
    ka = np.concatenate([first.keypoint_a, second.keypoint_a]).astype(np.int64)
    kb = np.concatenate([first.keypoint_b, second.keypoint_b]).astype(np.int64)
    keys, pair = np.unique(pair_key, return_inverse=True)
    width = int(max(ka.max(initial=0), kb.max(initial=0))) + 1
    keep = _first_occurrence(pair * width + ka) & _first_occurrence(pair * width + kb)
    pair, ka, kb = pair[keep], ka[keep], kb[keep]
    order = np.argsort(pair, kind="stable")
    ptr = np.searchsorted(pair[order], np.arange(len(keys) + 1))
    return Correspondences(keys // n, keys % n, ptr.astype(np.int64),
                           ka[order].astype(np.int32), kb[order].astype(np.int32))


def _first_occurrence(x: np.ndarray) -> np.ndarray:
    """Mask of the entries of x that are the first occurrence of their value."""
    keep = np.zeros(len(x), dtype=bool)
    keep[np.unique(x, return_index=True)[1]] = True
    return keep


def _pack(a: np.ndarray, b: np.ndarray, found: list[tuple[np.ndarray, np.ndarray]]
          ) -> Correspondences:
    ptr = np.zeros(len(a) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(m[0]) for m in found])
    cat = (lambda i: np.concatenate([m[i] for m in found]).astype(np.int32) if found
           else np.zeros(0, np.int32))
    return Correspondences(a, b, ptr, cat(0), cat(1))


def pair_correspondences(image: np.ndarray, keypoint: np.ndarray, klass: np.ndarray,
                         descriptors: list[np.ndarray], pose_of_image: np.ndarray,
                         xy: np.ndarray, yaw_deg: np.ndarray, *, min_correspondences: int,
                         max_partners: int, radius_m: float, max_yaw_deg: float,
                         ratio: float, threads: int = 1) -> Correspondences:
    """The candidate pairs of the pose fit and their correspondences: class correspondences of
    the pairs sharing >= min_correspondences classes, joined (``merge``) with the descriptor
    matches of the nominally overlapping pairs; of the pairs with >= min_correspondences, each
    image keeps its max_partners best (``motion.select_pairs``).

    image, keypoint, klass: classified keypoints (klass < 0: excluded); descriptors[i] of image
    i by keypoint; pose_of_image, xy (n, 2) nominal position and yaw_deg (n,) nominal heading of
    every image.
    """
    classes = class_correspondences(image, keypoint, klass, pose_of_image, min_correspondences, 0)
    a, b = overlapping_pairs(pose_of_image, xy, yaw_deg, radius_m=radius_m,
                             max_yaw_deg=max_yaw_deg)
    direct = match_image_pairs(a, b, descriptors, ratio, threads)
    return select_pairs(merge(classes, direct), len(pose_of_image), min_correspondences,
                        max_partners)


def match_radius_m(spacings: float, poses: pa.Table) -> float:
    """The descriptor-matching radius in metres: ``spacings`` times the median distance of a pose
    to its nearest other pose (poses.pairs.match_radius; 0 when there is no spacing to scale)."""
    up = unique_poses(poses)
    spacing = median_spacing(np.c_[up["x"], up["y"]])
    return float(spacings * spacing) if np.isfinite(spacing) else 0.0
