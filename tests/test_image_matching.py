"""Descriptor matching between nominally overlapping images and its union with class matches."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_views import make_views

from landmarkdb.poses.image_matching import (match_image_pairs, merge, mutual_ratio_matches,
                                             overlapping_pairs, pair_correspondences)
from landmarkdb.poses.motion import Correspondences, estimate_pairs
from landmarkdb.poses.fit import RotationParams, TranslationParams, fit_poses
from landmarkdb.poses.metrics import compare


def corr(pairs: dict) -> Correspondences:
    """Correspondences from {(a, b): [(ka, kb), ...]} (pairs in the given order)."""
    keys = list(pairs)
    rows = [np.array(pairs[k], dtype=np.int32).reshape(-1, 2) for k in keys]
    ptr = np.r_[0, np.cumsum([len(r) for r in rows])].astype(np.int64)
    cat = np.concatenate(rows) if rows else np.zeros((0, 2), np.int32)
    return Correspondences(np.array([k[0] for k in keys]), np.array([k[1] for k in keys]), ptr,
                           cat[:, 0], cat[:, 1])


def as_dict(c: Correspondences) -> dict:
    return {(int(a), int(b)): sorted(zip(*(m.tolist() for m in c.matches(k))))
            for k, (a, b) in enumerate(zip(c.a, c.b))}


def test_overlapping_pairs_by_distance_heading_and_pose():
    # images 0, 1: pose 0 at the origin (headings 0, 90); 2: pose 1 at 0.3 m, heading 20;
    # 3: pose 2 at 1 m, heading 0; 4: pose 3 at 0.2 m, heading 350 (10° from heading 0)
    pose = np.array([0, 0, 1, 2, 3])
    xy = np.array([[0, 0], [0, 0], [0.3, 0], [1.0, 0], [0, 0.2]])
    yaw = np.array([0.0, 90.0, 20.0, 0.0, 350.0])
    a, b = overlapping_pairs(pose, xy, yaw, radius_m=0.5, max_yaw_deg=30.0)
    # never two images of one pose; (1, 2) and (1, 4) turn by 70° and 100°; 3 is too far
    assert list(zip(a.tolist(), b.tolist())) == [(0, 2), (0, 4), (2, 4)]
    a, b = overlapping_pairs(pose, xy, yaw, radius_m=0.5, max_yaw_deg=15.0)
    assert list(zip(a.tolist(), b.tolist())) == [(0, 4)]
    a, b = overlapping_pairs(pose, xy, yaw, radius_m=0.0, max_yaw_deg=180.0)
    assert len(a) == 0


def test_mutual_nearest_neighbours_with_ratio_test():
    rng = np.random.default_rng(0)
    base = rng.normal(0, 10, (6, 16)).astype(np.float32)
    da = base[[0, 1, 2, 3]]
    # b: 0 and 1 close to a's 0 and 1; 2 and 3 both near a's 2 (ambiguous for a's 2);
    # 4 unrelated; a's 3 has no counterpart
    db = np.stack([base[0] + 0.1, base[1] - 0.1, base[2] + 0.2, base[2] - 0.25, base[5]])
    ia, ib = mutual_ratio_matches(da, db, ratio=0.8)
    assert list(zip(ia.tolist(), ib.tolist())) == [(0, 0), (1, 1)]
    # without the ratio test (ratio 1 passes every strict nearest) a's 2 matches its nearest
    ia, ib = mutual_ratio_matches(da, db, ratio=1.0)
    assert (2, 2) in set(zip(ia.tolist(), ib.tolist()))
    assert mutual_ratio_matches(da[:0], db, 0.8)[0].size == 0


def test_batched_matching_equals_pairwise_and_keeps_pair_order():
    rng = np.random.default_rng(1)
    shared = rng.normal(0, 10, (40, 32))
    desc = [np.r_[shared[rng.permutation(40)[:25]] + rng.normal(0, 0.5, (25, 32)),
                  rng.normal(0, 10, (rng.integers(0, 10), 32))] for _ in range(6)]
    desc.append(np.zeros((0, 32)))  # an image without keypoints
    a = np.array([3, 0, 0, 2, 0, 1, 6])
    b = np.array([4, 5, 1, 3, 2, 5, 0])
    got = match_image_pairs(a, b, desc, ratio=0.8, threads=2)
    assert np.array_equal(got.a, a) and np.array_equal(got.b, b)
    for k in range(len(a)):
        ia, ib = mutual_ratio_matches(desc[a[k]], desc[b[k]], 0.8)
        ka, kb = got.matches(k)
        assert np.array_equal(ka, ia) and np.array_equal(kb, ib)
    assert np.diff(got.ptr)[:6].min() > 5 and np.diff(got.ptr)[6] == 0


def test_merge_is_a_union_where_class_matches_win_conflicts():
    classes = corr({(0, 1): [(0, 0), (1, 2)], (1, 2): [(5, 5)]})
    direct = corr({(0, 1): [(0, 7), (3, 2), (4, 8), (1, 2)], (0, 3): [(1, 1)]})
    merged = merge(classes, direct)
    # (0, 7) and (3, 2) clash with class matches of keypoints 0 (in a) and 2 (in b); the
    # duplicate (1, 2) is kept once
    assert as_dict(merged) == {(0, 1): [(0, 0), (1, 2), (4, 8)], (0, 3): [(1, 1)],
                               (1, 2): [(5, 5)]}
    assert as_dict(merge(classes, corr({}))) == as_dict(classes)


def synthetic_descriptors(views, rng, noise=4.0):
    """SIFT-like descriptors: one random vector per 3-D point, observed with noise."""
    base = rng.uniform(0, 100, (len(views.points), 128))
    return [(base[ids] + rng.normal(0, noise, (len(ids), 128))).astype(np.float32)
            for ids in views.point_id]


@pytest.fixture(scope="module")
def views():
    return make_views(np.random.default_rng(2), grid=(5, 3), noise_px=0.3)


def correspondences(views, descriptors, klass, **kw):
    img, kp, _ = views.class_rows()
    xy = views.nominal_xy[views.pose_of_image]
    opts = dict(min_correspondences=20, max_partners=8, radius_m=0.55, max_yaw_deg=30.0,
                ratio=0.8, threads=2) | kw
    return pair_correspondences(img, kp, klass, descriptors, views.pose_of_image, xy,
                                views.yaw_deg, **opts)


def test_descriptor_matches_alone_register_every_image(views):
    rng = np.random.default_rng(3)
    desc = synthetic_descriptors(views, rng)
    no_classes = np.full(sum(len(p) for p in views.point_id), -1)
    c = correspondences(views, desc, no_classes)
    assert len(c) > 0 and np.bincount(np.r_[c.a, c.b], minlength=views.n_images).min() >= 3
    point = lambda i, k: views.point_id[i][k]  # noqa: E731
    right = [np.mean(point(c.a[k], c.matches(k)[0]) == point(c.b[k], c.matches(k)[1]))
             for k in range(len(c))]
    assert np.median(right) > 0.95
    est = estimate_pairs(c, views.xy, views.K, method="accurate", threshold_px=1.0,
                         confidence=0.999, max_iters=10000, sigma0_px=0.25,
                         homography_ratio=0.8, threads=2)
    hyp = est.hypotheses(c)
    fit = fit_poses(views.pose_of_image, views.nominal_xy, views.yaw_deg, views.K[0, 0], hyp,
                    heading_sigma_deg=1.5,
                    rotation=RotationParams(max_residual_deg=2.0, robust_rounds=4, tol=1e-10,
                                            max_iterations=50),
                    translation=TranslationParams(max_residual_deg=5.0, robust_rounds=4, parallel_deg=5.0,
                                                  distance_sigma_m=0.05),
                    rng=np.random.default_rng(0))
    m = compare(fit.q_cam_from_world, fit.centres, fit.registered, views.q_cam_from_world,
                views.centres, np.ones(views.n_images, dtype=bool))
    assert m["registered"] == views.n_images
    assert m["rot_err_deg_median"] < 0.6 and m["pos_err_m_median"] < 0.01


def test_classes_and_descriptors_join_per_pair(views):
    rng = np.random.default_rng(4)
    desc = synthetic_descriptors(views, rng)
    _, _, cls = views.class_rows()
    cls = np.where(rng.random(len(cls)) < 0.7, -1, cls)  # a sparse classes stage
    only_classes = as_dict(correspondences(views, desc, cls, radius_m=0.0, max_partners=0))
    union = as_dict(correspondences(views, desc, cls, max_partners=0))
    # the class correspondences of every pair survive the union; descriptors add pairs and
    # matches the sparse classes miss
    for pair, matches in only_classes.items():
        assert set(matches) <= set(union[pair])
    assert len(union) > len(only_classes)
    assert sum(map(len, union.values())) > 2 * sum(map(len, only_classes.values()))
