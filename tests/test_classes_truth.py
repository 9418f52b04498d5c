"""Ground-truth scoring of feature classes: the same-feature relation, scores on a hand-made case."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from landmarkdb.classes import truth as ct
from landmarkdb.camera import Camera
from landmarkdb.render.capture import camera_pose, plan
from landmarkdb.pose_graph import graph_distances, grid_adjacency
from landmarkdb.render.raycast import project
from landmarkdb.render.room import build_room

TOL = ct.Tolerances(tolerance_m=0.02, tolerance_rel=0.15, scale_ratio=1.5, angle_deg=30.0)


def truth(points, sizes, surface=None, repeated=None) -> ct.KeypointTruth:
    points = np.asarray(points, float)
    n = len(points)
    surface = np.zeros(n, np.int32) if surface is None else np.asarray(surface, np.int32)
    return ct.KeypointTruth(points, surface, np.zeros(n, np.int32),
                            np.zeros(n, bool) if repeated is None else np.asarray(repeated, bool),
                            np.asarray(sizes, float))


def test_same_feature_relation():
    t = truth([[0, 0, 0], [0.01, 0, 0], [0.03, 0, 0], [0, 0, 0], [0.04, 0, 0], [0, 0, 0], [0, 0, 0],
               [0, 0, 0]],
              [0.010, 0.012, 0.010, 0.30, 0.30, 0.02, 0.010, 0.010],
              surface=[0, 0, 0, 0, 0, 0, 1, -1])
    angle = np.array([355.0, 10.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    pairs = {(0, 1): True,    # 1 cm apart, sizes agree, angles 15 deg apart across 0/360
             (0, 2): False,   # 3 cm > 2 cm for small keypoints
             (3, 4): True,    # 4 cm < 0.15 x 30 cm for large ones
             (0, 5): False,   # scale ratio 2
             (0, 6): False,   # other surface
             (0, 7): False}   # no surface hit
    i, j = np.array(list(pairs)).T
    assert ct.same_feature(t, angle, i, j, TOL).tolist() == list(pairs.values())
    turned = angle.copy()
    turned[1] = 40.0  # 45 deg from 355
    assert not ct.same_feature(t, turned, np.array([0]), np.array([1]), TOL)[0]


def test_a_drifting_chain_is_impure_pairwise_but_has_no_wrong_member():
    # one feature seen from three poses, detected 1.5 cm further along at each: the ends are
    # 3 cm apart (not the same feature), the middle one agrees with both
    t = truth([[0, 0, 0], [0.015, 0, 0], [0.03, 0, 0]], [0.01] * 3)
    pose = np.arange(3)
    s = ct.evaluate(t, np.zeros(3), pose, np.zeros(3, np.int64), (np.zeros(0, int), np.zeros(0, int)), TOL)
    assert s["purity"] == 0.0 and s["purity_majority"] == 1.0 and s["wrong_image_features"] == 0


def test_scores_on_a_hand_made_case():
    # path of poses 0 - 1 - 2. Scene points A, B, C. Keypoints (pose, point):
    # 0:(0,A) 1:(1,A) 2:(2,A) 3:(0,B) 4:(1,B) 5:(2,C, repeated texture) 6:(0,A) excluded
    A, B, C = [0, 0, 0], [1, 0, 0], [2, 0, 0]
    t = truth([A, A, A, B, B, C, A], [0.01] * 7, repeated=[0, 0, 0, 0, 0, 1, 0])
    pose = np.array([0, 1, 2, 0, 1, 2, 0])
    class_id = np.array([0, 0, 0, 1, 1, 1, -1])
    dist = graph_distances(grid_adjacency(np.arange(3), np.zeros(3, int)))
    s = ct.evaluate(t, np.zeros(7), pose, class_id, ct.true_pairs(t, np.zeros(7), pose, dist, 2, TOL), TOL)
    assert s["truth_classes_evaluated"] == 2
    assert s["purity"] == 0.5 and s["impure_classes"] == 1 and s["wrong_image_features"] == 1
    assert s["purity_majority"] == 0.5  # class 1's best member (3) disagrees with 5
    assert s["pairwise_precision"] == pytest.approx(4 / 6)  # class 1: (3,4) right, (3,5), (4,5) wrong
    # true pairs from different poses: A (0,1) (0,2) (1,2) (6,1) (6,2), B (3,4); found all but 6's
    assert s["true_pairs_within_eps"] == 6 and s["pairwise_recall"] == pytest.approx(4 / 6)
    assert s["repeated_texture_keypoints_retained"] == 1 and s["repeated_texture_classes_retained"] == 1
    assert s["purity_min16_poses"] is None
    s1 = ct.evaluate(t, np.zeros(7), pose, class_id, ct.true_pairs(t, np.zeros(7), pose, dist, 1, TOL), TOL)
    assert s1["true_pairs_within_eps"] == 4 and s1["pairwise_recall"] == pytest.approx(3 / 4)


def test_pairs_in_groups_lists_every_pair_once():
    sizes = np.array([0, 1, 4, 2, 4, 3])
    starts = np.cumsum(sizes) - sizes
    p, q, g = ct._pairs_in_groups(starts, sizes)
    got = sorted(zip(p.tolist(), q.tolist(), g.tolist()))
    want = sorted((a, b, k) for k, (s, n) in enumerate(zip(starts, sizes))
                  for a, b in itertools.combinations(range(s, s + n), 2))
    assert got == want


def test_near_pairs_contain_every_same_feature_pair():
    rng = np.random.default_rng(3)
    # clusters of 4 keypoints around 100 centres; sizes 5 mm .. 50 cm, jitter ~ 10 % of the size
    centre_size = np.exp(rng.uniform(np.log(0.005), np.log(0.5), 100))
    centres = rng.uniform(0, 1.0, (100, 3))
    sizes = np.repeat(centre_size, 4) * rng.uniform(0.8, 1.25, 400)
    points = np.repeat(centres, 4, axis=0) + rng.normal(0, 0.06, (400, 3)) * sizes[:, None]
    n = len(points)
    t = truth(points, sizes, surface=rng.choice([-1, 0, 1], n, p=[0.05, 0.9, 0.05]))
    i, j = ct._near_pairs(t, TOL)
    found = set(zip(i.tolist(), j.tolist()))
    a, b = np.triu_indices(n, 1)
    same = ct.same_feature(t, np.zeros(n), a, b, TOL)
    far = np.linalg.norm(t.points[a] - t.points[b], axis=1) > TOL.tolerance_m
    assert same.sum() > 100 and (same & far).sum() > 20  # relative tolerance cases included
    assert {(x, y) for x, y, s in zip(a.tolist(), b.tolist(), same) if s} <= found


def test_keypoint_truth_ray_casts_each_keypoint_with_its_own_image(tiny_preset):
    scene = build_room(tiny_preset)
    poses, cameras = plan(tiny_preset)
    cam = tiny_preset["camera"]
    camera = Camera.from_hfov(cam["width"], cam["height"], cam["hfov_deg"])
    names = cameras.column("image").to_pylist()[:2]
    cams = {n: camera_pose(cameras, r) for r, n in enumerate(names)}
    uv = np.array([[160.0, 120.0], [20.5, 200.25], [300.0, 10.0], [160.0, 120.0]])
    image = np.array([names[0], names[0], names[1], names[1]], dtype=object)
    size = np.array([4.0, 8.0, 2.0, 4.0])
    t = ct.keypoint_truth(scene, camera, image, uv, size, cams)
    assert (t.surface >= 0).all()
    for k in range(4):
        R, tr = cams[image[k]]
        back, depth = project(camera, R, tr, t.points[k:k + 1])
        assert np.allclose(back[0], uv[k], atol=1e-6)
        assert t.metric_size[k] == pytest.approx(size[k] * depth[0] / camera.fx)
    assert not np.allclose(t.points[0], t.points[3])  # same pixel, different image
