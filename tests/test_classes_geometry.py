"""Geometric consistency check of feature classes under nominal poses (classes_geometry)."""

import numpy as np
import pytest

from landmarkdb.camera import Camera
from landmarkdb.classes.geometry import consistent_classes, nominal_rays
from landmarkdb.classes.equivalence import INCONSISTENT, Classes

CAMERA = Camera.from_hfov(640, 480, 60.0)


def level_view(point, centre, yaw_deg):
    """Pixel of a world point (z relative to camera height) in a level camera with heading yaw."""
    yaw = np.radians(yaw_deg)
    forward = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    right = np.array([np.sin(yaw), -np.cos(yaw), 0.0])
    down = np.array([0.0, 0.0, -1.0])
    p = np.stack([right, down, forward]) @ (np.asarray(point) - np.asarray(centre))
    return CAMERA.project(p[None])[0], p[2]


def test_rays_point_at_the_projected_point():
    rng = np.random.default_rng(0)
    for _ in range(20):
        yaw = rng.uniform(0, 360)
        centre = np.r_[rng.uniform(-2, 2, 2), 0.0]
        t = np.radians(yaw + rng.uniform(-25, 25))
        point = centre + rng.uniform(1, 5) * np.array([np.cos(t), np.sin(t), 0]) + [0, 0, rng.uniform(-0.8, 0.8)]
        (u, v), _ = level_view(point, centre, yaw)
        ray, _ = nominal_rays(CAMERA, np.array([u]), np.array([v]), np.array([yaw]))
        expected = (point - centre) / np.linalg.norm(point - centre)
        np.testing.assert_allclose(ray[0], expected, atol=1e-12)


def observe(points, members, yaw_noise=0.0, rng=None):
    """Keypoints of classes: members[c] = list of (camera centre xy, yaw, metric size); the class
    sees points[c]. Returns the arrays consistent_classes takes, and the Classes."""
    u, v, size, cx, cy, yaw, cls = [], [], [], [], [], [], []
    for c, obs in enumerate(members):
        for (x, y), heading, metric in obs:
            (pu, pv), depth = level_view(points[c], (x, y, 0.0), heading)
            u.append(pu), v.append(pv), size.append(metric * CAMERA.fx / depth)
            noise = rng.normal(0, yaw_noise) if rng is not None else 0.0
            cx.append(x), cy.append(y), yaw.append(heading + noise), cls.append(c)
    n = len(cls)
    classes = Classes(np.array(cls), np.zeros(n, np.uint8), np.array(cls))
    return classes, [np.array(a, float) for a in (u, v, size, cx, cy, yaw)]


def run(classes, arrays, residual=3.0, ratio=1.5):
    return consistent_classes(classes, CAMERA, *arrays, max_residual_deg=residual, max_size_ratio=ratio)


def track(n, y=0.0, heading=0.0, size=0.05):
    """n cameras along x at 25 cm steps, all looking along heading."""
    return [((0.25 * i, y), heading, size) for i in range(n)]


def test_one_scene_point_is_kept_even_with_heading_noise():
    points = [np.array([4.0, 0.5, 0.3]), np.array([3.0, -0.4, -1.0])]
    classes, arrays = observe(points, [track(8), track(6, y=0.25)], yaw_noise=0.7,
                              rng=np.random.default_rng(1))
    out = run(classes, arrays)
    np.testing.assert_array_equal(out.class_id, classes.class_id)
    assert (out.reason == 0).all()


def sideways(ys, heading=0.0, size=0.05):
    """Cameras at x = 0 and the given y, all looking along heading."""
    return [((0.0, y), heading, size) for y in ys]


def test_the_copy_on_the_next_tile_leaves_the_class():
    # A floor-tile corner and its copy on the next tile, 0.6 m over: the cameras 0.6 m over see
    # the copy at the very same pixel, so descriptors cannot tell them apart; the rays can.
    near = np.array([3.0, 0.3, -1.0])
    classes, arrays = observe([near, near + [0, 0.6, 0], near],
                              [sideways([0.0, 0.25, 0.5]), sideways([0.6, 0.85]), sideways([0.0, 0.25])])
    ids = np.r_[0, 0, 0, 0, 0, 1, 1]
    classes = Classes(ids, np.zeros(7, np.uint8), ids)
    out = run(classes, arrays)
    np.testing.assert_array_equal(out.class_id, [0, 0, 0, -1, -1, 1, 1])
    np.testing.assert_array_equal(out.reason, [0, 0, 0, INCONSISTENT, INCONSISTENT, 0, 0])
    assert (run(classes, arrays, residual=30.0).class_id == ids).all()  # a loose bound keeps all


def test_a_member_of_another_size_leaves_the_class():
    p = np.array([4.0, 0.0, 0.2])
    obs = [((0.0, 0.0), 0.0, 0.05), ((0.25, 0.0), 0.0, 0.05), ((0.5, 0.0), 0.0, 0.10)]
    classes, arrays = observe([p], [obs])
    np.testing.assert_array_equal(run(classes, arrays).class_id, [0, 0, -1])
    np.testing.assert_array_equal(run(classes, arrays, ratio=5.0).class_id, [0, 0, 0])


@pytest.mark.parametrize("residual", [0.5, 3.0])
def test_single_features_and_excluded_classes_are_untouched(residual):
    p = np.array([4.0, 0.0, 0.2])
    classes, arrays = observe([p, p], [[((0.0, 0.0), 180.0, 0.05)], track(3)])  # behind the 1st camera
    classes = Classes(classes.component, np.r_[0, 1, 1, 1].astype(np.uint8), np.r_[0, -1, -1, -1])
    out = run(classes, arrays, residual=residual)
    np.testing.assert_array_equal(out.class_id, [0, -1, -1, -1])
    np.testing.assert_array_equal(out.reason, [0, 1, 1, 1])


def test_a_view_from_behind_leaves_the_class():
    p = np.array([2.0, 0.6, 0.3])
    classes, arrays = observe([p], [track(3)])
    u, v, size, cx, cy, yaw = arrays
    yaw = yaw.copy()
    yaw[0] += 180.0  # the same pixel seen by a camera looking the other way
    out = run(classes, [u, v, size, cx, cy, yaw])
    np.testing.assert_array_equal(out.class_id, [-1, 0, 0])
