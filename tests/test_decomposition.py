"""The six algorithms on the thesis's examples and on hand-made cases for each rule."""

from __future__ import annotations

from itertools import combinations, product

import numpy as np
import pytest
import scipy.sparse as sp
from decomposition_worlds import (SET_COVER, as_lists, figure_3_1, figure_3_2, figure_4_1,
                                  path_world, random_world)

from landmarkdb.decomposition import (ALGORITHMS, SolverParams, check_decomposition, coverage,
                                      decompose, eliminate_redundant)
from landmarkdb.decomposition import _cover
from landmarkdb.errors import InputError
from landmarkdb.world import Decomposition, World

SEEDS = range(10)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_figure_3_1_every_algorithm_finds_the_two_region_optimum(name):
    world = figure_3_1()
    for seed in SEEDS:
        dec = decompose(world, name, k=1, rng=seed)
        assert check_decomposition(world, dec, k=1) == []
        assert len(dec) == 2, f"{name} seed {seed}"
        assert sorted(f.item() for f in dec.features) in ([1, 5], [3, 7])  # opposite corners


def test_figure_3_1_feature_choice_depends_on_the_seed():
    world = figure_3_1()
    choices = {tuple(f.item() for f in decompose(world, "B.2", 1, rng=s).features) for s in SEEDS}
    assert len(choices) > 1  # the first corner is a random tie among four


def _subpaths(n: int):
    return [list(range(a, b)) for a in range(n) for b in range(a + 1, n + 1)]


def test_figure_3_2_fewest_regions_is_not_fewest_features():
    world = figure_3_2()
    sets = [set(world.visibility[[v]].indices) for v in range(4)]
    regions = [(r, set.intersection(*(sets[v] for v in r))) for r in _subpaths(4)]
    usable = [(r, c) for r, c in regions if len(c) >= 2]

    def covers(choice):
        return set().union(*(set(r) for r, _ in choice)) == set(range(4))

    def min_features(choice):  # fewest distinct features over all landmark choices
        options = [list(combinations(sorted(c), 2)) for _, c in choice]
        best = None
        for pick in product(*options):
            used = set().union(*pick)
            best = len(used) if best is None else min(best, len(used))
        return best

    solutions = [c for d in range(1, 5) for c in combinations(usable, d) if covers(c)]
    fewest_regions = min(len(s) for s in solutions)
    assert fewest_regions == 3
    assert {min_features(s) for s in solutions if len(s) == 3} == {6}
    assert min(min_features(s) for s in solutions) == 5


@pytest.mark.parametrize("name", ["A.1", "A.2", "A.3", "C"])
def test_figure_3_2_growing_and_c_find_three_regions(name):
    world = figure_3_2()
    for seed in SEEDS:
        dec = decompose(world, name, k=2, rng=seed)
        assert check_decomposition(world, dec, k=2) == []
        assert sorted(r.tolist() for r in dec.regions) == [[0], [1], [2, 3]]
        assert len(set(np.concatenate(dec.features).tolist())) == 6


@pytest.mark.parametrize("name", ["B.1", "B.2"])
def test_figure_3_2_shrinking_depends_on_the_first_tie(name):
    """B.x's first feature is a 4-way tie (1, 4, 5, 6 are each seen twice); only 5 or 6 lead to the
    optimum, the others split C and D into singletons."""
    world = figure_3_2()
    counts = set()
    for seed in range(20):
        dec = decompose(world, name, k=2, rng=seed)
        assert check_decomposition(world, dec, k=2) == []
        counts.add(len(dec))
        if len(dec) == 3:
            assert [2, 3] in [r.tolist() for r in dec.regions]
    assert counts == {3, 4}


