"""Translation fit (SPEC §3.4) and the incremental solvability condition (SPEC §3.5)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from landmarkdb.alignment import align_similarity
from landmarkdb.poses.translation_fit import (direction_residuals_deg, fit_positions,
                                        incrementally_solvable, solve_system, system_matrix)

FIT = dict(max_residual_deg=5.0, robust_rounds=4, parallel_deg=5.0)


def grid_nodes(nx, ny, rng, jitter=0.02):
    gi, gj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    pos = np.c_[gi.ravel() * 0.25, gj.ravel() * 0.25, np.zeros(gi.size)]
    return pos + rng.normal(0, jitter, pos.shape)


def near_pairs(pos, radius=0.6, repeats=1):
    u, v = np.triu_indices(len(pos), k=1)
    near = np.linalg.norm(pos[u] - pos[v], axis=1) < radius
    return np.repeat(u[near], repeats), np.repeat(v[near], repeats)


def directions(pos, u, v):
    d = pos[v] - pos[u]
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def perturb(T, deg, rng):
    T = T + rng.normal(0, np.radians(deg), T.shape)
    return T / np.linalg.norm(T, axis=1, keepdims=True)


def aligned_error(fit_pos, true_pos):
    s, R, t = align_similarity(fit_pos, true_pos)
    return np.linalg.norm(s * fit_pos @ R.T + t - true_pos, axis=1)


def test_system_matrix_layout_and_null_vector():
    rng = np.random.default_rng(0)
    pos = grid_nodes(3, 2, rng)
    u, v = near_pairs(pos)
    T = directions(pos, u, v)
    WA = system_matrix(len(pos), u, v, T, np.ones(len(u)), gauge=0)
    assert WA.shape == (3 * len(u), 3 * (len(pos) - 1) + len(u))
    x = np.r_[(pos[1:] - pos[0]).ravel(), np.linalg.norm(pos[v] - pos[u], axis=1)]
    assert np.allclose(WA @ x, 0.0)


def test_exact_recovery_and_gauge_without_noise():
    rng = np.random.default_rng(1)
    pos = grid_nodes(5, 4, rng)
    u, v = near_pairs(pos)
    fit = fit_positions(len(pos), u, v, directions(pos, u, v), np.ones(len(u)), **FIT, rng=rng)
    assert fit.registered.all() and fit.kept.all()
    assert np.allclose(fit.positions[0], 0.0)  # gauge node
    assert (fit.magnitudes > 0).all()  # sign fixed so that distances are positive
    assert aligned_error(fit.positions, pos).max() < 1e-9
    assert fit.singular_ratio > 10


def test_noise_degrades_gracefully_and_outliers_are_rejected():
    rng = np.random.default_rng(2)
    pos = grid_nodes(8, 5, rng)
    u, v = near_pairs(pos, repeats=2)
    T = perturb(directions(pos, u, v), 0.5, rng)
    bad = rng.random(len(u)) < 0.05
    T[bad] = perturb(rng.normal(size=(bad.sum(), 3)), 0.0, rng)
    w = rng.uniform(0.5, 2.0, len(u))
    fit = fit_positions(len(pos), u, v, T, w, **FIT, rng=rng)
    assert not (fit.kept & bad).any() and fit.kept[~bad].mean() > 0.95
    err = aligned_error(fit.positions, pos)
    assert np.median(err) < 0.005 and err.max() < 0.02  # metres, for 0.25 m spacing
    more = fit_positions(len(pos), u, v, perturb(directions(pos, u, v), 2.0, rng), w, **FIT,
                         rng=rng)
    assert np.median(err) < np.median(aligned_error(more.positions, pos)) < 0.03


def test_a_square_without_diagonals_is_neither_unique_nor_incremental():
    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    u, v = np.array([0, 1, 2, 0]), np.array([1, 2, 3, 3])
    T = directions(pos, u, v)
    rng = np.random.default_rng(3)
    _, _, ratio = solve_system(4, u, v, T, np.ones(4), 0, rng)
    assert ratio < 1.5  # the aspect ratio is free: a 2-D null space
    loose = fit_positions(4, u, v, T, np.ones(4), **FIT, rng=rng)
    assert loose.registered.sum() == 2  # only what the incremental construction reaches
    assert incrementally_solvable(4, u, v, T, parallel_deg=5.0).tolist() == [True, True, False,
                                                                             False]
    u2, v2 = np.r_[u, 0], np.r_[v, 2]  # a diagonal makes it rigid
    T2 = directions(pos, u2, v2)
    assert solve_system(4, u2, v2, T2, np.ones(5), 0, rng)[2] > 10
    rigid = fit_positions(4, u2, v2, T2, np.ones(5), **FIT, rng=rng)
    assert incrementally_solvable(4, u2, v2, T2, parallel_deg=5.0).all()
    assert aligned_error(rigid.positions, pos).max() < 1e-9


def test_collinear_links_do_not_count_as_two():
    pos = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]], dtype=float)
    u, v = np.array([0, 0, 1]), np.array([1, 2, 2])  # node 2 sees 0 and 1 along one line
    inc = incrementally_solvable(4, u, v, directions(pos, u, v), parallel_deg=5.0)
    assert inc.tolist() == [True, True, False, False]


def test_unlinked_nodes_are_unregistered():
    rng = np.random.default_rng(4)
    pos = grid_nodes(3, 3, rng)
    u, v = near_pairs(pos[:7])
    fit = fit_positions(9, u, v, directions(pos, u, v), np.ones(len(u)), **FIT, rng=rng)
    assert fit.registered.tolist() == [True] * 7 + [False] * 2
    assert np.isnan(fit.positions[7:]).all()
    res = direction_residuals_deg(fit.positions, u, v, directions(pos, u, v))
    assert np.nanmax(res) < 1e-6


@settings(max_examples=10, deadline=None)
@given(nx=st.integers(2, 5), ny=st.integers(2, 4), seed=st.integers(0, 10_000))
@example(nx=4, ny=4, seed=232)  # solvable from pair 0, not from the heaviest pair (a dead end)
def test_random_grids_are_recovered_up_to_similarity(nx, ny, seed):
    rng = np.random.default_rng(seed)
    pos = grid_nodes(nx, ny, rng)
    u, v = near_pairs(pos, radius=0.4)
    T = directions(pos, u, v)
    w = rng.uniform(0.1, 10, len(u))
    fit = fit_positions(len(pos), u, v, T, w, **FIT, rng=rng)
    heaviest_first = np.argsort(-w, kind="stable")  # where fit_positions starts the construction
    reach = incrementally_solvable(len(pos), u[heaviest_first], v[heaviest_first], T[heaviest_first],
                                   parallel_deg=5.0)
    assert np.array_equal(fit.registered, reach)
    if reach.all():
        assert aligned_error(fit.positions, pos).max() < 1e-6


def test_solution_does_not_depend_on_the_gauge_node():
    # SPEC's ‖x‖ = 1 over positions and distances depends on which node is fixed at 0; the
    # scale ‖a‖ = 1 does not: moving the gauge only translates the noisy solution
    rng = np.random.default_rng(7)
    pos = grid_nodes(6, 4, rng)
    u, v = near_pairs(pos)
    T = perturb(directions(pos, u, v), 2.0, rng)
    w = rng.uniform(0.5, 2.0, len(u))
    corner, _, _ = solve_system(len(pos), u, v, T, w, 0, rng)
    centre, _, _ = solve_system(len(pos), u, v, T, w, 9, rng)
    scale = np.linalg.norm(corner - corner.mean(0)) / np.linalg.norm(centre - centre.mean(0))
    assert scale == pytest.approx(1.0, rel=1e-6)
    assert np.allclose(corner - corner[9], centre - centre[9], atol=1e-8)


def test_dense_and_sparse_eigensolvers_agree(monkeypatch):
    import landmarkdb.poses.translation_fit as tf

    rng = np.random.default_rng(8)
    pos = grid_nodes(4, 3, rng)
    u, v = near_pairs(pos)
    T = perturb(directions(pos, u, v), 1.0, rng)
    assert len(u) <= tf._DENSE_MAGNITUDES
    dense = solve_system(len(pos), u, v, T, np.ones(len(u)), 0, rng)
    monkeypatch.setattr(tf, "_DENSE_MAGNITUDES", 0)
    sparse = solve_system(len(pos), u, v, T, np.ones(len(u)), 0, rng)
    assert np.allclose(dense[0], sparse[0], atol=1e-9) and np.allclose(dense[1], sparse[1])
    assert dense[2] == pytest.approx(sparse[2], rel=1e-6)


def test_a_collinear_chain_is_fixed_by_the_distance_prior():
    # a forward drive: every direction lies along the line, so directions alone leave each
    # node free to slide (the thesis's construction stops after the first pair)
    rng = np.random.default_rng(9)
    pos = np.c_[np.arange(12) * 1.0, rng.normal(0, 0.02, 12), np.zeros(12)]
    u, v = near_pairs(pos, radius=3.5)
    T = perturb(directions(pos, u, v), 0.2, rng)
    w = np.full(len(u), 1e6)
    alone = fit_positions(len(pos), u, v, T, w, **FIT, rng=rng)
    assert alone.registered.sum() == 2
    nominal = np.linalg.norm(pos[v] - pos[u], axis=1) + rng.normal(0, 0.05, len(u))
    fit = fit_positions(len(pos), u, v, T, w, **FIT, rng=rng, prior_distance=nominal,
                        prior_weight=np.full(len(u), 0.05**-2))
    assert fit.registered.all() and fit.connected.all()
    assert fit.rigid.sum() == 2  # the rest rests on the prior, and says so
    # the prior fixes the scale in metres: the best similarity onto the truth does not rescale
    assert align_similarity(fit.positions, pos)[0] == pytest.approx(1.0, abs=0.02)
    assert np.median(aligned_error(fit.positions, pos)) < 0.05


def test_the_distance_prior_leaves_a_rigid_grid_as_the_directions_fix_it():
    rng = np.random.default_rng(10)
    pos = grid_nodes(5, 4, rng)
    u, v = near_pairs(pos)
    T = directions(pos, u, v)
    wrong = np.linalg.norm(pos[v] - pos[u], axis=1) * rng.uniform(0.8, 1.2, len(u))
    fit = fit_positions(len(pos), u, v, T, np.full(len(u), 1e6), **FIT, rng=rng,
                        prior_distance=wrong, prior_weight=np.full(len(u), 0.05**-2))
    assert fit.registered.all() and fit.rigid.all()
    assert aligned_error(fit.positions, pos).max() < 1e-3  # exact directions win
