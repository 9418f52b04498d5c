"""The pose graph helpers: snapping positions to a grid."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmarkdb.pose_graph import grid_adjacency, snap_to_grid


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 6), st.integers(1, 6), st.floats(0.05, 3.0), st.integers(0, 2**32 - 1))
def test_snapping_recovers_a_jittered_grid(nx, ny, spacing, seed):
    rng = np.random.default_rng(seed)
    cells = np.array([(i, j) for i in range(nx) for j in range(ny)])
    origin = rng.uniform(-10, 10, 2)
    jitter = rng.uniform(-0.2, 0.2, cells.shape) * spacing
    jitter[np.argmin(cells.sum(axis=1))] = 0  # the origin is the minimum x, y: keep one pose exact
    xy = origin + cells * spacing + jitter
    assert np.array_equal(snap_to_grid(xy, spacing), cells)


def test_snapped_neighbours_form_the_pose_graph():
    xy = np.array([[0.0, 0.0], [0.26, 0.01], [0.49, -0.02], [0.0, 0.24]])
    cells = snap_to_grid(xy, 0.25)
    assert cells.tolist() == [[0, 0], [1, 0], [2, 0], [0, 1]]
    a = grid_adjacency(cells[:, 0], cells[:, 1])
    assert sorted(zip(*a.nonzero())) == [(0, 1), (0, 3), (1, 0), (1, 2), (2, 1), (3, 0)]


def test_snapping_keeps_collisions_for_the_caller_and_checks_the_spacing():
    assert snap_to_grid(np.array([[0.0, 0.0], [0.1, 0.0]]), 0.5).tolist() == [[0, 0], [0, 0]]
    assert snap_to_grid(np.zeros((0, 2)), 0.5).shape == (0, 2)
    with pytest.raises(ValueError, match="spacing"):
        snap_to_grid(np.zeros((1, 2)), 0.0)
