"""Pairwise motion: correspondences, robust essential matrix, homography hypotheses, weights."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from synthetic_views import make_views

from landmarkdb import quaternion as quat
from landmarkdb.poses.motion import (ESSENTIAL, HOMOGRAPHY, Correspondences, _cheiral_decomposition,
                               class_correspondences, estimate_motion, estimate_pairs,
                               pair_weight, select_pairs)

ESTIMATOR = dict(method="accurate", threshold_px=1.0, confidence=0.999, max_iters=10000,
                 homography_ratio=0.8)


def test_correspondences_from_shared_classes():
    # image 0 (pose 0): classes 0..5, class 5 twice; image 1 (pose 1): classes 0..5;
    # image 2 (pose 0): classes 0..5 (same pose as image 0: never a pair); image 3: classes 0, 1
    rows = [(0, k, c) for k, c in enumerate([0, 1, 2, 3, 4, 5, 5])]
    rows += [(1, k, c) for k, c in enumerate([5, 4, 3, 2, 1, 0, -1])]
    rows += [(2, k, c) for k, c in enumerate(range(6))]
    rows += [(3, k, c) for k, c in enumerate([0, 1])]
    img, kp, cls = (np.array(x) for x in zip(*rows))
    corr = class_correspondences(img, kp, cls, np.array([0, 1, 0, 2]), min_shared=5,
                                 max_partners=0)
    assert list(zip(corr.a.tolist(), corr.b.tolist())) == [(0, 1), (1, 2)]
    ka, kb = corr.matches(0)
    # class 5 is ambiguous in image 0 and dropped; class c is keypoint c in image 0, 5 - c in 1
    assert ka.tolist() == [0, 1, 2, 3, 4] and kb.tolist() == [5, 4, 3, 2, 1]


def test_max_partners_keeps_the_best_partners_of_each_image():
    # image 0 shares 9, 8, 7, 6 classes with images 1..4 (all other pairs share fewer than 5)
    rows = []
    for other, shared in zip(range(1, 5), (9, 8, 7, 6)):
        base = 100 * other
        rows += [(0, base + c, base + c) for c in range(shared)]
        rows += [(other, c, base + c) for c in range(shared)]
    img, kp, cls = (np.array(x) for x in zip(*rows))
    pose = np.arange(5)
    full = class_correspondences(img, kp, cls, pose, min_shared=5, max_partners=0)
    top = class_correspondences(img, kp, cls, pose, min_shared=5, max_partners=2)
    assert len(full) == 4
    # every pair is in the top 2 of its other image, which has only image 0 as partner
    assert len(top) == 4
    top1 = class_correspondences(img, kp, cls, pose, min_shared=7, max_partners=1)
    assert list(zip(top1.a.tolist(), top1.b.tolist())) == [(0, 1), (0, 2), (0, 3)]
    with pytest.raises(ValueError):
        class_correspondences(img, kp, cls, pose, min_shared=4, max_partners=0)


def _pair(views, a, b):
    ids_a, ids_b = views.point_id[a], views.point_id[b]
    common, ia, ib = np.intersect1d(ids_a, ids_b, return_indices=True)
    R = quat.to_matrix(quat.multiply(views.q_cam_from_world[b],
                                     quat.conjugate(views.q_cam_from_world[a])))
    Rb = quat.to_matrix(views.q_cam_from_world[b])
    t = Rb @ (views.centres[a] - views.centres[b])
    return views.xy[a][ia], views.xy[b][ib], R, t / np.linalg.norm(t)


def test_essential_matrix_recovers_the_relative_motion_despite_outliers():
    rng = np.random.default_rng(0)
    views = make_views(rng, grid=(3, 2), headings=(0.0,), noise_px=0.3)
    x_a, x_b, R, t = _pair(views, 0, 4)
    bad = rng.random(len(x_a)) < 0.2
    x_b = x_b.copy()
    x_b[bad] = rng.uniform([0, 0], [views.width, views.height], (bad.sum(), 2))
    m = estimate_motion(x_a, x_b, views.K, **ESTIMATOR)
    assert m.model[0] == ESSENTIAL
    assert quat.angle_deg(quat.from_matrix(m.R[0]), quat.from_matrix(R)) < 1.0
    assert np.degrees(np.arccos(np.clip(m.t[0] @ t, -1, 1))) < 3.0
    assert m.inlier[~bad].mean() > 0.9 and m.inlier[bad].mean() < 0.1
    assert 0.1 < m.rms_sampson_px < 1.0


def test_planar_scene_adds_homography_hypotheses_one_of_them_right():
    rng = np.random.default_rng(1)
    K = np.array([[500.0, 0, 319.5], [0, 500.0, 239.5], [0, 0, 1]])
    X = np.c_[rng.uniform(-2, 2, 200), rng.uniform(-1.5, 1.5, 200), np.full(200, 4.0)]  # a wall
    R = Rotation.from_euler("y", 4.0, degrees=True).as_matrix()
    c_b = np.array([0.4, 0.0, 0.1])
    proj = lambda P: (P[:, :2] / P[:, 2:]) * 500.0 + [319.5, 239.5]  # noqa: E731
    x_a = proj(X) + rng.normal(0, 0.3, (200, 2))
    x_b = proj((X - c_b) @ R.T) + rng.normal(0, 0.3, (200, 2))
    m = estimate_motion(x_a, x_b, K, **ESTIMATOR)
    assert (m.model == HOMOGRAPHY).sum() >= 1
    errors = quat.angle_deg(quat.from_matrix(m.R), quat.from_matrix(R)[None])
    assert errors[m.model == HOMOGRAPHY].min() < 0.3


def test_estimate_pairs_table_shapes_and_weights():
    rng = np.random.default_rng(2)
    views = make_views(rng, grid=(3, 2), headings=(0.0, 180.0), noise_px=0.3)
    img, kp, cls = views.class_rows()
    corr = class_correspondences(img, kp, cls, views.pose_of_image, 20, 0)
    est = estimate_pairs(corr, views.xy, views.K, sigma0_px=0.25, threads=2, **ESTIMATOR)
    p = len(corr)
    assert p > 0 and est.weight.shape == (p,) and (est.weight > 0).all()
    assert np.array_equal(np.unique(est.pair), np.arange(p))
    assert (est.model[np.r_[0, np.flatnonzero(np.diff(est.pair)) + 1]] == ESSENTIAL).all()
    assert np.allclose(np.linalg.norm(est.t_b_from_a, axis=1), 1.0)
    assert len(est.inlier) == corr.ptr[-1]
    assert np.allclose(est.inlier_ratio, est.inliers / np.diff(corr.ptr))


def test_weight_grows_with_inliers_and_falls_with_residuals():
    w = pair_weight(np.array([1.0, 1.0, 0.5, 1.0]), np.array([100, 200, 100, 100]),
                    np.array([0.5, 0.5, 0.5, 1.0]), sigma0_px=0.25)
    assert w[1] == pytest.approx(2 * w[0]) and w[2] == pytest.approx(w[0] / 2)
    assert w[3] < w[0]
    assert np.isclose(w[0], 100 / (0.25 + 0.0625))


def test_select_pairs_by_count_and_best_partners():
    # pairs (0,1) 9 matches, (0,2) 6, (0,3) 4, (2,3) 7
    counts = {(0, 1): 9, (0, 2): 6, (0, 3): 4, (2, 3): 7}
    ptr = np.r_[0, np.cumsum(list(counts.values()))]
    kps = np.arange(ptr[-1], dtype=np.int32)
    corr = Correspondences(np.array([k[0] for k in counts]), np.array([k[1] for k in counts]),
                           ptr, kps, kps + 100)
    enough = select_pairs(corr, 4, min_matches=5, max_partners=0)
    assert list(zip(enough.a.tolist(), enough.b.tolist())) == [(0, 1), (0, 2), (2, 3)]
    ka, kb = enough.matches(2)  # (2, 3) keeps its own matches
    assert ka.tolist() == list(range(19, 26)) and (kb == ka + 100).all()
    # best partner of 0 is 1, of 1 is 0, of 2 is 3, of 3 is 2: (0, 2) is nobody's best
    best = select_pairs(corr, 4, min_matches=5, max_partners=1)
    assert list(zip(best.a.tolist(), best.b.tolist())) == [(0, 1), (2, 3)]


@pytest.mark.parametrize("seed", range(4))
def test_cheirality_decomposition_agrees_with_recover_pose(seed):
    rng = np.random.default_rng(seed)
    K = np.array([[500.0, 0, 319.5], [0, 500.0, 239.5], [0, 0, 1]])
    X = np.c_[rng.uniform(-2, 2, 150), rng.uniform(-1.5, 1.5, 150), rng.uniform(3, 8, 150)]
    R = Rotation.from_rotvec(rng.normal(0, 0.1, 3)).as_matrix()
    t = rng.normal(0, 1, 3)
    t *= 0.3 / np.linalg.norm(t)
    proj = lambda P: (P[:, :2] / P[:, 2:]) * 500.0 + [319.5, 239.5]  # noqa: E731
    x_a = proj(X) + rng.normal(0, 0.3, (150, 2))
    x_b = proj(X @ R.T + t) + rng.normal(0, 0.3, (150, 2))
    E, mask = cv2.findEssentialMat(x_a, x_b, K, method=cv2.USAC_ACCURATE, threshold=1.0)
    _, R_cv, t_cv, _ = cv2.recoverPose(E[:3], x_a, x_b, K, mask=mask.copy())
    Ki = np.linalg.inv(K)
    norm = lambda x: x @ Ki[:2, :2].T + Ki[:2, 2]  # noqa: E731
    R_ours, t_ours, front = _cheiral_decomposition(E[:3], norm(x_a), norm(x_b), mask.ravel() > 0)
    assert np.allclose(R_ours, R_cv) and np.allclose(t_ours, t_cv.ravel())
    assert front.sum() >= 0.9 * (mask > 0).sum()
    assert quat.angle_deg(quat.from_matrix(R_ours), quat.from_matrix(R)) < 1.0
