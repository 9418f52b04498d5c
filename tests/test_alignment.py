"""Similarity alignment (Umeyama with scipy's Kabsch) and pose transport."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from landmarkdb import quaternion as quat
from landmarkdb.alignment import align_poses, align_similarity, transform_poses


def test_recovers_a_similarity_onto_a_planar_grid():
    rng = np.random.default_rng(0)
    dst = np.c_[rng.random((30, 2)) * 5, np.zeros(30)]  # coplanar targets (a pose grid)
    R = Rotation.random(random_state=1).as_matrix()
    src = (dst - [1, 2, 0]) @ R / 3.0  # dst = 3 R src + (1, 2, 0)
    s, R_est, t = align_similarity(src, dst)
    assert np.isclose(s, 3.0) and np.allclose(R_est, R) and np.allclose(t, [1, 2, 0])
    assert np.isclose(np.linalg.det(R_est), 1.0)


def test_transform_keeps_poses_consistent():
    rng = np.random.default_rng(1)
    q = quat.from_matrix(Rotation.random(5, random_state=2).as_matrix())
    c = rng.normal(size=(5, 3))
    X = rng.normal(size=3)  # a world point, seen in camera coordinates R (X - c)
    before = np.einsum("nab,nb->na", quat.to_matrix(q), X - c)
    s, R, t = 2.0, Rotation.random(random_state=3).as_matrix(), np.array([0.5, -1, 2])
    q2, c2 = transform_poses(q, c, s, R, t)
    after = np.einsum("nab,nb->na", quat.to_matrix(q2), s * R @ X + t - c2)
    assert np.allclose(after, s * before)


def test_align_poses_uses_registered_images_only():
    rng = np.random.default_rng(2)
    target = rng.normal(size=(6, 3))
    c = target.copy()
    c[5] = [100.0, 100.0, 100.0]  # an unregistered image with a wild centre
    reg = np.array([True] * 5 + [False])
    q = np.tile(quat.IDENTITY, (6, 1))
    _, c2 = align_poses(q, c, reg, target)
    assert np.allclose(c2[:5], target[:5])
