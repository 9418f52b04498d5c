"""SC+LS (decomposition/ours.py): validity on generated worlds, the thesis's examples, the hole
rule, the pool search move, and reproducibility."""

from __future__ import annotations

import numpy as np
from decomposition_worlds import (as_lists, figure_3_1, figure_3_2, figure_4_1, path_world,
                                  random_world, worlds)
from hypothesis import given, settings
from hypothesis import strategies as st
from numba.typed import List

from landmarkdb.decomposition import check_decomposition, coverage, decompose
from landmarkdb.decomposition.exact import solve_exact
from landmarkdb.decomposition.ours import _pool_search

NAME = "SC+LS"


def _unique_counts(dec, n):
    cover = np.zeros(n, dtype=int)
    for r in dec.regions:
        cover[r] += 1
    return [int((cover[r] == 1).sum()) for r in dec.regions]


@settings(max_examples=40, deadline=None)
@given(world=worlds(), k=st.integers(1, 4), eps=st.integers(0, 2), delta=st.integers(0, 4),
       seed=st.integers(0, 2**16))
def test_valid_decomposition_with_the_hole_rule_as_final_state(world, k, eps, delta, seed):
    dec = decompose(world, NAME, k, eps, delta, rng=seed)
    assert check_decomposition(world, dec, k, eps, delta) == []
    if delta == 0:
        assert coverage(world, dec, k, eps) == 1.0 and dec.holes == []
    if eps == 0:  # on the 0-instance every kept region uniquely covers more than delta poses
        assert all(u > delta for u in _unique_counts(dec, world.n_poses))


def test_thesis_examples_reach_the_optimum():
    for world, k in ((figure_3_1(), 1), (figure_3_2(), 2), (figure_4_1(), 1)):
        dec = decompose(world, NAME, k)
        assert check_decomposition(world, dec, k) == []
        assert len(dec) == solve_exact(world, k).regions


def test_hole_rule_drops_a_region_covering_at_most_delta_poses_alone():
    world = path_world([{0}, {0}, {0}, {0}, {1}, {1}])
    dec = decompose(world, NAME, k=1, delta=2)
    assert [r.tolist() for r in dec.regions] == [[0, 1, 2, 3]]
    assert [h.tolist() for h in dec.holes] == [[4, 5]]
    assert [f.tolist() for f in dec.hole_features] == [[1]]
    assert len(decompose(world, NAME, k=1, delta=1)) == 2


def test_pool_search_adds_one_region_to_drop_two():
    pool = List([np.array(r, dtype=np.int32) for r in ([0, 1], [2, 3], [0, 1, 2, 3], [3, 4])])
    in_sol = np.array([True, True, False, True])
    assert _pool_search(pool, in_sol, 5, 10) == 1
    assert in_sol.tolist() == [False, False, True, True]
    # a region that would make only one other redundant is not taken
    in_sol = np.array([True, False, False, True])
    pool2 = List([np.array(r, dtype=np.int32) for r in ([0, 1], [2], [0, 1, 2], [3, 4])])
    assert _pool_search(pool2, in_sol, 5, 10) == 0 and in_sol.tolist() == [True, False, False, True]


def test_same_seed_same_decomposition():
    world = random_world(np.random.default_rng(4), 10, 10, 40)
    first = as_lists(decompose(world, NAME, k=3, eps=1, delta=2, rng=np.random.default_rng(7)))
    assert first == as_lists(decompose(world, NAME, k=3, eps=1, delta=2, rng=np.random.default_rng(7)))
