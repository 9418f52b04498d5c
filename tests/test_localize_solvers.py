"""Planar (level camera, known height) and PnP pose solvers on exact synthetic projections."""

import numpy as np
import pytest
from localize_scenes import CAMERA, HEIGHT, project, wall_points, yaw_error

from landmarkdb.localize import absolute_pose, planar_pose
from landmarkdb.localize.planar import minimal_pose, reprojection

OFFSETS = np.array([0.0, 90.0, 180.0, 270.0])


def _rig(centre_xy, base_yaw, offsets, rng, n=300):
    xyz_all = wall_points(n, rng)
    centre = np.array([*centre_xy, HEIGHT])
    uv, xyz, image = [], [], []
    for i, o in enumerate(offsets):
        p, rows = project(xyz_all, centre, base_yaw + o)
        uv.append(p)
        xyz.append(xyz_all[rows])
        image.append(np.full(len(rows), i))
    return np.concatenate(uv), np.concatenate(xyz), np.concatenate(image)


@pytest.mark.parametrize("offsets", [np.array([0.0]), OFFSETS], ids=["single", "rig"])
def test_minimal_planar_pose_is_exact_on_noise_free_pairs(offsets):
    rng = np.random.default_rng(1)
    solved = 0
    for trial in range(20):
        truth = np.array([rng.uniform(1, 7), rng.uniform(1, 5), rng.uniform(0, 360)])
        uv, xyz, image = _rig(truth[:2], truth[2], offsets, rng)
        pick = rng.choice(len(uv), 2, replace=False)
        pose = minimal_pose(uv[pick], xyz[pick], np.radians(offsets[image[pick]]), CAMERA, HEIGHT)
        if pose is None:  # a degenerate pair (no real root) is allowed, a wrong pose is not
            continue
        solved += 1
        np.testing.assert_allclose(pose[:2], truth[:2], atol=1e-6)
        assert yaw_error(np.degrees(pose[2]), truth[2]) < 1e-6
    assert solved >= 15


@pytest.mark.parametrize("outliers", [0.4, 0.8])
def test_planar_ransac_recovers_the_pose_among_outliers(outliers):
    """0.8: the share of wrong matches of a room query against the full database; a refinement
    over all matches (not only the inliers) drifted off the pose there."""
    rng = np.random.default_rng(2)
    uv, xyz, image = _rig((3.0, 2.5), 123.0, OFFSETS, rng)
    uv = uv + rng.normal(0, 0.5, uv.shape)
    wrong = rng.random(len(uv)) < outliers
    uv[wrong] = rng.uniform((0, 0), (640, 480), (wrong.sum(), 2))
    res = planar_pose(uv, xyz, image, OFFSETS, CAMERA, HEIGHT, 4.0, 1000, np.random.default_rng(0))
    assert np.hypot(*(res.centre[:2] - (3.0, 2.5))) < 0.02
    assert yaw_error(res.yaw_deg, 123.0) < 0.2
    assert np.count_nonzero(res.inliers & wrong) <= 2
    assert np.count_nonzero(res.inliers & ~wrong) >= 0.95 * np.count_nonzero(~wrong)
    again = planar_pose(uv, xyz, image, OFFSETS, CAMERA, HEIGHT, 4.0, 1000, np.random.default_rng(0))
    assert again.yaw_deg == res.yaw_deg  # seeded: reproducible


def test_planar_pose_without_consensus_is_none_or_not_the_truth():
    rng = np.random.default_rng(3)
    uv = rng.uniform((0, 0), (640, 480), (30, 2))
    xyz = wall_points(30, rng)
    res = planar_pose(uv, xyz, np.zeros(30, int), np.array([0.0]), CAMERA, HEIGHT, 2.0, 200,
                      np.random.default_rng(0))
    assert res is None or res.inliers.sum() < 8


@pytest.mark.parametrize("offsets", [np.array([0.0]), np.array([90.0]), OFFSETS],
                         ids=["single", "single-offset", "rig"])
def test_pnp_recovers_centre_and_base_yaw(offsets):
    rng = np.random.default_rng(4)
    uv, xyz, image = _rig((5.0, 1.5), 300.0, offsets, rng)
    wrong = rng.random(len(uv)) < 0.3
    uv = uv + rng.normal(0, 0.5, uv.shape)
    uv[wrong] = rng.uniform((0, 0), (640, 480), (wrong.sum(), 2))
    res = absolute_pose(uv, xyz, image, offsets, CAMERA, 4.0, seed=1)
    assert np.linalg.norm(res.centre - (5.0, 1.5, HEIGHT)) < 0.03
    assert yaw_error(res.yaw_deg, 300.0) < 0.3
    assert np.count_nonzero(res.inliers & wrong) <= 2


def test_reprojection_jacobian_matches_finite_differences():
    """The analytic d residual / d (x, y, yaw) that the planar refinement uses, against central
    differences, for a rig (four headings) with points in front of and behind the cameras."""
    rng = np.random.default_rng(4)
    xyz = np.c_[rng.uniform(-3, 3, (40, 2)), rng.uniform(0, 2.5, 40)]
    offsets = np.radians(rng.choice([0.0, 90.0, 180.0, 270.0], 40))
    uv = rng.uniform(0, 640, (40, 2))
    pose = np.array([0.2, -0.1, 0.3])
    res, jac = reprojection(pose, uv, xyz, offsets, CAMERA, HEIGHT, jacobian=True)
    step = 1e-6
    numeric = np.stack([(reprojection(pose + step * e, uv, xyz, offsets, CAMERA, HEIGHT)
                         - reprojection(pose - step * e, uv, xyz, offsets, CAMERA, HEIGHT)) / (2 * step)
                        for e in np.eye(3)], axis=-1)
    ahead = res[:, 0] != 1e4
    assert 5 < ahead.sum() < 40  # both cases occur
    np.testing.assert_allclose(jac[ahead], numeric[ahead], rtol=1e-5, atol=1e-3)
    assert not jac[~ahead].any()
