"""The pairs step of the poses stage: candidate image pairs and their robust relative motion.

:func:`compute_pairs` composes the step once, for the rule ``poses_pairs`` and the benchmarks:
correspondences (feature classes plus descriptor matches between overlapping nominal views,
:mod:`.image_matching`), then each pair's essential or homography hypotheses (:mod:`.motion`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from ..camera import Camera
from ..dataset import image_pose_index
from ..logs import log
from .image_matching import match_radius_m, pair_correspondences
from .motion import Correspondences, PairEstimates, estimate_pairs
from .tables import class_rows, keypoint_descriptors, keypoint_xy


@dataclass(frozen=True)
class PairParams:
    """``poses.pairs`` of config.yaml (meanings and units are documented there)."""

    min_correspondences: int
    max_partners: int
    match_radius: float
    match_max_yaw_deg: float
    match_ratio: float
    method: str
    threshold_px: float
    confidence: float
    max_iterations: int
    sigma0_px: float
    homography_ratio: float


@dataclass(frozen=True)
class Pairs:
    """Candidate pairs with their correspondences and motion hypotheses, and what it took."""

    corr: Correspondences
    est: PairEstimates
    radius_m: float  # descriptor-matching radius between nominal positions (m)
    matching_seconds: float  # wall time of the correspondences
    seconds: float  # wall time of the whole step


def compute_pairs(poses: pa.Table, camera: Camera, features: pa.Table, classes: pa.Table,
                  params: PairParams, threads: int, sources: tuple[str, str] = ("features", "classes")
                  ) -> Pairs:
    """The pairs of the images of ``poses`` (poses.csv order) from their features and classes.

    ``features`` needs image, keypoint, x, y, descriptor; ``classes`` image, keypoint, class;
    ``sources`` name the two inputs in error messages.
    """
    names = poses.column("image").to_pylist()
    pose_index = image_pose_index(poses)
    xy = keypoint_xy(features, names, sources[0])
    descriptors = keypoint_descriptors(features, names, sources[0])
    img, kp, cls = class_rows(classes, names, sources[1])
    radius_m = match_radius_m(params.match_radius, poses)
    log.info("match radius %g m: poses.pairs.match_radius %g x the median neighbour spacing",
             radius_m, params.match_radius)
    start = time.perf_counter()
    corr = pair_correspondences(
        img, kp, cls, descriptors, pose_index,
        np.c_[np.asarray(poses.column("x")), np.asarray(poses.column("y"))],
        np.asarray(poses.column("yaw_deg")), min_correspondences=params.min_correspondences,
        max_partners=params.max_partners, radius_m=radius_m,
        max_yaw_deg=params.match_max_yaw_deg, ratio=params.match_ratio, threads=threads)
    matching = time.perf_counter() - start
    log.info("%d candidate pairs of %d images", len(corr), len(names))
    est = estimate_pairs(corr, xy, camera.K, method=params.method,
                         threshold_px=params.threshold_px, confidence=params.confidence,
                         max_iters=params.max_iterations, sigma0_px=params.sigma0_px,
                         homography_ratio=params.homography_ratio, threads=threads)
    return Pairs(corr, est, radius_m, matching, time.perf_counter() - start)
