"""The exact optimum: the candidate family against brute force, the thesis's examples, and the
MILP against every heuristic on generated worlds."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.sparse as sp
from decomposition_worlds import figure_3_1, figure_3_2, figure_4_1, path_world, random_world, worlds
from hypothesis import given, settings
from hypothesis import strategies as st

from landmarkdb.decomposition import (ALGORITHMS, check_decomposition, coverage, decompose,
                                      largest_hole)
from landmarkdb.decomposition.exact import candidate_regions, not_dominated, solve_exact
from landmarkdb.decomposition.incidence import Incidence, area, components
from landmarkdb.errors import InputError
from landmarkdb.pose_graph import grid_adjacency
from landmarkdb.world import Decomposition, World


def _brute_force(world, k) -> set[frozenset[int]]:
    """Maximal components of area(L) over all k-subsets L, by enumeration."""
    inc = Incidence.from_world(world)
    found = set()
    for subset in itertools.combinations(range(inc.n_features), k):
        inside = area(inc, list(subset))
        if len(inside):
            found |= {frozenset(c.tolist()) for c in components(inc, inside)}
    return {s for s in found if not any(s < t for t in found)}


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 3))
def test_candidates_are_the_maximal_components_of_k_feature_intersections(seed, k):
    rng = np.random.default_rng(seed)
    world = random_world(rng, int(rng.integers(1, 8)), int(rng.integers(1, 8)),
                         int(rng.integers(1, 11)), noise=0.1)
    cands, complete = candidate_regions(world, k)
    assert complete
    assert {frozenset(c.tolist()) for c in cands} == _brute_force(world, k)


def test_dominance_drops_only_subsets_of_one_other_set():
    # {0, 1, 2} lies in the union of the two larger sets but in neither alone: it stays
    sets = [np.array([0, 1, 2]), np.array([0, 1, 5, 6]), np.array([0, 2, 7, 8]), np.array([5, 6])]
    assert not_dominated(sets, 9).tolist() == [True, True, True, False]


def test_figure_3_1_optimum_is_two_regions():
    world = figure_3_1()
    res = solve_exact(world, k=1)
    assert res.status == "optimal" and res.regions == 2
    assert check_decomposition(world, res.decomposition, k=1) == []
    assert sorted(int(f[0]) for f in res.decomposition.features) in ([1, 5], [3, 7])


def test_figure_3_2_optimum_is_three_regions():
    world = figure_3_2()
    res = solve_exact(world, k=2)
    assert res.status == "optimal" and res.regions == 3
    assert sorted(r.tolist() for r in res.decomposition.regions) == [[0], [1], [2, 3]]
    assert check_decomposition(world, res.decomposition, k=2) == []


def test_figure_4_1_optimum_is_the_minimum_set_cover():
    res = solve_exact(figure_4_1(), k=1)
    assert res.status == "optimal" and res.regions == 2
    assert sorted(int(f[0]) for f in res.decomposition.features) == [0, 3]


def test_eps_optimum_goes_through_the_reduction():
    # path of 7 poses; with eps = 1 the poses 1..5 keep feature 0, the ends keep nothing
    world = path_world([{0}] * 7 + [{1}] * 3)
    res = solve_exact(world, k=1, eps=1)
    assert res.status == "optimal" and res.regions == 2
    assert check_decomposition(world, res.decomposition, k=1, eps=1) == []
    assert coverage(world, res.decomposition, k=1, eps=1) == 1.0


@settings(max_examples=15, deadline=None)
@given(world=worlds(max_side=6, max_features=10), k=st.integers(1, 3), eps=st.integers(0, 1),
       seed=st.integers(0, 1000))
def test_milp_optimum_is_valid_and_never_worse_than_a_heuristic(world, k, eps, seed):
    res = solve_exact(world, k, eps, time_limit=20)
    assert res.status == "optimal"
    assert check_decomposition(world, res.decomposition, k, eps) == []
    assert coverage(world, res.decomposition, k, eps) == 1.0
    for name in ALGORITHMS:
        assert res.regions <= len(decompose(world, name, k, eps, 0, rng=seed)), name


def test_candidate_limit_is_reported_without_a_solution():
    world = random_world(np.random.default_rng(1), 8, 8, 12)
    res = solve_exact(world, k=2, node_limit=3)
    assert res.status == "candidate limit" and res.decomposition is None and res.regions is None


def test_bad_time_limit_is_an_input_error():
    with pytest.raises(InputError, match="time_limit"):
        solve_exact(figure_3_2(), k=2, time_limit=0)


def test_eps_optimum_is_solved_on_the_original_instance():
    # 3 x 7 grid, every pose sees {0, 1, 2, 3} except (0, 3) and (2, 3): one region, the grid
    # without those two poses, is a complete 1-overlapping cover (its neck (1, 3) is not covered,
    # and need not be: its ball holds the two blind poses). The reduced instance splits it in two.
    gi, gj = np.divmod(np.arange(21), 7)
    vis = np.ones((21, 4), dtype=bool)
    vis[(gi != 1) & (gj == 3)] = False
    world = World(grid_adjacency(gi, gj), sp.csr_array(vis))
    res = solve_exact(world, k=4, eps=1)
    assert res.status == "optimal" and res.regions == 1
    assert check_decomposition(world, res.decomposition, k=4, eps=1) == []
    assert coverage(world, res.decomposition, k=4, eps=1) == 1.0
    assert len(decompose(world, "B.2", k=4, eps=1)) == 2  # the reduction's answer


def _staircase():
    """20 poses on a path, pose i sees features i..i+4: with k = 4 a region is at most 2 poses."""
    return path_world([set(range(i, i + 5)) for i in range(20)])


def test_bounded_optimum_of_the_staircase_is_five_regions():
    # 4 regions of <= 2 poses leave >= 12 poses in <= 5 gaps, one of them > 2; 5 regions suffice
    world = _staircase()
    res = solve_exact(world, k=4, delta=2)
    assert res.status == "optimal" and res.regions == 5
    assert check_decomposition(world, res.decomposition, k=4, delta=2) == []
    assert solve_exact(world, k=4, delta=19).regions == 1  # one region leaves an 18-pose hole
    assert solve_exact(world, k=4, delta=20).regions == 0


def _brute_bounded(world, k, eps, delta) -> int:
    """Fewest candidate regions whose ε-covered sets leave every hole ≤ δ, by enumeration."""
    regions, _ = candidate_regions(world, k)
    for size in range(len(regions) + 1):
        for subset in itertools.combinations(regions, size):
            dec = Decomposition(list(subset), [np.zeros(0, dtype=np.int64)] * size)
            if largest_hole(world, dec, k, eps) <= delta:
                return size
    raise AssertionError("no cover")


@settings(max_examples=15, deadline=None)
@given(world=worlds(max_side=5, max_features=8), k=st.integers(1, 2), eps=st.integers(0, 1),
       delta=st.integers(1, 4))
def test_bounded_optimum_matches_brute_force_and_beats_every_algorithm(world, k, eps, delta):
    res = solve_exact(world, k, eps, time_limit=20, delta=delta)
    assert res.status == "optimal"
    assert check_decomposition(world, res.decomposition, k, eps, delta) == []
    if len(candidate_regions(world, k)[0]) <= 12:
        assert res.regions == _brute_bounded(world, k, eps, delta)
    for name in ALGORITHMS:
        assert res.regions <= len(decompose(world, name, k, eps, delta, rng=0)), name
