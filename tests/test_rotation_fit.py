"""Quaternion rotation fit (SPEC §3.3) on synthetic pose graphs with known orientations."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from landmarkdb import quaternion as quat
from landmarkdb.poses.rotation_fit import (consensus_guess, fit_rotations, refine, residuals_deg,
                                     system_matrix)

FIT = dict(max_residual_deg=2.0, robust_rounds=4)


def graph(n, rng, degree=6):
    """A connected random graph: a path through all cameras plus random extra pairs."""
    i = list(range(n - 1))
    j = list(range(1, n))
    extra = rng.integers(0, n, size=(degree * n // 2, 2))
    extra = extra[extra[:, 0] != extra[:, 1]]
    i += extra.min(axis=1).tolist()
    j += extra.max(axis=1).tolist()
    e = np.unique(np.c_[i, j], axis=0)
    return e[:, 0], e[:, 1]


def relative(q_true, i, j):
    """q_ij of R_ij = R_iᵀ R_j (q_true are world_from_cam)."""
    return quat.multiply(quat.conjugate(q_true[i]), q_true[j])


def errors_deg(q_est, q_true, mask=None):
    """Errors after fixing the gauge on the first registered camera."""
    mask = np.all(np.isfinite(q_est), axis=1) if mask is None else mask
    r = int(np.argmax(mask))
    g = quat.multiply(q_true[r], quat.conjugate(q_est[r]))  # maps the estimate's frame to truth
    return quat.angle_deg(quat.multiply(np.broadcast_to(g, q_est.shape), q_est)[mask], q_true[mask])


def rotate_by(q, deg, rng):
    axis = rng.normal(size=(len(q), 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    noise = quat.from_matrix(Rotation.from_rotvec(axis * np.radians(deg)[:, None]).as_matrix())
    return quat.multiply(q, noise)


def test_system_matrix_vanishes_on_the_truth():
    rng = np.random.default_rng(0)
    q = quat.from_matrix(Rotation.random(8, random_state=1).as_matrix())
    i, j = graph(8, rng)
    Q = system_matrix(8, i, j, relative(q, i, j), rng.uniform(0.5, 2, len(i)))
    assert Q.shape == (4 * len(i), 32)
    assert np.allclose(Q @ q.ravel(), 0.0)
    assert not np.allclose(Q @ np.roll(q, 1, axis=0).ravel(), 0.0)


def test_exact_recovery_without_noise():
    rng = np.random.default_rng(1)
    q = quat.from_matrix(Rotation.random(40, random_state=2).as_matrix())
    i, j = graph(40, rng)
    fit = fit_rotations(40, i, j, relative(q, i, j), rng.uniform(0.5, 2, len(i)), **FIT)
    assert fit.registered.all() and fit.kept.all()
    assert np.allclose(fit.q_world_from_cam[0], quat.IDENTITY)  # gauge: first camera
    assert errors_deg(fit.q_world_from_cam, q).max() < 1e-6


def test_measurement_signs_do_not_matter():
    rng = np.random.default_rng(3)
    q = quat.from_matrix(Rotation.random(25, random_state=4).as_matrix())
    i, j = graph(25, rng)
    q_ij = rotate_by(relative(q, i, j), np.full(len(i), 0.5), rng)
    w = np.ones(len(i))
    flip = np.where(rng.random(len(i)) < 0.5, -1.0, 1.0)[:, None]
    a = fit_rotations(25, i, j, q_ij, w, **FIT)
    b = fit_rotations(25, i, j, flip * q_ij, w, **FIT)
    assert quat.angle_deg(a.q_world_from_cam, b.q_world_from_cam).max() < 1e-6


@pytest.mark.parametrize("noise_deg", [0.2, 1.0, 3.0])
def test_noise_degrades_gracefully(noise_deg):
    rng = np.random.default_rng(5)
    n = 60
    q = quat.from_matrix(Rotation.random(n, random_state=6).as_matrix())
    i, j = graph(n, rng, degree=8)
    q_ij = rotate_by(relative(q, i, j), np.abs(rng.normal(0, noise_deg, len(i))), rng)
    fit = fit_rotations(n, i, j, q_ij, np.ones(len(i)), max_residual_deg=4 * noise_deg,
                        robust_rounds=4)
    err = errors_deg(fit.q_world_from_cam, q)
    assert fit.registered.all()
    # averaging over ~8 pairs per camera: well below the per-pair noise, never far above it
    assert np.median(err) < 0.8 * noise_deg
    assert err.max() < 3 * noise_deg


def test_outlier_pairs_are_rejected_even_when_heavy():
    rng = np.random.default_rng(7)
    n = 60
    q = quat.from_matrix(Rotation.random(n, random_state=8).as_matrix())
    i, j = graph(n, rng, degree=8)
    q_ij = rotate_by(relative(q, i, j), np.abs(rng.normal(0, 0.3, len(i))), rng)
    w = rng.uniform(0.5, 1.5, len(i))
    bad = rng.random(len(i)) < 0.08
    q_ij[bad] = quat.from_matrix(Rotation.random(int(bad.sum()), random_state=9).as_matrix())
    w[bad] *= 5  # wrong pairs with many inliers, as repeated posters make them
    fit = fit_rotations(n, i, j, q_ij, w, **FIT)
    assert not (fit.kept & bad).any()
    assert fit.kept[~bad].mean() > 0.95
    assert fit.registered.all()
    assert np.median(errors_deg(fit.q_world_from_cam, q)) < 0.3


def test_consensus_guess_is_not_fooled_by_one_wrong_heavy_pair():
    rng = np.random.default_rng(10)
    n = 30
    q = quat.from_matrix(Rotation.random(n, random_state=11).as_matrix())
    i, j = graph(n, rng, degree=8)
    q_ij = relative(q, i, j)
    w = np.ones(len(i))
    k = int(np.flatnonzero(i == 0)[0])  # a pair of the root: placed first by weight
    q_ij[k] = rotate_by(q_ij[k:k + 1], np.array([40.0]), rng)[0]
    w[k] = 100.0
    q0 = consensus_guess(n, i, j, q_ij, w, root=0, tol_deg=16.0)
    assert errors_deg(q0, q).max() < 1e-6


def test_refinement_never_increases_the_cost():
    rng = np.random.default_rng(12)
    n = 30
    q = quat.from_matrix(Rotation.random(n, random_state=13).as_matrix())
    i, j = graph(n, rng)
    q_ij = rotate_by(relative(q, i, j), np.abs(rng.normal(0, 2.0, len(i))), rng)
    w = rng.uniform(0.5, 2, len(i))
    q0 = rotate_by(q, np.full(n, 5.0), rng)
    q0[0] = q[0]
    Q = system_matrix(n, i, j, q_ij, w)
    costs = [float(np.sum((Q @ q0.ravel()) ** 2))]
    for steps in (1, 2, 5):
        qr, _ = refine(q0, i, j, q_ij, w, tol=0.0, max_iterations=steps)
        costs.append(float(np.sum((Q @ qr.ravel()) ** 2)))
        assert np.allclose(np.linalg.norm(qr, axis=1), 1.0)
    assert all(b <= a + 1e-12 for a, b in zip(costs, costs[1:]))
    assert costs[-1] < 0.5 * costs[0]


def test_only_the_largest_component_is_registered():
    rng = np.random.default_rng(14)
    q = quat.from_matrix(Rotation.random(12, random_state=15).as_matrix())
    i1, j1 = graph(8, rng)
    i = np.r_[i1, [8, 9, 10]]
    j = np.r_[j1, [9, 10, 11]]
    fit = fit_rotations(12, i, j, relative(q, i, j), np.ones(len(i)), **FIT)
    assert fit.registered.tolist() == [True] * 8 + [False] * 4
    assert np.isnan(fit.q_world_from_cam[8:]).all()
    assert np.isnan(fit.residual_deg[-3:]).all()


def test_fixed_prior_pairs_are_never_dropped():
    rng = np.random.default_rng(16)
    q = quat.from_matrix(Rotation.random(10, random_state=17).as_matrix())
    i, j = graph(10, rng)
    q_ij = relative(q, i, j)
    wrong = rotate_by(q_ij[:1], np.array([10.0]), rng)  # a prior 10° off, with a tiny weight
    fixed = np.r_[np.zeros(len(i), dtype=bool), True]
    fit = fit_rotations(10, np.r_[i, i[0]], np.r_[j, j[0]], np.r_[q_ij, wrong],
                        np.r_[np.ones(len(i)), 1e-4], fixed=fixed, **FIT)
    assert fit.kept[-1] and fit.residual_deg[-1] > 9.0
    assert errors_deg(fit.q_world_from_cam, q).max() < 0.01


@settings(max_examples=15, deadline=None)
@given(n=st.integers(3, 25), seed=st.integers(0, 10_000))
def test_residuals_vanish_on_consistent_random_graphs(n, seed):
    rng = np.random.default_rng(seed)
    q = quat.from_matrix(Rotation.random(n, random_state=seed).as_matrix())
    i, j = graph(n, rng, degree=3)
    fit = fit_rotations(n, i, j, relative(q, i, j), rng.uniform(0.1, 10, len(i)), **FIT)
    assert fit.registered.all()
    assert np.nanmax(residuals_deg(fit.q_world_from_cam, i, j, relative(q, i, j))) < 1e-5
