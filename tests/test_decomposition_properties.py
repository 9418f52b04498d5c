"""Property tests: every algorithm's output passes the checker on random worlds."""

from __future__ import annotations

import numpy as np
from decomposition_worlds import worlds
from hypothesis import given, settings
from hypothesis import strategies as st

from landmarkdb.decomposition import (ALGORITHMS, HOLE_MODES, SolverParams, check_decomposition,
                                      coverage, decompose, eliminate_redundant, largest_hole)


@settings(max_examples=40, deadline=None)
@given(world=worlds(), k=st.integers(1, 4), eps=st.integers(0, 2), delta=st.integers(0, 3),
       seed=st.integers(0, 2**16))
def test_every_algorithm_gives_a_valid_decomposition(world, k, eps, delta, seed):
    for name in ALGORITHMS:
        for holes in HOLE_MODES:
            dec = decompose(world, name, k, eps, delta, rng=seed, holes=holes)
            assert check_decomposition(world, dec, k, eps, delta, holes) == [], (name, holes)
            if delta == 0:
                assert coverage(world, dec, k, eps) == 1.0, name
                assert dec.holes == []
            if holes == "bounded":
                assert largest_hole(world, dec, k, eps) <= delta


@settings(max_examples=25, deadline=None)
@given(world=worlds(), k=st.integers(1, 4), delta=st.integers(0, 3), seed=st.integers(0, 2**16))
def test_b2_is_already_minimal(world, k, delta, seed):
    dec = ALGORITHMS["B.2"](world, k, delta, np.random.default_rng(seed), SolverParams())
    assert len(eliminate_redundant(dec, world.n_poses)) == len(dec)


@settings(max_examples=25, deadline=None)
@given(world=worlds(), k=st.integers(1, 4), seed=st.integers(0, 2**16))
def test_redundancy_elimination_keeps_coverage_and_leaves_a_minimal_cover(world, k, seed):
    raw = ALGORITHMS["A.3"](world, k, 0, np.random.default_rng(seed), SolverParams())
    dec = eliminate_redundant(raw, world.n_poses)
    assert coverage(world, dec, k) == coverage(world, raw, k) == 1.0
    count = np.zeros(world.n_poses, dtype=int)
    for r in dec.regions:
        count[r] += 1
    assert all(count[r].min() == 1 for r in dec.regions)  # each region is needed by some pose
