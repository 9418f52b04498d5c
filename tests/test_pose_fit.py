"""Our whole pose fit on synthetic views: pairs -> rotations -> translations -> nominal frame."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from synthetic_views import make_views

from landmarkdb import quaternion as quat
from landmarkdb.poses.motion import class_correspondences, estimate_pairs
from landmarkdb.poses.fit import (NO_ROTATION, NOT_RIGID, RotationParams, TranslationParams, fit_poses,
                                heading_prior_pairs, level_world_from_cam)
from landmarkdb.poses.metrics import compare

ROTATION = RotationParams(max_residual_deg=2.0, robust_rounds=4, tol=1e-10, max_iterations=50)
TRANSLATION = TranslationParams(max_residual_deg=5.0, robust_rounds=4, parallel_deg=5.0,
                                distance_sigma_m=0.05)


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


def _pairs(views):
    img, kp, cls = views.class_rows()
    corr = class_correspondences(img, kp, cls, views.pose_of_image, 20, 30)
    est = estimate_pairs(corr, views.xy, views.K, method="accurate", threshold_px=1.0,
                         confidence=0.999, max_iters=10000, sigma0_px=0.25,
                         homography_ratio=0.8, threads=2)
    return est.hypotheses(corr)


def _truth(views):
    return views.q_cam_from_world, views.centres, np.ones(views.n_images, dtype=bool)


@pytest.fixture(scope="module")
def forward_chain():
    # a car's forward drive: 8 poses in a line, every camera looking along it
    views = make_views(np.random.default_rng(0), grid=(8, 1), spacing=0.4, headings=(0.0,),
                       room=(8.0, 4.0, 2.5), noise_px=0.3)
    return views, _pairs(views)


def test_a_forward_chain_registers_with_the_nominal_distances(forward_chain):
    views, hyp = forward_chain
    result = fit(views, hyp)
    m = compare(*(result.q_cam_from_world, result.centres, result.registered), *_truth(views))
    assert m["registered"] == views.n_images
    assert result.diagnostics["poses_fixed_by_distance_prior"] == 6  # all but the first pair
    assert m["rot_err_deg_median"] < 0.1 and m["pos_err_m_median"] < 0.03
    assert all(r is None for r in result.reason)


def test_directions_alone_leave_the_chain_unregistered_and_say_why(forward_chain):
    views, hyp = forward_chain
    result = fit_poses(views.pose_of_image, views.nominal_xy, views.yaw_deg, views.K[0, 0], hyp,
                       heading_sigma_deg=1.5, rotation=ROTATION,
                       translation=replace(TRANSLATION, distance_sigma_m=0.0),
                       rng=np.random.default_rng(0))
    assert result.registered.sum() == 2
    assert set(result.reason[~result.registered]) == {NOT_RIGID}
    assert "distance_sigma_m" in NOT_RIGID  # the message names the setting
    assert result.diagnostics["unregistered_poses"] == [2, 3, 4, 5, 6, 7]


def test_a_pose_seen_by_no_pair_gets_a_reason_not_a_pose(views_and_pairs):
    views, hyp = views_and_pairs
    lone = views.pose_of_image == 7
    drop = lone[hyp["a"]] | lone[hyp["b"]]
    cut = {k: v[~drop] for k, v in hyp.items() if len(v) == len(drop)}
    cut.update({k: v for k, v in hyp.items() if k not in cut})
    result = fit(views, cut)
    assert not result.registered[lone].any() and result.registered[~lone].all()
    assert set(result.reason[lone]) == {NO_ROTATION}  # no pair reaches its images at all
    assert result.diagnostics["unregistered_images"] == {NO_ROTATION: int(lone.sum())}
    assert result.diagnostics["unregistered_poses"] == [7]


def test_a_sloped_path_is_not_tilted():
    # the path rises 6° along x; the cameras stay level. Levelling the centres' plane would
    # tilt every camera by 6°; levelling with the cameras' up keeps them level
    views = make_views(np.random.default_rng(1), grid=(5, 3), noise_px=0.3, slope_deg=6.0)
    result = fit(views, _pairs(views))
    m = compare(result.q_cam_from_world, result.centres, result.registered, *_truth(views))
    assert m["registered"] == views.n_images
    assert m["tilt_err_deg_median"] < 0.5
    d = result.diagnostics
    assert d["path_plane_tilt_deg"] == pytest.approx(6.0, abs=1.0)
    assert d["camera_tilt_deg_median"] < 0.5
    # heights follow the slope: z rises by tan 6° per metre of x
    c = result.centres[result.registered]
    assert np.polyfit(c[:, 0], c[:, 2], 1)[0] == pytest.approx(np.tan(np.radians(6.0)), abs=0.02)
