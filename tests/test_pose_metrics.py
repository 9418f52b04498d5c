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


def test_global_mapper_alone_is_scored_and_is_the_reference_without_truth():
    """poses.colmap.mappers: [global] (the default) runs no incremental mapper: the global model
    is scored, ours is compared with it, and no incremental entry or speedup is invented."""
    q, c, reg = poses(8, 3)
    methods = {"ours": (q, c, reg), "colmap_global": (q, c, reg)}
    timings = {"pairs": {"seconds": 2.0, "candidates": 5, "estimated": 5, "inliers_median": 30},
               "colmap_database": {"verify_seconds": 3.0, "verified_pairs": 5},
               "ours": {"fit_seconds": 1.0},
               "colmap_global": {"map_seconds": 4.0, "points3D": 10}}
    m = poses_metrics(methods, timings)
    assert m["ours"]["reference"] == "colmap_global" and m["colmap_global"]["reference"] == "ours"
    assert "colmap_incremental" not in m and "speedup_vs_colmap_incremental" not in m
    assert m["colmap_global"]["seconds"] == 7.0 and m["speedup_vs_colmap_global"] == 7.0 / 3.0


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


def test_separate_models_are_each_aligned_on_their_own_and_pooled():
    # two models in different gauges (COLMAP, one per image-graph component): one similarity
    # cannot fit both, each model's own does; a perturbed image shows in its model only
    q, c, reg = poses(12, 4)
    model = np.repeat([0, 1], 6)
    est_q, est_c = q.copy(), c.copy()
    for k, (s, seed) in enumerate([(0.5, 5), (3.0, 6)]):
        sel = model == k
        est_q[sel], est_c[sel] = transform_poses(q[sel], c[sel], s,
                                                 Rotation.random(random_state=seed).as_matrix(),
                                                 np.full(3, k + 1.0))
    est_q[7] = quat.multiply(est_q[7], quat.from_matrix(Rotation.from_rotvec([0.05, 0, 0]).as_matrix()))
    one_gauge = compare(est_q, est_c, reg, q, c, reg)
    m = compare(est_q, est_c, reg, q, c, reg, model=model)
    assert one_gauge["rot_err_deg_median"] > 1.0 and "models" not in one_gauge
    assert m["registered"] == m["compared"] == 12
    first, second = m["models"]
    assert first["model"] == 0 and first["compared"] == 6 and first["rot_err_deg_max"] < 1e-6
    assert second["model"] == 1 and np.isclose(second["rot_err_deg_max"], np.degrees(0.05))
    assert np.isclose(m["rot_err_deg_max"], np.degrees(0.05)) and m["rot_err_deg_median"] < 1e-6


def test_a_model_of_fewer_than_three_compared_images_is_listed_but_not_scored():
    q, c, reg = poses(8, 7)
    model = np.array([0, 0, 0, 0, 0, 0, 1, 1])
    m = compare(q, c, reg, q, c, reg, model=model)
    assert m["registered"] == 8 and m["compared"] == 6
    assert m["models"][1] == {"model": 1, "registered": 2, "compared": 0,
                              "rot_err_deg_median": None, "rot_err_deg_max": None,
                              "pos_err_m_median": None, "tilt_err_deg_median": None}


def test_every_colmap_model_is_reported_with_its_component():
    q, c, reg = poses(8, 8)
    methods = {"ours": (q, c, reg), "colmap_incremental": (q, c, reg),
               "colmap_global": (q, c, reg), "truth": (q, c, reg)}
    built = [{"component": 0, "sparse": 0, "images": 4, "points3D": 7},
             {"component": 1, "sparse": 0, "images": 4, "points3D": 9}]
    timings = {"pairs": {"seconds": 2.0, "candidates": 5, "estimated": 5, "inliers_median": 30},
               "colmap_database": {"verify_seconds": 3.0, "verified_pairs": 5},
               "ours": {"fit_seconds": 1.0},
               "colmap_incremental": {"map_seconds": 9.0, "points3D": 16, "models": built},
               "colmap_global": {"map_seconds": 4.0, "points3D": 16, "models": built}}
    model = np.repeat([0, 1], 4)
    m = poses_metrics(methods, timings, {"colmap_incremental": model, "colmap_global": model})
    assert "models" not in m["ours"]
    assert [(e["model"], e["component"], e["points3D"], e["compared"])
            for e in m["colmap_global"]["models"]] == [(0, 0, 7, 4), (1, 1, 9, 4)]
