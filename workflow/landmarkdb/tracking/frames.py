"""A frame's matches to a landmark database, and the pose hypotheses they give.

Matching is the localize stage's (:func:`landmarkdb.localize.match`: 2-NN, ratio test, one
match per point and image) against every descriptor of the database; each match becomes a
landmark 3-D point seen at a pixel by one rig camera. The hypotheses of the dual proposal are
seed 001's "random subsets of the current matches, each solved for a pose": here minimal pairs
solved by the localize stage's planar 2-point solver (:func:`landmarkdb.localize.planar.minimal_pose`);
the best of them, when enough matches agree with it, is the EKF's global fix (:func:`single_frame_fix`).
"""

from __future__ import annotations

import numpy as np

from ..localize import LandmarkDatabase, match
from ..localize.planar import minimal_pose
from .geometry import Rig, project
from .observation import LikelihoodParams, Observation, log_likelihood


def observe(db: LandmarkDatabase, keypoints: list[np.ndarray], descriptors: list[np.ndarray],
            cams: list[int], ratio: float, rows: np.ndarray | None = None) -> Observation:
    """The matches of a frame's images (keypoints (n, 2) OpenCV pixels, descriptors, rig camera)
    to the database's descriptors, or to its descriptor rows ``rows`` only."""
    desc_db, desc_point = (db.descriptors, db.descriptor_point) if rows is None else \
        (db.descriptors[rows], db.descriptor_point[rows])
    parts = []
    for kp, desc, cam in zip(keypoints, descriptors, cams):
        m = match(desc, desc_db, desc_point, ratio)
        point = desc_point[m.descriptor]
        parts.append((np.full(len(m), cam), np.asarray(kp, float)[m.keypoint].reshape(-1, 2), point))
    if not parts:
        return Observation.empty()
    cam, uv, point = (np.concatenate(p) for p in zip(*parts))
    return Observation(cam.astype(int), uv, db.xyz[point], db.point_id[point])


def pair_hypotheses(rig: Rig, obs: Observation, samples: int, rng: np.random.Generator) -> np.ndarray:
    """Poses (<= samples, 3) solved from random pairs of the frame's matches (failures dropped)."""
    if len(obs) < 2 or samples <= 0:
        return np.zeros((0, 3))
    offsets = rig.offsets
    out = []
    for _ in range(samples):
        i, j = rng.choice(len(obs), 2, replace=False)
        pair = np.array([i, j])
        pose = minimal_pose(obs.uv[pair], obs.points[pair], offsets[obs.cams[pair]], rig.camera, rig.height_m)
        if pose is not None:
            out.append(pose)
    return np.array(out).reshape(-1, 3)


def single_frame_fix(rig: Rig, obs: Observation, samples: int, likelihood: LikelihoodParams,
                     min_inliers: int, max_error_px: float, rng: np.random.Generator) -> np.ndarray | None:
    """The frame's most likely pair hypothesis under the robust likelihood, if it puts at least
    ``min_inliers`` matches within ``max_error_px`` of their pixels (else None): the global fix
    an EKF starts and restarts from."""
    hyp = pair_hypotheses(rig, obs, samples, rng)
    if not len(hyp):
        return None
    best = hyp[int(np.argmax(log_likelihood(rig, hyp, obs, likelihood)))]
    uv, depth = project(rig, best[None], obs.cams, obs.points)
    err = np.where(depth[0] > 0, np.hypot(*(uv[0] - obs.uv).T), np.inf)
    return best if np.count_nonzero(err <= max_error_px) >= min_inliers else None
