"""3-D landmarks from fitted poses: exact points, outlying members dropped, degenerate classes skipped."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from landmarkdb.camera import Camera, world_from_cam
from landmarkdb.localize.points import PointParams, triangulate

CAMERA = Camera.from_hfov(640, 480, 60.0)
PARAMS = PointParams(max_ray_residual_deg=0.5, max_size_ratio=1.5, min_members=2, min_triangulation_deg=1.0)


def observe(point, centres, yaws):
    """Pixels of ``point`` in level cameras at ``centres`` with ``yaws``, and their quaternions."""
    uv, quats = [], []
    for c, yaw in zip(centres, yaws):
        R_cw = world_from_cam(yaw).T
        p = R_cw @ (point - c)
        uv.append(CAMERA.project(p[None])[0])
        x, y, z, w = Rotation.from_matrix(R_cw).as_quat()
        quats.append([w, x, y, z])
    return np.array(uv), np.array(quats)


def run(point, centres, yaws, shift=None, classes=None):
    uv, q = observe(point, centres, yaws)
    if shift is not None:
        uv = uv + shift
    n = len(centres)
    cls = np.zeros(n, np.int64) if classes is None else classes
    depth = np.linalg.norm(point - centres, axis=1)
    return triangulate(CAMERA, cls, uv[:, 0], uv[:, 1], 10.0 / depth, q, centres, PARAMS)


def test_exact_point_from_fitted_poses():
    point = np.array([4.0, 2.5, 1.3])
    centres = np.array([[1.0, 1.0, 1.0], [1.5, 1.2, 1.0], [1.2, 2.0, 1.0], [2.0, 1.5, 1.0]])
    yaws = [np.degrees(np.arctan2(point[1] - c[1], point[0] - c[0])) + 5 for c in centres]
    out = run(point, centres, yaws)
    row = out.table.to_pylist()[0]
    assert np.allclose([row["X"], row["Y"], row["Z"]], point, atol=1e-9)
    assert row["members_used"] == 4 and row["reprojection_error_px"] < 1e-6
    assert out.used.all()


def test_member_whose_ray_misses_is_dropped():
    point = np.array([4.0, 2.5, 1.3])
    centres = np.array([[1.0, 1.0, 1.0], [1.5, 1.2, 1.0], [1.2, 2.0, 1.0], [2.0, 1.5, 1.0]])
    yaws = [np.degrees(np.arctan2(point[1] - c[1], point[0] - c[0])) for c in centres]
    shift = np.zeros((4, 2))
    shift[2] = [0.0, 25.0]  # ~2.6 deg above: a look-alike, not this point (a sideways miss of
    # this size is absorbed by a depth change at this short baseline)
    out = run(point, centres, yaws, shift)
    assert out.used.tolist() == [True, True, False, True]
    row = out.table.to_pylist()[0]
    assert row["members_used"] == 3
    assert np.allclose([row["X"], row["Y"], row["Z"]], point, atol=1e-9)


def test_parallel_rays_and_unregistered_images_give_no_point():
    point = np.array([4.0, 2.5, 1.3])
    same = np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]])  # one centre: rays coincide, no depth
    out = run(point, same, [30.0, 35.0])
    assert out.table.num_rows == 0 and not out.used.any()
    centres = np.array([[1.0, 1.0, 1.0], [1.5, 1.2, 1.0], [1.2, 2.0, 1.0]])
    uv, q = observe(point, centres, [30.0, 30.0, 30.0])
    q[1:] = np.nan  # two of three images not registered: one member is too few
    res = triangulate(CAMERA, np.zeros(3, np.int64), uv[:, 0], uv[:, 1], np.ones(3), q, centres, PARAMS)
    assert res.table.num_rows == 0


def test_classes_are_triangulated_separately_in_class_order():
    a, b = np.array([4.0, 2.5, 1.3]), np.array([0.2, 3.0, 0.4])
    centres = np.array([[1.0, 1.0, 1.0], [1.5, 1.2, 1.0], [2.0, 1.4, 1.0]])
    uv_a, q_a = observe(a, centres, [20.0] * 3)
    uv_b, q_b = observe(b, centres, [120.0] * 3)
    uv, q = np.r_[uv_b, uv_a], np.r_[q_b, q_a]
    cls = np.array([7, 7, 7, 3, 3, 3])
    out = triangulate(CAMERA, cls, uv[:, 0], uv[:, 1], np.ones(6), q, np.r_[centres, centres], PARAMS)
    rows = out.table.to_pylist()
    assert [r["class"] for r in rows] == [3, 7]
    assert np.allclose([rows[0][c] for c in "XYZ"], a) and np.allclose([rows[1][c] for c in "XYZ"], b)
