"""Visibility filtering (SPEC §3.9): each rule on hand-made areas."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis.extra.numpy import arrays

from landmarkdb.filtering import (FilterParams, component_stats, convexity_trim, filter_areas,
                                  filter_visibility, has_block, largest_grid_component)


def grid(rows: list[str]) -> np.ndarray:
    return np.array([[c == "#" for c in r] for r in rows])


def test_small_areas_are_dropped():
    g = np.zeros((2, 6, 6), bool)
    g[0, :4, :4] = True  # 16 poses
    g[1, :3, :5] = True  # 15 poses
    kept, reason = filter_areas(g, FilterParams(min_poses=16))
    assert reason.tolist() == ["", "fewer_poses"] and not kept[1].any()


def test_largest_component_is_kept_and_diagonals_connect_in_8():
    a = grid(["##...",
              "##...",
              "..#..",
              "...#."])
    eight = largest_grid_component(a[None], 8)[0]
    four = largest_grid_component(a[None], 4)[0]
    assert eight.sum() == 6  # the square and the diagonal chain are one component
    assert four.sum() == 4 and four[:2, :2].all()


def test_block_rule():
    ring = grid(["#####",
                 "#####",
                 "##.##",
                 "#####",
                 "#####"])
    solid = grid(["###.",
                  "###.",
                  "###."])
    assert has_block(np.stack([ring, np.pad(solid, ((0, 2), (0, 1)))]), 3).tolist() == [False, True]
    kept, reason = filter_areas(ring[None], FilterParams(min_poses=1))
    assert reason.tolist() == ["no_block"]


def test_convexity_trim_removes_spurs_only():
    a = grid([".......",
              ".###...",
              ".####..",
              ".###...",
              "......."])
    trimmed = convexity_trim(a[None], 7, include_self=True)[0]
    # (2, 4) sticks out: neither it nor any 8-neighbour has 7 of its 8 neighbours inside
    assert not trimmed[2, 4]
    assert trimmed[1:4, 1:4].all()  # the 3x3 core stays: (2, 2) has all 8 neighbours inside
    # the literal reading (neighbours only) punches out the centre, whose neighbours all have
    # fewer than 7 neighbours inside, and keeps the rest of the core
    literal = convexity_trim(a[None], 7, include_self=False)[0]
    assert not literal[2, 2] and not literal[2, 4] and literal[1:4, 1:4].sum() == 8


def test_holes_and_components_are_counted():
    a = grid(["#####.",
              "#.#.#.",
              "#####.",
              "......",
              "....##"])
    area, comps, holes = component_stats(a[None], 8)
    assert (area[0], comps[0], holes[0]) == (15, 2, 2)


def test_long_form_round_trip():
    gi, gj = np.meshgrid(np.arange(6), np.arange(5), indexing="ij")
    gi, gj = gi.ravel(), gj.ravel()
    block = np.flatnonzero((gi < 5) & (gj < 4))  # a 5 x 4 block of poses sees class 7
    stray = np.flatnonzero((gi == 5) & (gj == 4))  # and one pose far off
    pose_index = np.r_[block, stray, np.arange(3)]
    class_id = np.r_[np.full(len(block) + 1, 7), np.full(3, 2)]
    res = filter_visibility(gi, gj, pose_index, class_id, FilterParams())
    assert res["stats_class"].tolist() == [2, 7]
    assert res["reason"].tolist() == ["fewer_poses", ""]
    assert set(res["class"].tolist()) == {7}
    assert set(res["pose_index"].tolist()) == set(block.tolist())  # the stray pose is cut off
    assert res["area_before"].tolist() == [3, 21] and res["area_after"].tolist() == [0, 20]


@settings(max_examples=40, deadline=None)
@given(arrays(bool, (3, 7, 6)))
def test_filtered_areas_are_subsets_and_respect_rules(g):
    p = FilterParams(min_poses=4)
    kept, reason = filter_areas(g, p)
    assert (kept <= g).all()
    for c in range(len(g)):
        if reason[c] == "":
            assert g[c].sum() >= p.min_poses and kept[c].any()
            _, comps, _ = component_stats(largest_grid_component(g[c][None], 8), 8)
            assert comps[0] == 1
        else:
            assert not kept[c].any()
