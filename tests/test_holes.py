"""Bounded holes: every connected patch of uncovered k-coverable poses has ≤ δ poses,
``check_decomposition`` verifies it, and the thesis's rule stays available under its own name."""

from __future__ import annotations

import numpy as np
import pytest
from decomposition_worlds import path_world, random_world

from landmarkdb.decomposition import (ALGORITHMS, check_decomposition, coverage, decompose,
                                      hole_components, largest_hole)
from landmarkdb.decomposition.exact import solve_exact
from landmarkdb.errors import InputError
from landmarkdb.world import Decomposition


def _staircase():
    """20 poses on a path, pose i sees features i..i+4: with k = 4 a region is at most 2 poses."""
    return path_world([set(range(i, i + 5)) for i in range(20)])


@pytest.mark.parametrize("name", ALGORITHMS)
def test_the_thesis_rule_leaves_the_whole_staircase_one_hole(name):
    world = _staircase()
    dec = decompose(world, name, k=4, delta=2, holes="thesis")
    assert len(dec) == 0 and largest_hole(world, dec, k=4) == 20
    assert check_decomposition(world, dec, k=4, delta=2, holes="thesis") == []
    problems = check_decomposition(world, dec, k=4, delta=2)  # bounded, the default
    assert problems[0] == ("20 k-coverable poses not ε-covered by any region lie in holes (connected "
                           "uncovered patches) larger than delta=2: 1 holes, the largest has 20 poses")


@pytest.mark.parametrize("name", ALGORITHMS)
def test_every_algorithm_bounds_the_staircase_holes(name):
    world = _staircase()
    dec = decompose(world, name, k=4, delta=2)
    assert check_decomposition(world, dec, k=4, delta=2) == []
    assert largest_hole(world, dec, k=4) <= 2 and all(len(h) <= 2 for h in dec.holes)
    # 4 regions of <= 2 poses leave >= 12 poses in <= 5 gaps, one of them > 2: 5 is the minimum
    assert 5 <= len(dec) <= 10
    complete = decompose(world, name, k=4, delta=0)
    assert coverage(world, complete, k=4) == 1.0 and len(complete) >= solve_exact(world, 4).regions


def test_the_staircase_optimum_covers_everything_with_ten_regions():
    res = solve_exact(_staircase(), k=4)
    assert res.status == "optimal" and res.regions == 10


def test_holes_are_the_connected_uncovered_k_coverable_patches():
    # pose 3 sees nothing: it separates the uncovered poses 1-2 from 4-5
    world = path_world([{0}, {1}, {1}, set(), {1}, {1}, {0}])
    regions = [np.array([0]), np.array([6])]
    assert [h.tolist() for h in hole_components(world, regions, k=1)] == [[1, 2], [4, 5]]
    listed = Decomposition(regions, [np.array([0]), np.array([0])],
                           [np.array([1, 2]), np.array([4, 5])], [])
    assert check_decomposition(world, listed, k=1, delta=2) == []
    assert any("larger than delta=1" in p for p in check_decomposition(world, listed, k=1, delta=1))
    wrong = Decomposition(regions, listed.features, [np.array([1, 2, 4, 5])], [])
    assert any("not the 2 connected components" in p
               for p in check_decomposition(world, wrong, k=1, delta=2))


@pytest.mark.parametrize("delta", [1, 3, 6])
def test_bounded_holes_on_a_random_world_with_eps(delta):
    world = random_world(np.random.default_rng(3), 12, 12, 30)
    for name in ALGORITHMS:
        dec = decompose(world, name, k=2, eps=1, delta=delta, rng=1)
        assert check_decomposition(world, dec, k=2, eps=1, delta=delta) == [], name
        assert largest_hole(world, dec, k=2, eps=1) <= delta


def test_unknown_hole_mode_is_an_input_error():
    with pytest.raises(InputError, match="holes"):
        decompose(_staircase(), "B.2", k=4, delta=2, holes="strict")
