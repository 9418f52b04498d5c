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


# --- Position graphs (captures without grid indices) -------------------------------------------
from scipy.sparse.csgraph import connected_components  # noqa: E402

from landmarkdb.pose_graph import (PositionGraph, median_spacing, position_adjacency,  # noqa: E402
                                   position_graph_settings, relative_neighbourhood)


def _edges(a):
    return sorted((int(i), int(j)) for i, j in zip(*a.nonzero()) if i < j)


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 8), st.integers(1, 8), st.floats(0.05, 5.0), st.floats(-50, 50))
def test_the_relative_neighbourhood_graph_of_a_grid_is_its_4_connected_grid(nx, ny, spacing, origin):
    gi, gj = np.divmod(np.arange(nx * ny), ny)
    xy = origin + np.c_[gi, gj] * spacing
    assert (relative_neighbourhood(xy) != grid_adjacency(gi, gj, 4)).nnz == 0


def test_a_curve_of_hand_held_shots_is_a_chain():
    t = np.linspace(0, 0.6 * np.pi, 11)
    xy = np.c_[12 * np.cos(t), 12 * np.sin(t)] + np.random.default_rng(0).normal(0, 0.2, (11, 2))
    assert _edges(relative_neighbourhood(xy)) == [(k, k + 1) for k in range(10)]


def test_two_rows_are_joined_along_and_across():
    xy = np.r_[np.c_[np.arange(13) * 1.8, np.zeros(13)],  # 25 shots on two staggered rows
               np.c_[np.arange(12) * 1.8 + 0.9, np.full(12, 2.5)]]
    a = relative_neighbourhood(xy)
    assert connected_components(a, directed=False)[0] == 1
    across = [(i, j) for i, j in _edges(a) if (xy[i, 1] == 0) != (xy[j, 1] == 0)]
    assert len(across) >= 2  # the rows are joined, not only at one end
    assert all(abs(xy[i, 0] - xy[j, 0]) < 2.0 for i, j in _edges(a))  # no long shortcuts


def test_a_51_frame_chain_with_a_turn_is_a_path_for_every_graph_kind():
    heading = np.r_[np.zeros(25), np.linspace(0, np.radians(98), 6)[1:], np.full(21, np.radians(98))][:50]
    xy = np.r_[[[0.0, 0.0]], np.cumsum(np.c_[np.cos(heading), np.sin(heading)], axis=0)]
    assert len(xy) == 51 and abs(median_spacing(xy) - 1.0) < 1e-9
    path = [(k, k + 1) for k in range(50)]
    assert _edges(position_adjacency(xy, PositionGraph("rng"))) == path
    assert _edges(position_adjacency(xy, PositionGraph("radius", radius=1.5))) == path
    knn = position_adjacency(xy, PositionGraph("knn", k=2))
    assert set(path) <= set(_edges(knn)) and (knn != knn.T).nnz == 0


def test_collinear_coincident_and_tiny_captures():
    line = np.c_[np.arange(6.0) ** 1.5, np.zeros(6)]
    assert _edges(relative_neighbourhood(line)) == [(k, k + 1) for k in range(5)]
    assert _edges(relative_neighbourhood(np.zeros((3, 2)))) == [(0, 1), (0, 2), (1, 2)]
    assert relative_neighbourhood(np.zeros((1, 2))).nnz == 0
    assert _edges(relative_neighbourhood(np.array([[0.0, 0.0], [3.0, 4.0]]))) == [(0, 1)]
    assert np.isnan(median_spacing(np.zeros((1, 2))))


def test_graph_settings_follow_the_config():
    cfg = {"graph": "auto", "knn": 3, "radius": 2.0}
    assert position_graph_settings(cfg, gridded=True) is None
    assert position_graph_settings(cfg, gridded=False) == {"kind": "rng"}
    assert position_graph_settings({**cfg, "graph": "grid"}, gridded=False) is None
    assert position_graph_settings({**cfg, "graph": "knn"}, gridded=True) == {"kind": "knn", "k": 3}
    assert position_graph_settings({**cfg, "graph": "radius"}, gridded=False) == {"kind": "radius",
                                                                                  "radius": 2.0}
    with pytest.raises(ValueError, match="position graph must be one of"):
        PositionGraph("delaunay")
