"""Same-budget baselines: exactly N points, K-cover coverage, ILP optimality by brute force."""

import itertools

import numpy as np
import pytest

from landmarkdb.localize import k_cover, random_subset, summarization_ilp


def _visibility(rng, n_poses=30, n_classes=60, p=0.15):
    seen = rng.random((n_poses, n_classes)) < p
    pose, cls = np.nonzero(seen)
    return pose, cls * 10 + 3  # class ids need not be 0..n-1


@pytest.mark.parametrize("n", [0, 5, 25, 60])
def test_every_baseline_returns_exactly_n_distinct_classes(n):
    pose, cls = _visibility(np.random.default_rng(0))
    assert len(np.unique(cls)) == 60
    for chosen in (k_cover(pose, cls, n, 3), random_subset(cls, n, np.random.default_rng(1)),
                   summarization_ilp(pose, cls, n, 3, node_limit=1000)):
        assert len(chosen) == n == len(np.unique(chosen))
        assert np.isin(chosen, cls).all()


def test_budget_above_the_classes_is_an_error():
    pose, cls = _visibility(np.random.default_rng(0))
    with pytest.raises(ValueError, match="budget"):
        k_cover(pose, cls, 61, 3)


def _kept_per_pose(pose, cls, chosen):
    keep = np.isin(cls, chosen)
    return np.bincount(pose[keep], minlength=pose.max() + 1), np.bincount(pose, minlength=pose.max() + 1)


def test_k_cover_covers_every_pose_k_times_when_the_budget_allows():
    rng = np.random.default_rng(2)
    pose, cls = _visibility(rng)
    k = 3
    for n in (30, 45):
        kept, total = _kept_per_pose(pose, cls, k_cover(pose, cls, n, k))
        assert (kept >= np.minimum(k, total)).all(), n


def test_k_cover_is_deterministic_and_random_is_seeded():
    pose, cls = _visibility(np.random.default_rng(3))
    assert (k_cover(pose, cls, 20, 2) == k_cover(pose, cls, 20, 2)).all()
    a = random_subset(cls, 20, np.random.default_rng(4))
    assert (a == random_subset(cls, 20, np.random.default_rng(4))).all()
    assert not (a == random_subset(cls, 20, np.random.default_rng(5))).all()


def _objective(pose, cls, chosen, k):
    """maplab's objective as the ILP states it: observations kept minus the penalized shortfall."""
    kept, total = _kept_per_pose(pose, cls, chosen)
    shortfall = np.maximum(np.minimum(k, total) - kept, 0).sum()
    return np.isin(cls, chosen).sum() - (len(cls) + 1) * shortfall


def test_summarization_ilp_is_optimal_on_a_tiny_case():
    rng = np.random.default_rng(6)
    pose, cls = _visibility(rng, n_poses=6, n_classes=10, p=0.35)
    classes = np.unique(cls)
    k, n = 2, 4
    best = max(_objective(pose, cls, np.array(c), k) for c in itertools.combinations(classes, n))
    got = summarization_ilp(pose, cls, n, k, node_limit=1000)
    assert len(got) == n
    assert _objective(pose, cls, got, k) == best


def test_summarization_ilp_stopped_by_its_node_limit_repeats_exactly(caplog):
    """A node limit (not a wall-clock limit) stops HiGHS at the same incumbent every time: this
    instance needs ~700 branch-and-bound nodes to prove its optimum; stopped after 20, three runs
    keep the same N classes, and the stop is logged."""
    rng = np.random.default_rng(2)
    pose, cls = np.nonzero(rng.random((40, 120)) < 0.12)
    runs = [summarization_ilp(pose, cls, 25, 4, node_limit=20) for _ in range(3)]
    assert all(len(r) == 25 and np.array_equal(r, runs[0]) for r in runs)
    assert "not proven optimal" in caplog.text
