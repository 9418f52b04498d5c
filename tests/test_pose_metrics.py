"""Pose errors after similarity alignment, and the poses metrics section."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from landmarkdb import quaternion as quat
from landmarkdb.alignment import transform_poses
from landmarkdb.poses.metrics import compare, poses_metrics


def poses(n, seed):
    rng = np.random.default_rng(seed)
    q = quat.from_matrix(Rotation.random(n, random_state=seed).as_matrix())
    return q, rng.normal(size=(n, 3)), np.ones(n, dtype=bool)


def test_errors_ignore_the_gauge_and_see_a_perturbation():
    q, c, reg = poses(10, 0)
    moved = transform_poses(q, c, 2.5, Rotation.random(random_state=1).as_matrix(),
                            np.array([1.0, 2.0, 3.0]))
    m = compare(*moved, reg, q, c, reg)
    assert m["registered"] == m["compared"] == 10
    assert m["rot_err_deg_max"] < 1e-6 and m["pos_err_m_median"] < 1e-9
    q2 = q.copy()
    q2[3] = quat.multiply(q[3], quat.from_matrix(Rotation.from_rotvec([0, 0.1, 0]).as_matrix()))
    m = compare(q2, c, reg, q, c, reg)
    assert np.isclose(m["rot_err_deg_max"], np.degrees(0.1)) and m["rot_err_deg_median"] < 1e-6


def test_unregistered_images_are_left_out_and_too_few_give_none():
    q, c, reg = poses(6, 2)
    est_reg = reg.copy()
    est_reg[:4] = False
    m = compare(q, c, est_reg, q, c, reg)
    assert m["registered"] == 2 and m["rot_err_deg_median"] is None


def test_without_truth_methods_are_compared_with_each_other():
    q, c, reg = poses(8, 3)
    methods = {"ours": (q, c, reg), "colmap_incremental": (q, c, reg),
               "colmap_global": (q, c, reg)}
    timings = {"pairs": {"seconds": 2.0, "candidates": 5, "estimated": 5, "inliers_median": 30},
               "colmap_database": {"verify_seconds": 3.0, "verified_pairs": 5},
               "ours": {"fit_seconds": 1.0},
               "colmap_incremental": {"map_seconds": 9.0, "points3D": 10},
               "colmap_global": {"map_seconds": 4.0, "points3D": 10}}
    m = poses_metrics(methods, timings)
    assert m["ours"]["reference"] == "colmap_incremental"
    assert m["colmap_incremental"]["reference"] == "ours"
    assert m["colmap_global"]["reference"] == "colmap_incremental"
    assert m["ours"]["seconds"] == 3.0 and m["colmap_incremental"]["seconds"] == 12.0
    assert m["speedup_vs_colmap_incremental"] == 4.0
    with_truth = poses_metrics(methods | {"truth": (q, c, reg)}, timings)
    assert all(with_truth[k]["reference"] == "truth" for k in methods)


def test_a_straight_drive_is_compared_by_its_rotations_and_a_lean_is_seen():
    # centres on a line leave a similarity of the centres free to turn about the line: a
    # reconstruction leaning by 3° about the driving direction must still score zero error
    q, _, reg = poses(12, 2)
    c = np.c_[np.arange(12.0), np.zeros(12), np.zeros(12)]
    lean = Rotation.from_rotvec([np.radians(3.0), 0, 0]).as_matrix()  # about the line (x)
    moved = transform_poses(q, c, 1.0, lean, np.zeros(3))
    m = compare(*moved, reg, q, c, reg)
    assert m["rot_err_deg_max"] < 1e-6 and m["pos_err_m_median"] < 1e-9
    # ... while the up direction, compared without alignment, shows the lean
    assert np.isclose(m["tilt_err_deg_median"], 3.0, atol=0.01)