def test_figure_4_1_decompositions_are_set_covers():
    world = figure_4_1()
    found = {}
    for name in ALGORITHMS:
        for seed in SEEDS:
            dec = decompose(world, name, k=1, rng=seed)
            assert check_decomposition(world, dec, k=1) == []
            cover = [int(f[0]) for f in dec.features]  # feature j <-> subset S_j
            for region, j in zip(dec.regions, cover):
                assert set(region.tolist()) - {4} <= SET_COVER[j]
            assert set().union(*(SET_COVER[j] for j in cover)) == {0, 1, 2, 3}
            found.setdefault(name, set()).add(len(dec))
            if len(dec) == 2:
                assert sorted(cover) == [0, 3]  # the unique optimum {A, B}, {C, D}
    assert all(found[n] == {2} for n in ("A.1", "A.2", "A.3"))
    assert all(min(found[n]) == 2 for n in ALGORITHMS)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_hole_rule_rejects_a_region_covering_at_most_delta_new_poses(name):
    # poses 0-3 see feature 0; poses 4-5 see feature 1, which would cover 2 new poses
    world = path_world([{0}, {0}, {0}, {0}, {1}, {1}])
    dec = decompose(world, name, k=1, delta=2, holes="thesis")
    assert [r.tolist() for r in dec.regions] == [[0, 1, 2, 3]]
    assert [h.tolist() for h in dec.holes] == [[4, 5]]
    assert [f.tolist() for f in dec.hole_features] == [[1]]
    assert coverage(world, dec, k=1) == pytest.approx(4 / 6)
    assert check_decomposition(world, dec, k=1, delta=2, holes="thesis") == []
    assert any("larger than delta=1" in e
               for e in check_decomposition(world, dec, k=1, delta=1, holes="thesis"))
    relaxed = decompose(world, name, k=1, delta=1, holes="thesis")  # 2 new poses > 1: accepted
    assert len(relaxed) == 2 and coverage(world, relaxed, k=1) == 1.0


def test_hole_rule_counts_only_unassigned_poses():
    # feature 1 is seen by 3 poses, but 3 and 4 are already covered: only pose 5 is new
    world = path_world([{0}, {0}, {0}, {0, 1}, {0, 1}, {1}])
    dec = decompose(world, "B.1", k=1, delta=1, holes="thesis")
    assert [r.tolist() for r in dec.regions] == [[0, 1, 2, 3, 4]]
    assert [h.tolist() for h in dec.holes] == [[5]]


def test_redundancy_elimination_drops_covered_regions_smaller_then_later_first():
    regions = [np.arange(5), np.array([0, 1, 2]), np.array([2, 3, 4])]
    dec = Decomposition(regions, [np.array([0])] * 3)
    # all three have l = 2; the smaller ones tie, the later-added [2, 3, 4] goes first, which
    # leaves [0..4] with l = 1 on poses 3 and 4 and [0, 1, 2] still redundant
    assert [r.tolist() for r in eliminate_redundant(dec, 5).regions] == [[0, 1, 2, 3, 4]]
    needed = Decomposition([np.array([0, 1, 2]), np.array([1, 2, 3]), np.array([2, 3, 4])],
                           [np.array([0])] * 3)
    assert [r.tolist() for r in eliminate_redundant(needed, 5).regions] == [[0, 1, 2], [2, 3, 4]]


def test_b2_purge_removes_a_region_made_redundant():
    # feature 0 (poses 1-4) is taken first; 1 and 2 then cover the ends, leaving 0 redundant
    world = path_world([{1}, {0, 1}, {0, 1}, {0, 2}, {0, 2}, {2}])
    rng = np.random.default_rng(0)
    assert len(ALGORITHMS["B.1"](world, 1, 0, rng, SolverParams())) == 3
    b2 = ALGORITHMS["B.2"](world, 1, 0, rng, SolverParams())
    assert sorted(r.tolist() for r in b2.regions) == [[0, 1, 2], [3, 4, 5]]
    assert len(eliminate_redundant(ALGORITHMS["B.1"](world, 1, 0, rng, SolverParams()), 6)) == 2


def test_decompose_runs_c_through_the_registry_with_its_phi(monkeypatch):
    seen, registered = [], ALGORITHMS["C"]

    def recording(world, k, delta, rng, params):
        seen.append(params)
        return registered(world, k, delta, rng, params)

    monkeypatch.setitem(ALGORITHMS, "C", recording)
    decompose(figure_3_2(), "C", k=2, phi=0.5)
    assert seen == [SolverParams(phi=0.5)]


