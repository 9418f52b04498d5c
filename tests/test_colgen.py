"""The column-generation lower bound and the price-and-branch improvement phase: the bound never
exceeds the exact optimum, and the improvement keeps every guarantee and never adds a region."""

from __future__ import annotations

from decomposition_worlds import figure_3_1, worlds
from hypothesis import given, settings
from hypothesis import strategies as st

from landmarkdb.decomposition import check_decomposition, decompose, largest_hole
from landmarkdb.decomposition.colgen import ColgenParams, improve, lower_bound
from landmarkdb.decomposition.exact import solve_exact

# Small limits: the worlds here are tiny; a small pricing node limit also exercises the bound
# taken from unexplored nodes.
PARAMS = ColgenParams(rounds=20, columns=20, pricing_nodes=5000, mip_max_nodes=200, cut_rounds=10,
                      smoothing=0.5)
TIGHT = ColgenParams(rounds=3, columns=2, pricing_nodes=3, mip_max_nodes=1, cut_rounds=1,
                     smoothing=0.5)


@settings(max_examples=30, deadline=None)
@given(world=worlds(max_side=6, max_features=10), k=st.integers(1, 3), eps=st.integers(0, 1),
       delta=st.integers(0, 2), seed=st.integers(0, 1000), tight=st.booleans())
def test_bound_never_exceeds_the_exact_optimum(world, k, eps, delta, seed, tight):
    start = decompose(world, "SC+LS", k, eps, delta, rng=seed)
    res = solve_exact(world, k, eps, time_limit=20, delta=delta)
    assert res.status == "optimal"
    bound = lower_bound(world, k, eps, delta, start, TIGHT if tight else PARAMS)
    assert bound.bound <= res.regions <= len(start)
    assert bound.lp_bound <= bound.master + 1e-6


@settings(max_examples=30, deadline=None)
@given(world=worlds(max_side=7, max_features=12), k=st.integers(1, 3), eps=st.integers(0, 2),
       delta=st.integers(0, 3), seed=st.integers(0, 1000), tight=st.booleans())
def test_improvement_keeps_the_guarantees_and_never_adds_a_region(world, k, eps, delta, seed,
                                                                  tight):
    params = TIGHT if tight else PARAMS
    plain = decompose(world, "SC+LS", k, eps, delta, rng=seed)
    better = decompose(world, "SC+LS", k, eps, delta, rng=seed, improve=params)
    assert check_decomposition(world, better, k, eps, delta) == []
    assert largest_hole(world, better, k, eps) <= delta
    assert len(better) <= len(plain)
    assert len(better) >= lower_bound(world, k, eps, delta, plain, params).bound
    again = decompose(world, "SC+LS", k, eps, delta, rng=seed, improve=params)
    assert [r.tolist() for r in again.regions] == [r.tolist() for r in better.regions]


def test_improvement_reaches_the_optimum_of_figure_3_1():
    """The 4-region cover {2, 4, 6, 8} improves to the 2-region optimum {1, 5}, and the bound
    proves it optimal."""
    world = figure_3_1()
    start = decompose(world, "B.2", 1, rng=0)
    better, bound = improve(world, 1, 0, 0, start, PARAMS)
    assert len(better) == 2 and bound.bound == 2 and bound.converged
    assert check_decomposition(world, better, 1) == []
