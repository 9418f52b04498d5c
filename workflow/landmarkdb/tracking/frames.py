"""A frame's matches to a landmark database, and the pose hypotheses they give.

Matching is the localize stage's (:func:`landmarkdb.localize.match`: 2-NN, ratio test, one
match per point and image) against every descriptor of the database; each match becomes a
landmark 3-D point seen at a pixel by one rig camera. The hypotheses of the dual proposal are
seed 001's "random subsets of the current matches, each solved for a pose": here minimal pairs
solved by the localize stage's planar 2-point solver (:func:`landmarkdb.localize.planar.minimal_pose`).
"""

from __future__ import annotations

import numpy as np

from ..localize import LandmarkDatabase, match
from ..localize.planar import minimal_pose
from .geometry import Rig
from .observation import Observation


def observe(db: LandmarkDatabase, keypoints: list[np.ndarray], descriptors: list[np.ndarray],
            cams: list[int], ratio: float) -> Observation:
    """The matches of a frame's images (keypoints (n, 2) OpenCV pixels, descriptors, rig camera)."""
    parts = []
    for kp, desc, cam in zip(keypoints, descriptors, cams):
        m = match(desc, db.descriptors, db.descriptor_point, ratio)
        point = db.descriptor_point[m.descriptor]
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
