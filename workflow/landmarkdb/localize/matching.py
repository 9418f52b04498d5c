"""Query descriptors to database descriptors: OpenCV 2-NN and Lowe's ratio test.

Small descriptor sets (up to ``exact_max``: a region and its neighbours in the on-line mode, most
region databases) are searched exactly with ``cv2.batchDistance`` (L2, K = 2: the same neighbours
as ``cv2.BFMatcher.knnMatch`` without a Python object per match, half its time on 60 descriptors). Larger ones use a FLANN
randomized kd-tree forest (``cv2.flann_Index``), built once per database: under load on this
2-core machine brute force took 1.9-3.2 s for 300 query descriptors against 33,000, FLANN 0.09 s
(``checks`` 64). FLANN draws its trees from OpenCV's global RNG; seeding it (``cv2.setRNGSeed``)
right before each build makes the index, and so every match, reproducible (checked: two builds in
one process and two processes gave identical neighbours).

A database may hold several descriptors of one point (``descriptors="members"``). When the two
nearest descriptors belong to the same point, the match is not ambiguous and is kept without the
ratio test. Each query image keeps at most one match per point (the nearest): one image sees a
scene point once.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

_FLANN_KDTREE = 1
_FLANN_TREES = 4
_FLANN_SEED = 0


@dataclass(frozen=True)
class Matches:
    """Ratio-test matches of one query image: keypoint index, database descriptor row, distance."""

    keypoint: np.ndarray  # (n,) int64
    descriptor: np.ndarray  # (n,) int64
    distance: np.ndarray  # (n,) float32

    def __len__(self) -> int:
        return len(self.keypoint)


def _empty() -> Matches:
    return Matches(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.float32))


class DescriptorIndex:
    """2-NN search over one database's descriptors (exact, or FLANN above ``exact_max``)."""

    def __init__(self, descriptors: np.ndarray, descriptor_point: np.ndarray):
        self.descriptors = np.ascontiguousarray(descriptors, dtype=np.float32)
        self.descriptor_point = np.asarray(descriptor_point, np.int64)
        self._flann = None

    def _two_nearest(self, q: np.ndarray, exact_max: int, checks: int
                     ) -> tuple[np.ndarray, np.ndarray]:
        """(indices (n, 2), L2 distances (n, 2)) of each query's two nearest descriptors."""
        if len(self.descriptors) <= exact_max:
            dist, idx = cv2.batchDistance(q, self.descriptors, cv2.CV_32F, normType=cv2.NORM_L2, K=2)
            return idx.astype(np.int64), dist.astype(np.float32)
        if self._flann is None:
            cv2.setRNGSeed(_FLANN_SEED)
            self._flann = cv2.flann_Index(self.descriptors, {"algorithm": _FLANN_KDTREE,
                                                             "trees": _FLANN_TREES})
        idx, sq = self._flann.knnSearch(q, 2, params={"checks": int(checks)})
        return idx.astype(np.int64), np.sqrt(np.maximum(sq, 0)).astype(np.float32)

    def match(self, query: np.ndarray, ratio: float, exact_max: int = 20000, checks: int = 64
              ) -> Matches:
        """Ratio-test matches of ``query`` (n, 128), at most one per database point."""
        q = np.ascontiguousarray(query, dtype=np.float32)
        d = self.descriptors
        if len(q) == 0 or len(d) == 0:
            return _empty()
        if len(d) == 1:
            m = Matches(np.arange(len(q), dtype=np.int64), np.zeros(len(q), np.int64),
                        np.linalg.norm(q - d[0], axis=1).astype(np.float32))
            return unique_per_point(m, self.descriptor_point)
        idx, dist = self._two_nearest(q, exact_max, checks)
        point = self.descriptor_point
        keep = (point[idx[:, 0]] == point[idx[:, 1]]) | (dist[:, 0] < ratio * dist[:, 1])
        m = Matches(np.flatnonzero(keep).astype(np.int64), idx[keep, 0], dist[keep, 0])
        return unique_per_point(m, point)


def match(query: np.ndarray, database: np.ndarray, descriptor_point: np.ndarray,
          ratio: float) -> Matches:
    """Exact ratio-test matches of ``query`` to ``database`` descriptors, at most one per point."""
    return DescriptorIndex(database, descriptor_point).match(query, ratio, exact_max=len(database))


def unique_per_point(m: Matches, descriptor_point: np.ndarray) -> Matches:
    """The nearest match per database point (ties: lower keypoint index), in keypoint order."""
    if len(m) == 0:
        return m
    point = descriptor_point[m.descriptor]
    order = np.lexsort((m.keypoint, m.distance, point))
    first = order[np.r_[True, np.diff(point[order]) != 0]]
    first = first[np.argsort(m.keypoint[first], kind="stable")]
    return Matches(m.keypoint[first], m.descriptor[first], m.distance[first])
