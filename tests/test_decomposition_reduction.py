"""The ε reduction (SPEC §1.6) against its definitions, computed the slow way with BFS balls."""

from __future__ import annotations

import numpy as np
from decomposition_worlds import worlds
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import connected_components

from landmarkdb.decomposition import (ALGORITHMS, SolverParams, area, common_features, components,
                                      eliminate_redundant, expand_regions, k_coverable,
                                      shrink_regions, shrink_visibility)
from landmarkdb.decomposition.incidence import Incidence
from landmarkdb.pose_graph import ball
from landmarkdb.world import World

SETTINGS = settings(max_examples=25, deadline=None)


def _sets(world: World) -> list[set[int]]:
    vis = world.visibility.tocsr()
    return [set(vis.indices[a:b].tolist()) for a, b in zip(vis.indptr[:-1], vis.indptr[1:])]


def _balls(world: World, eps: int) -> list[set[int]]:
    return [set(ball(world.adjacency, v, eps).tolist()) for v in range(world.n_poses)]


def _random_regions(world: World, rng: np.random.Generator) -> list[np.ndarray]:
    return [np.flatnonzero(rng.random(world.n_poses) < p) for p in (0.3, 0.6, 0.9)]


@SETTINGS
@given(world=worlds(), eps=st.integers(0, 3))
def test_shrink_visibility_is_the_ball_intersection(world, eps):
    sets, balls = _sets(world), _balls(world, eps)
    reduced = _sets(shrink_visibility(world, eps))
    assert reduced == [set.intersection(*(sets[w] for w in balls[v])) for v in range(world.n_poses)]


@SETTINGS
@given(world=worlds(), eps=st.integers(0, 3), k=st.integers(1, 4))
def test_k_coverable_counts_reduced_sets(world, eps, k):
    sets, balls = _sets(world), _balls(world, eps)
    expected = [len(set.intersection(*(sets[w] for w in b))) >= k for b in balls]
    assert k_coverable(world, k, eps).tolist() == expected


@SETTINGS
@given(world=worlds(), eps=st.integers(0, 3), seed=st.integers(0, 1000))
def test_expand_and_shrink_regions_match_their_definitions(world, eps, seed):
    balls = _balls(world, eps)
    regions = _random_regions(world, np.random.default_rng(seed))
    grown = expand_regions(world, regions, eps)
    shrunk = shrink_regions(world, regions, eps)
    for r, g, s in zip(regions, grown, shrunk):
        members = set(r.tolist())
        assert g.tolist() == sorted(set().union(*(balls[v] for v in members)))
        assert s.tolist() == sorted(v for v in members if balls[v] <= members)


@SETTINGS
@given(world=worlds(), eps=st.integers(1, 2), k=st.integers(1, 3), seed=st.integers(0, 1000))
def test_round_trip_expanded_solution_is_eps_overlapping_with_same_landmarks(world, eps, k, seed):
    """Theorem 4.2: a 0-solution of the reduced instance expands to an ε-solution; Lemma 4.3's
    identity common(R') = ∩_{v ∈ R} F̃_v holds for every region."""
    reduced = shrink_visibility(world, eps)
    dec = eliminate_redundant(ALGORITHMS["B.1"](reduced, k, 0, np.random.default_rng(seed), SolverParams()),
                              world.n_poses)
    inc, inc_red = Incidence.from_world(world), Incidence.from_world(reduced)
    balls = _balls(world, eps)
    grown = expand_regions(world, dec.regions, eps)
    for r, g, lm in zip(dec.regions, grown, dec.features):
        members = set(g.tolist())
        assert all(balls[v] <= members for v in r.tolist())  # every pose of R is ε-inside R'
        assert common_features(inc, g).tolist() == common_features(inc_red, r).tolist()
        assert set(lm.tolist()) <= set(common_features(inc, g).tolist())
        assert len(components(inc, g)) == 1
    covered = np.zeros(world.n_poses, bool)
    for r in dec.regions:
        covered[r] = True
    assert (covered >= k_coverable(world, k, eps)).all()  # the 0-solution covers V_k exactly


@SETTINGS
@given(world=worlds(), eps=st.integers(1, 2), seed=st.integers(0, 1000))
def test_shrinking_regions_keeps_their_common_features(world, eps, seed):
    """Lemma 4.3: ∩_{v ∈ R} F_v ⊆ ∩_{v ∈ R̃} F̃_v for R̃ = SHRINK_REGION(R)."""
    inc, inc_red = Incidence.from_world(world), Incidence.from_world(shrink_visibility(world, eps))
    regions = _random_regions(world, np.random.default_rng(seed))
    for r, s in zip(regions, shrink_regions(world, regions, eps)):
        if len(r) and len(s):
            before, after = common_features(inc, r), common_features(inc_red, s)
            assert set(before.tolist()) <= set(after.tolist())


@SETTINGS
@given(world=worlds(), seed=st.integers(0, 1000))
def test_area_and_components_match_scipy(world, seed):
    inc = Incidence.from_world(world)
    rng = np.random.default_rng(seed)
    feats = rng.choice(world.n_features, size=min(2, world.n_features), replace=False)
    dense = world.visibility.toarray()
    poses = np.flatnonzero(dense[:, feats].all(axis=1))
    assert area(inc, feats).tolist() == poses.tolist()
    parts = components(inc, poses)
    if len(poses) == 0:
        assert parts == []
        return
    n_comp, labels = connected_components(world.adjacency[poses][:, poses], directed=False)
    assert len(parts) == n_comp
    assert sorted(len(p) for p in parts) == sorted(np.bincount(labels).tolist())
    assert sorted(np.concatenate(parts).tolist()) == poses.tolist()
