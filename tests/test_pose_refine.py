"""Bundle adjustment of our fit (ours_refined) on synthetic views with noisy keypoints."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_views import make_views

from landmarkdb.poses.motion import class_correspondences, estimate_pairs
from landmarkdb.poses.fit import RotationParams, TranslationParams, fit_poses
from landmarkdb.poses.metrics import compare
from landmarkdb.poses.refine import RefineParams, refine_poses

ROTATION = RotationParams(max_residual_deg=2.0, robust_rounds=4, tol=1e-10, max_iterations=50)
TRANSLATION = TranslationParams(max_residual_deg=5.0, robust_rounds=4, parallel_deg=5.0,
                                distance_sigma_m=0.05)


@pytest.fixture(scope="module")
def fitted():
    views = make_views(np.random.default_rng(3), grid=(4, 3), noise_px=0.5, n_points=2000)
    img, kp, cls = views.class_rows()
    corr = class_correspondences(img, kp, cls, views.pose_of_image, 20, 30)
    est = estimate_pairs(corr, views.xy, views.K, method="accurate", threshold_px=1.0,
                         confidence=0.999, max_iters=10000, sigma0_px=0.25,
                         homography_ratio=0.8, threads=2)
    fit = fit_poses(views.pose_of_image, views.nominal_xy, views.yaw_deg, views.K[0, 0],
                    est.hypotheses(corr), heading_sigma_deg=1.5, rotation=ROTATION,
                    translation=TRANSLATION, rng=np.random.default_rng(0))
    inliers = [np.c_[corr.keypoint_a[s], corr.keypoint_b[s]][est.inlier[s]]
               for s in (slice(corr.ptr[p], corr.ptr[p + 1]) for p in range(len(corr.a)))]
    return views, fit, (corr.a, corr.b, inliers)


def _refine(views, fit, pairs, registered=None):
    registered = fit.registered if registered is None else registered
    return refine_poses(fit.q_cam_from_world, fit.centres, registered, views.pose_of_image,
                        views.nominal_xy, views.K, views.width, views.height, views.xy, *pairs,
                        RefineParams())


def test_refinement_reduces_the_error_of_our_fit(fitted):
    views, fit, pairs = fitted
    truth = (views.q_cam_from_world, views.centres, np.ones(views.n_images, dtype=bool))
    before = compare(fit.q_cam_from_world, fit.centres, fit.registered, *truth)
    refined = _refine(views, fit, pairs)
    after = compare(refined.q_cam_from_world, refined.centres, fit.registered, *truth)
    assert refined.refined.all() and after["registered"] == views.n_images
    assert after["rot_err_deg_median"] < 0.7 * before["rot_err_deg_median"]
    assert after["pos_err_m_median"] < before["pos_err_m_median"]
    assert refined.diagnostics["reprojection_px"] < 1.0  # 0.5 px noise
    # still in the nominal frame: level, on the nominal positions, one centre per pose
    assert refined.diagnostics["camera_tilt_deg_median"] < 0.5
    c = refined.centres
    assert np.allclose(c[views.pose_of_image == 0], c[views.pose_of_image == 0][0])
    nominal = views.nominal_xy[views.pose_of_image]
    assert np.median(np.linalg.norm(c[:, :2] - nominal, axis=1)) < 0.04


def test_unregistered_images_stay_unregistered(fitted):
    views, fit, pairs = fitted
    registered = fit.registered & (views.pose_of_image != 5)
    refined = _refine(views, fit, pairs, registered)
    assert np.isnan(refined.centres[~registered]).all()
    assert not refined.refined[~registered].any() and refined.refined[registered].all()
