"""Query descriptors to database descriptors: OpenCV brute-force 2-NN and Lowe's ratio test.

Brute force (``cv2.BFMatcher``, L2) is exact and deterministic; it needs no index, so a subset
of the database (one region and its neighbours, the on-line mode) costs only its own size.
A database may hold several descriptors of one point (``descriptors="members"``). When the two
nearest descriptors belong to the same point, the match is not ambiguous and is kept without the
ratio test. Each query image keeps at most one match per point (the nearest): one image sees a
scene point once.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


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


def match(query: np.ndarray, database: np.ndarray, descriptor_point: np.ndarray,
          ratio: float) -> Matches:
    """Matches of ``query`` (n, 128) to ``database`` (m, 128) descriptors, at most one per point."""
    q = np.ascontiguousarray(query, dtype=np.float32)
    d = np.ascontiguousarray(database, dtype=np.float32)
    if len(q) == 0 or len(d) == 0:
        return _empty()
    if len(d) == 1:
        return unique_per_point(Matches(np.arange(len(q), dtype=np.int64), np.zeros(len(q), np.int64),
                                        np.linalg.norm(q - d[0], axis=1).astype(np.float32)),
                                descriptor_point)
    knn = cv2.BFMatcher(cv2.NORM_L2).knnMatch(q, d, k=2)
    best = np.array([[m[0].queryIdx, m[0].trainIdx, m[1].trainIdx] for m in knn], dtype=np.int64)
    dist = np.array([[m[0].distance, m[1].distance] for m in knn], dtype=np.float32)
    same_point = descriptor_point[best[:, 1]] == descriptor_point[best[:, 2]]
    keep = same_point | (dist[:, 0] < ratio * dist[:, 1])
    return unique_per_point(Matches(best[keep, 0], best[keep, 1], dist[keep, 0]), descriptor_point)


def unique_per_point(m: Matches, descriptor_point: np.ndarray) -> Matches:
    """The nearest match per database point (ties: lower keypoint index), in keypoint order."""
    if len(m) == 0:
        return m
    point = descriptor_point[m.descriptor]
    order = np.lexsort((m.keypoint, m.distance, point))
    first = order[np.r_[True, np.diff(point[order]) != 0]]
    first = first[np.argsort(m.keypoint[first], kind="stable")]
    return Matches(m.keypoint[first], m.descriptor[first], m.distance[first])
