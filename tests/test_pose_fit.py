"""Our whole pose fit on synthetic views: pairs -> rotations -> translations -> nominal frame."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_views import make_views

from landmarkdb import quaternion as quat
from landmarkdb.motion import class_correspondences, estimate_pairs
from landmarkdb.pose_fit import fit_poses, heading_prior_pairs, level_world_from_cam
from landmarkdb.pose_metrics import compare

ROTATION = dict(max_residual_deg=2.0, robust_rounds=4, tol=1e-10, max_iterations=50)
TRANSLATION = dict(max_residual_deg=5.0, robust_rounds=4, parallel_deg=5.0)


@pytest.fixture(scope="module")
def views_and_pairs():
    views = make_views(np.random.default_rng(0), grid=(5, 3), noise_px=0.3)
    img, kp, cls = views.class_rows()
    corr = class_correspondences(img, kp, cls, views.pose_of_image, 20, 30)
    est = estimate_pairs(corr, views.xy, views.K, method="accurate", threshold_px=1.0,
                         confidence=0.999, max_iters=10000, sigma0_px=0.25,
                         homography_ratio=0.8, threads=2)
    hyp = est.hypotheses(corr)
    return views, hyp


def fit(views, hyp, heading_sigma_deg=1.5):
    return fit_poses(views.pose_of_image, views.nominal_xy, views.yaw_deg, views.K[0, 0], hyp,
                     heading_sigma_deg=heading_sigma_deg, rotation=ROTATION,
                     translation=TRANSLATION, rng=np.random.default_rng(0))


def test_level_cameras_and_heading_priors():
    R = level_world_from_cam(np.array([0.0, 90.0]))
    assert np.allclose(R[0] @ [0, 0, 1], [1, 0, 0]) and np.allclose(R[1] @ [0, 0, 1], [0, 1, 0])
    assert np.allclose(R[0] @ [0, 1, 0], [0, 0, -1])  # image y points down
    a, b, q = heading_prior_pairs(np.array([0, 0, 1, 1, 1]), np.array([0, 90, 0, 90, 180.0]))
    assert list(zip(a.tolist(), b.tolist())) == [(0, 1), (2, 3), (2, 4), (3, 4)]
    assert np.allclose(quat.angle_deg(q, quat.IDENTITY), [90, 90, 180, 90])


def test_every_image_is_registered_near_the_truth(views_and_pairs):
    views, hyp = views_and_pairs
    result = fit(views, hyp)
    truth = (views.q_cam_from_world, views.centres, np.ones(views.n_images, dtype=bool))
    m = compare(result.q_cam_from_world, result.centres, result.registered, *truth)
    assert m["registered"] == views.n_images
    # headings see disjoint walls here: their relative rotation comes from the 1° heading
    # jitter averaged over 15 poses, so rotation errors of a few tenths of a degree
    assert m["rot_err_deg_median"] < 0.6 and m["pos_err_m_median"] < 0.01
    # images of one pose share one centre, and the frame is the nominal grid's (z = 0)
    c = result.centres
    assert np.allclose(c[views.pose_of_image == 0], c[views.pose_of_image == 0][0])
    assert np.abs(c[:, 2]).max() < 0.05
    nominal = views.nominal_xy[views.pose_of_image]
    assert np.median(np.linalg.norm(c[:, :2] - nominal, axis=1)) < 0.04
    d = result.diagnostics
    assert d["poses_registered"] == len(views.nominal_xy)


def test_without_the_heading_prior_one_heading_group_is_registered(views_and_pairs):
    views, hyp = views_and_pairs
    result = fit(views, hyp, heading_sigma_deg=0.0)
    assert result.registered.sum() == views.n_images // 4
    assert len(np.unique(views.yaw_deg[result.registered])) == 1


def test_a_wrong_pair_is_rejected(views_and_pairs):
    views, hyp = views_and_pairs
    bad = {k: v.copy() for k, v in hyp.items()}
    first = np.flatnonzero(bad["pair"] == 0)
    bad["q_b_from_a"][first] = quat.from_matrix(level_world_from_cam(np.array([30.0]))[0]
                                                @ level_world_from_cam(np.array([0.0]))[0].T)
    bad["weight"][first] *= 10
    good = fit(views, hyp)
    worse = fit(views, bad)
    assert worse.diagnostics["pairs_kept_rotation"] == good.diagnostics["pairs_kept_rotation"] - 1
    assert quat.angle_deg(worse.q_cam_from_world, good.q_cam_from_world).max() < 0.2


@pytest.mark.parametrize("heading_sigma_deg", [1.5, 0.0])
def test_no_usable_pair_registers_nothing(heading_sigma_deg):
    empty = dict(a=np.zeros(0, int), b=np.zeros(0, int), pair=np.zeros(0, int),
                 homography=np.zeros(0, bool), q_b_from_a=np.zeros((0, 4)),
                 t_b_from_a=np.zeros((0, 3)), weight=np.zeros(0))
    result = fit_poses(np.repeat(np.arange(3), 2), np.random.default_rng(0).random((3, 2)),
                       np.tile([0.0, 90.0], 3), 500.0, empty,
                       heading_sigma_deg=heading_sigma_deg, rotation=ROTATION,
                       translation=TRANSLATION, rng=np.random.default_rng(0))
    assert not result.registered.any() and np.isnan(result.centres).all()
    assert result.diagnostics["scale_m_per_unit"] is None
