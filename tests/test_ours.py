"""SC+LS (decomposition/ours.py): validity on generated worlds, the thesis's examples, the hole
rule, the local-search moves, and reproducibility."""

from __future__ import annotations

import numpy as np
from decomposition_worlds import (as_lists, figure_3_1, figure_3_2, figure_4_1, path_world,
                                  random_world, worlds)
from hypothesis import given, settings
from hypothesis import strategies as st
from numba.typed import List

from landmarkdb.decomposition import check_decomposition, coverage, decompose
from landmarkdb.decomposition.exact import solve_exact
from landmarkdb.decomposition.ours import _local_search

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
    dec = decompose(world, NAME, k, eps, delta, rng=seed, holes="thesis")
    assert check_decomposition(world, dec, k, eps, delta, holes="thesis") == []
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
    dec = decompose(world, NAME, k=1, delta=2, holes="thesis")
    assert [r.tolist() for r in dec.regions] == [[0, 1, 2, 3]]
    assert [h.tolist() for h in dec.holes] == [[4, 5]]
    assert [f.tolist() for f in dec.hole_features] == [[1]]
    assert len(decompose(world, NAME, k=1, delta=1, holes="thesis")) == 2


def _pool(*regions):
    return List([np.array(r, dtype=np.int32) for r in regions])


def _search(pool, in_sol, n, delta, hole_of=None):
    hole_of = np.full(n, -1, dtype=np.int64) if hole_of is None else hole_of
    in_sol = np.array(in_sol)
    return _local_search(pool, in_sol, n, delta, 10, hole_of), in_sol.tolist(), hole_of.tolist()


def test_exchange_adds_one_region_to_drop_two_without_losing_a_pose():
    saved, in_sol, _ = _search(_pool([0, 1], [2, 3], [0, 1, 2, 3], [3, 4]),
                               [True, True, False, True], 5, 0)
    assert saved == 1 and in_sol == [False, False, True, True]
    # a region that would make only one other redundant is not taken
    saved, in_sol, _ = _search(_pool([0, 1], [2, 3], [0, 1, 2]), [True, True, False], 4, 0)
    assert saved == 0 and in_sol == [True, True, False]


def test_exchange_may_lose_up_to_delta_poses_per_dropped_region():
    pool = _pool([0, 1, 2, 3], [4, 5, 6, 7], [1, 2, 3, 4, 5, 6])
    saved, in_sol, hole_of = _search(pool, [True, True, False], 8, 1)
    assert saved == 1 and in_sol == [False, False, True]
    assert hole_of == [0, -1, -1, -1, -1, -1, -1, 1]  # each lost pose certified by its region
    assert _search(pool, [True, True, False], 8, 0)[:2] == (0, [True, True, False])


def test_swap_that_only_raises_coverage():
    holes = np.array([-1, -1, -1, 1, 1])  # poses 3, 4: a hole group of region 1
    saved, in_sol, hole_of = _search(_pool([0, 1, 2], [1, 2, 3, 4]), [True, False], 5, 1, holes)
    assert saved == 0 and in_sol == [False, True] and hole_of[0] == 0


def test_same_seed_same_decomposition():
    world = random_world(np.random.default_rng(4), 10, 10, 40)
    first = as_lists(decompose(world, NAME, k=3, eps=1, delta=2, rng=np.random.default_rng(7)))
    assert first == as_lists(decompose(world, NAME, k=3, eps=1, delta=2, rng=np.random.default_rng(7)))
