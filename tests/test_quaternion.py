"""Quaternion helpers: (w, x, y, z) order, Hamilton product, real 4x4 right-product matrix."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from landmarkdb import quaternion as quat


def _random(n, seed=0):
    return quat.from_matrix(Rotation.random(n, random_state=seed).as_matrix())


def test_order_is_w_first_and_matches_scipy():
    R = Rotation.from_rotvec([0.0, 0.0, np.pi / 2])
    q = quat.from_matrix(R.as_matrix())
    assert np.allclose(q, [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    x, y, z, w = R.as_quat()
    assert np.allclose(q, [w, x, y, z])
    assert np.allclose(quat.to_matrix(q), R.as_matrix())


def test_product_composes_rotations():
    q, p = _random(20, 1), _random(20, 2)
    assert np.allclose(quat.to_matrix(quat.multiply(q, p)),
                       quat.to_matrix(q) @ quat.to_matrix(p))


def test_right_matrix_and_conjugate():
    q, p = _random(10, 3), _random(10, 4)
    Rm = quat.right_matrix(p)
    assert np.allclose(np.einsum("nab,nb->na", Rm, q), quat.multiply(q, p))
    assert np.allclose(quat.right_matrix(quat.conjugate(p)), np.transpose(Rm, (0, 2, 1)))
    assert np.allclose(Rm @ np.transpose(Rm, (0, 2, 1)), np.eye(4))  # orthogonal for unit p
    assert np.allclose(quat.multiply(p, quat.conjugate(p)), quat.IDENTITY)


def test_angle_ignores_the_sign():
    q = _random(5, 5)
    assert np.allclose(quat.angle_deg(q, -q), 0.0, atol=1e-5)
    half_turn = quat.from_matrix(Rotation.from_rotvec([0, np.pi / 3, 0]).as_matrix())
    assert np.isclose(quat.angle_deg(half_turn, quat.IDENTITY), 60.0)
