"""check_decomposition and coverage: a valid answer passes, each kind of defect is reported."""

from __future__ import annotations

import numpy as np
import pytest
from decomposition_worlds import figure_3_1, path_world

from landmarkdb.decomposition import check_decomposition, coverage, k_coverable
from landmarkdb.world import Decomposition


def _dec(regions, features, holes=(), hole_features=()):
    a = [np.asarray(x, dtype=np.int64) for x in regions]
    f = [np.asarray(x, dtype=np.int64) for x in features]
    return Decomposition(a, f, [np.asarray(h, dtype=np.int64) for h in holes],
                         [np.asarray(x, dtype=np.int64) for x in hole_features])


def _corner_solution():
    world = figure_3_1()
    vis = world.visibility.toarray()
    return world, _dec([np.flatnonzero(vis[:, 1]), np.flatnonzero(vis[:, 5])], [[1], [5]])


def test_the_optimal_figure_3_1_cover_is_valid():
    world, dec = _corner_solution()
    assert check_decomposition(world, dec, k=1) == []
    assert coverage(world, dec, k=1) == 1.0


def test_missing_region_is_reported_with_coverage():
    world, dec = _corner_solution()
    half = _dec(dec.regions[:1], dec.features[:1])
    errors = check_decomposition(world, half, k=1)
    assert len(errors) == 1 and errors[0].startswith("27 k-coverable poses not")
    assert coverage(world, half, k=1) == pytest.approx(45 / 72)


def test_disconnected_region_is_reported():
    world = path_world([{0}, {0}, {1}, {0}])
    dec = _dec([[0, 1, 3], [2]], [[0], [1]])
    assert any("not connected" in e for e in check_decomposition(world, dec, k=1))


def test_feature_not_seen_from_a_pose_is_reported():
    world = path_world([{0}, {0}, {0, 1}])
    dec = _dec([[0, 1, 2]], [[1]])
    assert any("miss a landmark feature" in e for e in check_decomposition(world, dec, k=1))


def test_landmark_of_wrong_size_or_unsorted_region_is_reported():
    world = path_world([{0, 1}, {0, 1}])
    assert any("expected 2" in e for e in check_decomposition(world, _dec([[0, 1]], [[0]]), k=2))
    assert any("not sorted" in e for e in check_decomposition(world, _dec([[1, 0]], [[0, 1]]), k=2))
    assert check_decomposition(world, _dec([[0, 1]], [[0, 1]]), k=2) == []


def test_eps_overlap_needs_every_ball_inside_one_region():
    world = path_world([{0}] * 6)
    split = _dec([[0, 1, 2], [3, 4, 5]], [[0], [0]])
    assert check_decomposition(world, split, k=1, eps=0) == []
    assert any("not ε-covered" in e for e in check_decomposition(world, split, k=1, eps=1))
    overlapping = _dec([[0, 1, 2, 3], [2, 3, 4, 5]], [[0], [0]])
    assert check_decomposition(world, overlapping, k=1, eps=1) == []
    assert coverage(world, split, k=1, eps=1) == pytest.approx(4 / 6)


def test_poses_below_k_may_stay_uncovered():
    world = path_world([{0, 1}, {0, 1}, {0}])
    assert k_coverable(world, 2).tolist() == [True, True, False]
    assert check_decomposition(world, _dec([[0, 1]], [[0, 1]]), k=2) == []


def test_permitted_holes_need_a_valid_certificate():
    world = path_world([{0}, {0}, {0}, {0}, {1}, {1}])
    base = ([[0, 1, 2, 3]], [[0]])
    good = _dec(*base, holes=[[4, 5]], hole_features=[[1]])
    assert check_decomposition(world, good, k=1, delta=2, holes="thesis") == []
    assert any("larger than delta=1" in e
               for e in check_decomposition(world, good, k=1, delta=1, holes="thesis"))
    unlisted = _dec(*base)
    assert any("not a permitted hole" in e
               for e in check_decomposition(world, unlisted, k=1, delta=2, holes="thesis"))
    wrong_lm = _dec(*base, holes=[[4, 5]], hole_features=[[0]])  # feature 0 is not seen there
    assert any("not inside one connected" in e
               for e in check_decomposition(world, wrong_lm, k=1, delta=2, holes="thesis"))
    covered = _dec(*base, holes=[[3, 4, 5]], hole_features=[[1]])
    assert any("covered or not k-coverable" in e
               for e in check_decomposition(world, covered, k=1, delta=3, holes="thesis"))
    twice = _dec(*base, holes=[[4, 5], [5]], hole_features=[[1], [1]])
    assert any("more than one hole group" in e
               for e in check_decomposition(world, twice, k=1, delta=2, holes="thesis"))


def test_hole_group_split_across_components_is_reported():
    world = path_world([{1}, {0}, {1}, {0}, {0}, {0}])
    dec = _dec([[1], [3, 4, 5]], [[0], [0]], holes=[[0, 2]], hole_features=[[1]])
    assert any("not inside one connected" in e
               for e in check_decomposition(world, dec, k=1, delta=2, holes="thesis"))
