"""Localizers on synthetic databases: region voting, on-line mode, full database, nearest pose,
failures reported as failures."""

import numpy as np
import pytest
from localize_scenes import CAMERA, HEIGHT, database, descriptors, query, yaw_error

from landmarkdb.localize import (ImagePoses, LandmarkDatabase, LocalizeParams, Query, Regions,
                                 localize_full, localize_regions, nearest_pose)

K = 6


def _wall(name: str, n: int, rng) -> np.ndarray:
    """n points on one wall of the 8 m x 6 m room, away from the corners."""
    t, z = rng.uniform(1.0, 5.0, n), rng.uniform(0.3, 2.3, n)
    return {"west": np.c_[np.zeros(n), t, z], "east": np.c_[np.full(n, 8.0), t, z],
            "south": np.c_[t + 1.5, np.zeros(n), z], "north": np.c_[t + 1.5, np.full(n, 6.0), z]}[name]


def _region_db(rng) -> LandmarkDatabase:
    """Regions 0..3 with K landmarks on the east, north, west, south wall; region 4 has half on
    the west and half on the south wall. Overlap graph: a ring 0-1-2-3-0, region 4 next to 2."""
    xyz = np.concatenate([_wall(w, K, rng) for w in ("east", "north", "west", "south")]
                         + [_wall("west", K // 2, rng), _wall("south", K // 2, rng)])
    n = len(xyz)
    rows = tuple(np.arange(r * K, (r + 1) * K) for r in range(5))
    neighbours = (np.array([1, 3]), np.array([0, 2]), np.array([1, 3, 4]), np.array([0, 2]), np.array([2]))
    regions = Regions(points=rows, size=np.full(5, K), poses=tuple(np.array([r]) for r in range(5)),
                      views=((),) * 5, neighbours=neighbours)
    return LandmarkDatabase("regions", np.arange(n, dtype=np.int64), xyz, descriptors(n, rng),
                            np.arange(n, dtype=np.int64), regions)


def test_region_voting_picks_the_region_whose_landmarks_are_all_seen():
    rng = np.random.default_rng(5)
    db = _region_db(rng)
    q = query(db, (4.0, 3.0), 180.0, [0.0], rng)  # one image facing the west wall
    est = localize_regions(db, q, CAMERA, HEIGHT, LocalizeParams(), np.random.default_rng(0))
    assert est.success and est.region == 2 and est.candidates == 1
    assert np.hypot(est.x - 4.0, est.y - 3.0) < 0.05 and yaw_error(est.yaw_deg, 180.0) < 0.5
    assert est.n_inliers >= K


def test_region_rig_query_and_pnp_solver():
    rng = np.random.default_rng(6)
    db = _region_db(rng)
    q = query(db, (3.5, 2.5), 40.0, [0.0, 90.0, 180.0, 270.0], rng)
    for solver in ("planar", "pnp"):
        est = localize_regions(db, q, CAMERA, HEIGHT, LocalizeParams(solver=solver, pnp_min_matches=6),
                               np.random.default_rng(0))
        assert est.success, solver
        assert np.hypot(est.x - 3.5, est.y - 2.5) < 0.1 and yaw_error(est.yaw_deg, 40.0) < 1.0


def test_online_mode_searches_the_prior_region_and_neighbours_first():
    rng = np.random.default_rng(7)
    db = _region_db(rng)
    q = query(db, (4.0, 3.0), 180.0, [0.0], rng)
    params = LocalizeParams()
    cold = localize_regions(db, q, CAMERA, HEIGHT, params, np.random.default_rng(0))
    warm = localize_regions(db, q, CAMERA, HEIGHT, params, np.random.default_rng(0), prior_region=1)
    assert warm.success and warm.region == 2
    assert warm.descriptors_searched == 3 * K < cold.descriptors_searched == db.n_descriptors
    lost = localize_regions(db, q, CAMERA, HEIGHT, params, np.random.default_rng(0), prior_region=0)
    assert lost.success and lost.region == 2  # west wall not in 0's neighbourhood: global voting
    assert lost.descriptors_searched == 3 * K + db.n_descriptors


def test_full_database_localizes_a_rig_and_a_single_image():
    rng = np.random.default_rng(8)
    db = database(400, rng)
    for offsets in ([0.0, 90.0, 180.0, 270.0], [90.0]):
        q = query(db, (2.0, 4.0), 250.0, offsets, rng)
        for solver in ("planar", "pnp"):
            est = localize_full(db, q, CAMERA, HEIGHT, LocalizeParams(solver=solver), np.random.default_rng(0))
            assert est.success and est.region == -1, (offsets, solver)
            assert np.hypot(est.x - 2.0, est.y - 4.0) < 0.05 and yaw_error(est.yaw_deg, 250.0) < 0.5


def test_a_query_that_matches_nothing_is_a_failure_not_a_pose():
    rng = np.random.default_rng(9)
    db = _region_db(rng)
    kp = rng.uniform((0, 0), (640, 480), (80, 2))
    q = Query((kp,), (descriptors(80, rng),), (0.0,))
    for est in (localize_regions(db, q, CAMERA, HEIGHT, LocalizeParams(), np.random.default_rng(0)),
                localize_full(db, q, CAMERA, HEIGHT, LocalizeParams(), np.random.default_rng(0))):
        assert not est.success and est.region == -1 and np.isnan([est.x, est.y, est.yaw_deg]).all()


def test_nearest_pose_returns_the_best_matching_database_image():
    rng = np.random.default_rng(10)
    base = database(200, rng)
    db = LandmarkDatabase("full", base.point_id, base.xyz, base.descriptors, base.descriptor_point,
                          descriptor_image=(np.arange(200) >= 120).astype(np.int64), images=("a.png", "b.png"))
    poses = ImagePoses(np.array([1.0, 2.0]), np.array([1.0, 3.0]), np.array([0.0, 90.0]))
    seen = db.descriptors[120:170] + rng.normal(0, 10, (50, 128)).astype(np.float32)
    q = Query((rng.uniform(0, 400, (50, 2)),), (seen,), (270.0,))
    est = nearest_pose(db, poses, q, LocalizeParams())
    assert est.success and (est.x, est.y) == (2.0, 3.0) and est.yaw_deg == pytest.approx(180.0)
    assert est.n_inliers == 50


def test_refine_with_all_matches_uses_the_other_regions_landmarks():
    rng = np.random.default_rng(11)
    db = _region_db(rng)
    q = query(db, (3.5, 2.5), 40.0, [0.0, 90.0, 180.0, 270.0], rng, noise_px=1.0)
    one = localize_regions(db, q, CAMERA, HEIGHT, LocalizeParams(), np.random.default_rng(0))
    every = localize_regions(db, q, CAMERA, HEIGHT, LocalizeParams(refine_with_all_matches=True),
                             np.random.default_rng(0))
    assert one.success and every.success and every.region == one.region
    assert one.n_inliers <= K < every.n_inliers
    assert np.hypot(every.x - 3.5, every.y - 2.5) < 0.05 and yaw_error(every.yaw_deg, 40.0) < 0.5