def test_purge_returns_lost_poses_to_u():
    world = path_world([{0}, {0}, {0}, {0}, {0}, {0}])
    vis = world.visibility
    ptr, idx = vis.indptr.astype(np.int64), vis.indices.astype(np.int32)
    state = _cover.new_state(6, 1, np.ones(6, bool), ptr, idx)
    lm = np.array([0], dtype=np.int32)
    r0, _ = _cover.accept(np.array([0, 1, 2], dtype=np.int32), lm, 0, ptr, idx, state)
    r1, newly = _cover.accept(np.array([1, 2, 3, 4, 5], dtype=np.int32), lm, 0, ptr, idx, state)
    assert newly.tolist() == [3, 4, 5] and state[5][r0] == 1  # region 0 alone covers pose 0
    assert _cover.purge(r1, len(newly), ptr, idx, state) == 1  # 1 lost < 3 new: removed
    in_u, n_u, cnt_u, cover = state[0], state[1], state[2], state[3]
    assert in_u.tolist() == [True, False, False, False, False, False]
    assert n_u[0] == 1 and cnt_u[0] == 1 and cover.tolist() == [0, 1, 1, 1, 1, 1]
    assert not state[7][r0] and state[5][r1] == 5


@pytest.mark.parametrize("name", ["B.1", "B.2", "C"])
def test_disconnected_intersection_keeps_the_component_with_most_unassigned(name):
    # feature 0 is seen on both sides of pose 3, which sees only feature 1
    world = path_world([{0}, {0}, {0}, {1}, {0}, {0}, {0}, {0}])
    dec = decompose(world, name, k=1)
    assert check_decomposition(world, dec, k=1) == []
    regions = sorted(r.tolist() for r in dec.regions)
    assert regions == [[0, 1, 2], [3], [4, 5, 6, 7]]
    first = dec.regions[0].tolist()
    if name != "C":  # B.x: the larger side has more unassigned poses and comes first
        assert first == [4, 5, 6, 7]


def test_poses_seeing_fewer_than_k_features_need_no_cover():
    world = path_world([{0, 1}, {0, 1}, {0}, {2, 3}])
    for name in ALGORITHMS:
        dec = decompose(world, name, k=2)
        assert sorted(r.tolist() for r in dec.regions) == [[0, 1], [3]]
        assert check_decomposition(world, dec, k=2) == [] and coverage(world, dec, k=2) == 1.0


@pytest.mark.parametrize("name", ALGORITHMS)
@pytest.mark.parametrize("eps", [0, 1])
def test_same_seed_same_decomposition(name, eps):
    world = random_world(np.random.default_rng(3), 9, 9, 30)
    first = as_lists(decompose(world, name, k=3, eps=eps, delta=2, rng=np.random.default_rng(5)))
    again = as_lists(decompose(world, name, k=3, eps=eps, delta=2, rng=np.random.default_rng(5)))
    assert first == again


def test_bad_parameters_are_input_errors():
    world = figure_3_2()
    for kwargs, source in [({"algorithm": "Z"}, "algorithm"), ({"k": 0}, "k"), ({"eps": -1}, "eps"),
                           ({"delta": 1.5}, "delta"), ({"phi": 0}, "phi"), ({"rng": "x"}, "rng")]:
        args = {"algorithm": "C", "k": 2, **kwargs}
        with pytest.raises(InputError) as err:
            decompose(world, **args)
        assert err.value.source == source


def test_asymmetric_adjacency_is_an_input_error():
    adj = sp.csr_array(np.array([[0, 1], [0, 0]], dtype=bool))
    world = World(adj, sp.csr_array(np.ones((2, 1), dtype=bool)))
    with pytest.raises(InputError, match="world.adjacency"):
        decompose(world, "B.2", 1)


def test_c_radius_is_the_largest_ball_half_the_poses_survive(caplog):
    """Pose i sees features i..i+5: an interior ball of radius ρ keeps 6 - 2ρ common features, so
    k = 2 holds for every pose up to ρ = 2; at ρ = 3 only 4 border poses of 20 keep 2 ([R8])."""
    world = path_world([set(range(i, i + 6)) for i in range(20)])
    with caplog.at_level("INFO", logger="landmarkdb"):
        dec = decompose(world, "C", k=2)
    assert "C (r=2)" in caplog.text
    assert check_decomposition(world, dec, k=2) == []
