"""Localizers on synthetic databases, with config.yaml's localizer parameters: region voting and
hypotheses scored on every match, the on-line mode from a prior, the flat localizer with a prior
radius, nearest pose, failures reported as failures."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import yaml
from localize_scenes import CAMERA, HEIGHT, database, descriptors, project, query, yaw_error

from landmarkdb.localize import (ImagePoses, LandmarkDatabase, LocalizeParams, Prior, Query, Seen,
                                 localize_full, localize_regions, make_regions, nearest_pose)
from landmarkdb.localize.localizer import candidate_regions

CONFIG = yaml.safe_load((Path(__file__).resolve().parents[1] / "config.yaml").read_text())
PARAMS = LocalizeParams(**CONFIG["localize"]["localizer"])  # what the pipeline runs
K = 6
# nodes (poses) of the regions: four corners of the floor and one off-centre pose
NODE_XY = np.array([[6.0, 1.5], [6.0, 4.5], [2.0, 4.5], [2.0, 1.5], [2.5, 2.5]])


def _wall(name: str, n: int, rng) -> np.ndarray:
    """n points on one wall of the 8 m x 6 m room, away from the corners."""
    t, z = rng.uniform(1.0, 5.0, n), rng.uniform(0.3, 2.3, n)
    return {"west": np.c_[np.zeros(n), t, z], "east": np.c_[np.full(n, 8.0), t, z],
            "south": np.c_[t + 1.5, np.zeros(n), z], "north": np.c_[t + 1.5, np.full(n, 6.0), z]}[name]


def _region_db(rng) -> LandmarkDatabase:
    """Regions 0..3 with K landmarks on the east, north, west, south wall; region 4 has half on
    the west and half on the south wall. Regions overlap where they share a node: a ring
    0-1-2-3-0, and region 4 (node 4 only) inside region 2."""
    xyz = np.concatenate([_wall(w, K, rng) for w in ("east", "north", "west", "south")]
                         + [_wall("west", K // 2, rng), _wall("south", K // 2, rng)])
    n = len(xyz)
    rows = tuple(np.arange(r * K, (r + 1) * K) for r in range(5))
    nodes = (np.array([0, 1]), np.array([1, 2]), np.array([2, 3, 4]), np.array([3, 0]), np.array([4]))
    regions = make_regions(rows, np.full(5, K), nodes, np.arange(5), NODE_XY)
    return LandmarkDatabase("regions", np.arange(n, dtype=np.int64), xyz, descriptors(n, rng),
                            np.arange(n, dtype=np.int64), regions)


def test_the_overlap_graph_and_the_region_holding_a_position():
    db = _region_db(np.random.default_rng(0))
    reg = db.regions
    assert [n.tolist() for n in reg.neighbours] == [[1, 3], [0, 2], [1, 3, 4], [0, 2], [2]]
    assert reg.local[4].tolist() == sorted(reg.points[2].tolist() + reg.points[4].tolist())
    assert reg.holding(2.6, 2.4) == 4  # node 4 is held by regions 2 and 4: 4 is centred on it
    assert reg.holding(5.9, 4.4) in (0, 1) and reg.holding(np.nan, 1.0) == -1
    assert reg.radius(4, 2.5, 2.5) == pytest.approx(np.hypot(0.5, 2.0))  # farthest node of 2 and 4


def test_region_localizer_finds_a_single_image_and_reports_the_region_holding_it():
    rng = np.random.default_rng(5)
    db = _region_db(rng)
    q = query(db, (4.0, 3.0), 180.0, [0.0], rng)  # one image facing the west wall
    est = localize_regions(db, q, CAMERA, HEIGHT, PARAMS, np.random.default_rng(0))
    assert est.success and est.region == db.regions.holding(est.x, est.y)
    assert np.hypot(est.x - 4.0, est.y - 3.0) < 0.05 and yaw_error(est.yaw_deg, 180.0) < 0.5
    assert est.n_inliers >= PARAMS.min_inliers and est.descriptors_searched == db.n_descriptors
    assert est.cpu_seconds > 0 and est.bytes_touched == db.nbytes


@pytest.mark.parametrize("solver", ["planar", "pnp"])
def test_region_rig_query_with_either_solver(solver):
    rng = np.random.default_rng(6)
    db = _region_db(rng)
    q = query(db, (3.5, 2.5), 40.0, [0.0, 90.0, 180.0, 270.0], rng)
    est = localize_regions(db, q, CAMERA, HEIGHT, replace(PARAMS, solver=solver), np.random.default_rng(0))
    assert est.success
    assert np.hypot(est.x - 3.5, est.y - 2.5) < 0.1 and yaw_error(est.yaw_deg, 40.0) < 1.0


def _wall_regions(rng, k: int = 10) -> LandmarkDatabase:
    """One region of k landmarks per wall (east, north, west, south), none overlapping another."""
    xyz = np.concatenate([_wall(w, k, rng) for w in ("east", "north", "west", "south")])
    rows = tuple(np.arange(r * k, (r + 1) * k) for r in range(4))
    regions = make_regions(rows, np.full(4, k), tuple(np.array([r]) for r in range(4)), np.arange(4), NODE_XY[:4])
    n = len(xyz)
    return LandmarkDatabase("walls", np.arange(n, dtype=np.int64), xyz, descriptors(n, rng),
                            np.arange(n, dtype=np.int64), regions)


def test_a_hypothesis_is_scored_on_every_match_and_a_good_one_stops_the_search():
    rng = np.random.default_rng(11)
    db = _wall_regions(rng)
    q = query(db, (3.5, 2.5), 40.0, [0.0, 90.0, 180.0, 270.0], rng, noise_px=1.0)
    params = replace(PARAMS, max_candidates=1)
    est = localize_regions(db, q, CAMERA, HEIGHT, params, np.random.default_rng(0))
    assert est.success and est.candidates == 1  # the first region's pose explains most matches
    assert est.n_inliers > 10  # inliers over every wall's matches, not the region's own k
    assert np.hypot(est.x - 3.5, est.y - 2.5) < 0.05 and yaw_error(est.yaw_deg, 40.0) < 0.5


def test_a_region_voted_first_with_wrong_geometry_loses_to_the_pose_of_all_matches():
    rng = np.random.default_rng(12)
    db = _wall_regions(rng)
    q = query(db, (3.5, 2.5), 40.0, [0.0, 90.0, 180.0, 270.0], rng, noise_px=1.0)
    params = replace(PARAMS, max_candidates=1)
    seen = np.zeros(db.n_points, bool)
    for o in (0.0, 90.0, 180.0, 270.0):
        seen[project(db.xyz, np.array([3.5, 2.5, HEIGHT]), 40.0 + o)[1]] = True
    first = candidate_regions(db, seen, params)
    assert len(first) < 4  # the walls are not all seen alike: some region leads the vote
    xyz = db.xyz.copy()
    for r in first:  # the landmarks of the regions solved first sit at wrong 3-D positions
        xyz[db.regions.points[r]] = rng.uniform([0, 0, 0], [8, 6, 2.6], (len(db.regions.points[r]), 3))
    est = localize_regions(replace(db, xyz=xyz), q, CAMERA, HEIGHT, params, np.random.default_rng(0))
    assert est.success and est.candidates == len(first) + 1  # then the fit on all matches
    assert np.hypot(est.x - 3.5, est.y - 2.5) < 0.05 and yaw_error(est.yaw_deg, 40.0) < 0.5


def test_candidates_tied_with_the_last_are_all_tried_never_cut_by_id():
    db = _region_db(np.random.default_rng(1))
    matched = np.ones(db.n_points, bool)  # a rig seeing everything: every region has K votes
    # region 2's neighbourhood (it overlaps 1, 3 and 4) has most support: first, and alone at 1
    assert candidate_regions(db, matched, replace(PARAMS, max_candidates=1)).tolist() == [2]
    # at 2, regions 0, 1 and 3 tie for the second place (votes and support): all three are solved
    order = candidate_regions(db, matched, replace(PARAMS, max_candidates=2))
    assert order[0] == 2 and sorted(order[1:].tolist()) == [0, 1, 3]
    matched[db.regions.points[1]] = False
    assert 1 not in candidate_regions(db, matched, PARAMS).tolist()  # no vote: no candidate


def test_online_mode_searches_the_neighbourhood_of_the_region_holding_the_prior():
    rng = np.random.default_rng(7)
    db = _region_db(rng)
    q = query(db, (4.0, 3.0), 180.0, [0.0], rng)
    cold = localize_regions(db, q, CAMERA, HEIGHT, PARAMS, np.random.default_rng(0))
    warm = localize_regions(db, q, CAMERA, HEIGHT, PARAMS, np.random.default_rng(0), Prior(2.5, 2.5, np.nan))
    assert warm.success and warm.prior_used
    local = len(db.regions.local[4])  # regions 4 and 2: the west wall's landmarks
    assert warm.descriptors_searched == local < cold.descriptors_searched == db.n_descriptors
    assert warm.bytes_touched < cold.bytes_touched
    lost = localize_regions(db, q, CAMERA, HEIGHT, PARAMS, np.random.default_rng(0), Prior(6.0, 1.6, np.nan))
    assert lost.success and not lost.prior_used  # prior at the east wall: fell back to every region
    assert lost.descriptors_searched == len(db.regions.local[db.regions.holding(6.0, 1.6)]) + db.n_descriptors


def test_flat_localizer_with_a_prior_radius_searches_what_nearby_poses_see():
    rng = np.random.default_rng(8)
    base = database(400, rng)
    west = base.xyz[:, 0] < 4.0  # pose 0 at (2, 3) sees the western half, pose 1 at (6, 3) the rest
    inc = sp.csr_array(np.vstack([west, ~west]))
    db = replace(base, seen=Seen(np.array([[2.0, 3.0], [6.0, 3.0]]), inc))
    q = query(db, (2.5, 3.0), 180.0, [0.0], rng)
    near = localize_full(db, q, CAMERA, HEIGHT, PARAMS, np.random.default_rng(0), Prior(2.2, 3.0, np.nan, 1.0))
    assert near.success and near.prior_used and near.descriptors_searched == int(west.sum())
    assert np.hypot(near.x - 2.5, near.y - 3.0) < 0.05
    with pytest.raises(ValueError, match="radius"):
        localize_full(base, q, CAMERA, HEIGHT, PARAMS, np.random.default_rng(0), Prior(2.2, 3.0, np.nan, 1.0))


def test_full_database_localizes_a_rig_and_a_single_image():
    rng = np.random.default_rng(8)
    db = database(400, rng)
    for offsets in ([0.0, 90.0, 180.0, 270.0], [90.0]):
        q = query(db, (2.0, 4.0), 250.0, offsets, rng)
        for solver in ("planar", "pnp"):
            est = localize_full(db, q, CAMERA, HEIGHT, replace(PARAMS, solver=solver), np.random.default_rng(0))
            assert est.success and est.region == -1, (offsets, solver)
            assert np.hypot(est.x - 2.0, est.y - 4.0) < 0.05 and yaw_error(est.yaw_deg, 250.0) < 0.5


def test_a_query_that_matches_nothing_is_a_failure_not_a_pose():
    rng = np.random.default_rng(9)
    db = _region_db(rng)
    kp = rng.uniform((0, 0), (640, 480), (80, 2))
    q = Query((kp,), (descriptors(80, rng),), (0.0,))
    for est in (localize_regions(db, q, CAMERA, HEIGHT, PARAMS, np.random.default_rng(0)),
                localize_full(db, q, CAMERA, HEIGHT, PARAMS, np.random.default_rng(0))):
        assert not est.success and est.region == -1 and np.isnan([est.x, est.y, est.yaw_deg]).all()


def test_nearest_pose_returns_the_best_matching_database_image():
    rng = np.random.default_rng(10)
    base = database(200, rng)
    db = LandmarkDatabase("full", base.point_id, base.xyz, base.descriptors, base.descriptor_point,
                          descriptor_image=(np.arange(200) >= 120).astype(np.int64), images=("a.png", "b.png"))
    poses = ImagePoses(np.array([1.0, 2.0]), np.array([1.0, 3.0]), np.array([0.0, 90.0]))
    seen = db.descriptors[120:170] + rng.normal(0, 10, (50, 128)).astype(np.float32)
    q = Query((rng.uniform(0, 400, (50, 2)),), (seen,), (270.0,))
    est = nearest_pose(db, poses, q, PARAMS)
    assert est.success and (est.x, est.y) == (2.0, 3.0) and est.yaw_deg == pytest.approx(180.0)
    assert est.n_inliers == 50
