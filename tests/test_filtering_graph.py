"""Filtering on a general pose graph: the graph path reduces to the grid path on a grid, and its
rules mean something on chains and irregular captures."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from landmarkdb.filtering import (FilterParams, capture_boundary, filter_areas, filter_graph_areas,
                                  filter_visibility_graph, graph_defaults)
from landmarkdb.pose_graph import PositionGraph, grid_adjacency, position_adjacency


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 9), st.integers(1, 9), st.integers(1, 6), st.floats(0.2, 0.9),
       st.integers(0, 2**32 - 1), st.integers(1, 20), st.booleans())
def test_graph_path_equals_grid_path_on_random_grid_visibility(ni, nj, n_classes, density, seed,
                                                                min_poses, include_self):
    rng = np.random.default_rng(seed)
    grids = rng.random((n_classes, ni, nj)) < density
    params = FilterParams(min_poses=min_poses, trim_include_self=include_self)
    kept_grid, reason_grid = filter_areas(grids, params)
    gi, gj = np.divmod(np.arange(ni * nj), nj)  # pose index = row-major cell order (same tie-break)
    adjacency = grid_adjacency(gi, gj, 8)
    trim = np.full(ni * nj, params.trim_min_neighbours)
    kept, reason = filter_graph_areas(grids.reshape(n_classes, -1), adjacency, params,
                                      params.block ** 2, trim)
    assert np.array_equal(kept, kept_grid.reshape(n_classes, -1))
    assert list(reason) == list(reason_grid)


def test_a_chain_keeps_runs_of_three_and_drops_shorter_ones():
    xy = np.c_[np.arange(12.0), np.zeros(12)]
    adjacency = position_adjacency(xy, PositionGraph("rng"))
    vis = {0: [0, 1, 2, 3, 4, 8, 9], 1: [5, 6], 2: [10]}  # class -> poses that see it
    pose = np.concatenate(list(vis.values()))
    cls = np.repeat(list(vis), [len(v) for v in vis.values()])
    res = filter_visibility_graph(adjacency, xy, pose, cls, FilterParams(min_poses=2))
    assert list(res["reason"]) == ["", "no_block", "fewer_poses"]
    assert sorted(res["pose_index"][res["class"] == 0]) == [0, 1, 2, 3, 4]  # the larger run only
    assert list(res["components_before"]) == [2, 1, 1] and list(res["holes_before"]) == [0, 0, 0]
    assert graph_defaults(adjacency, FilterParams())[0] == 3  # a block: a pose and its 2 neighbours


def test_the_convex_hull_bounds_holes_on_an_irregular_capture():
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 10, (80, 2))
    boundary = capture_boundary(xy)
    assert 3 <= boundary.sum() < 20
    adjacency = position_adjacency(xy, PositionGraph("rng"))
    centre = np.argmin(np.linalg.norm(xy - 5, axis=1))
    pose = np.setdiff1d(np.arange(80), [centre])  # every pose but the middle one sees class 7
    res = filter_visibility_graph(adjacency, xy, pose, np.full(len(pose), 7), FilterParams())
    assert res["holes_before"].tolist() == [1] and res["components_before"].tolist() == [1]
    assert res["reason"].tolist() == [""] and len(res["pose_index"]) > 40
