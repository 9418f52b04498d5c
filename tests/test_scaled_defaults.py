"""Defaults that scale with the capture, and messages that name the setting to change."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from landmarkdb.classes.geometry import level_check_verdict
from landmarkdb.dataset import POSES_CSV_SCHEMA
from landmarkdb.filtering import FilterParams, filter_visibility, nothing_left_message
from landmarkdb.poses.image_matching import match_radius_m


def poses_at(xy: np.ndarray, images_per_pose: int = 1) -> pa.Table:
    n = len(xy)
    pose = np.repeat(np.arange(n), images_per_pose)
    return pa.table({"image": [f"{k}.png" for k in range(len(pose))], "pose": pose,
                     "grid_i": [None] * len(pose), "grid_j": [None] * len(pose),
                     "x": xy[pose, 0], "y": xy[pose, 1], "yaw_deg": np.zeros(len(pose))},
                    schema=POSES_CSV_SCHEMA)


def test_match_radius_is_a_multiple_of_the_median_neighbour_spacing():
    gi, gj = np.divmod(np.arange(300), 15)  # room's 20 x 15 grid at 0.25 m, four headings per pose
    room = poses_at(np.c_[gi, gj] * 0.25 + [0.375, 0.125], images_per_pose=4)
    assert match_radius_m(2.2, room) == 0.55  # room's former fixed 0.55 m, exactly
    chain = poses_at(np.c_[np.arange(26) * 2.4, np.zeros(26)])  # a car's frames 2.4 m apart
    assert abs(match_radius_m(2.2, chain) - 5.28) < 1e-9
    assert match_radius_m(2.2, poses_at(np.zeros((1, 2)))) == 0.0  # one pose: nothing to match
    assert match_radius_m(0.0, chain) == 0.0


def test_a_capture_too_small_for_the_filter_is_told_which_setting_to_lower():
    gi, gj = np.divmod(np.arange(12), 4)  # a 3 x 4 capture: no class can reach 16 poses
    rng = np.random.default_rng(0)
    pose = np.concatenate([rng.choice(12, 8, replace=False) for _ in range(5)])
    cls = np.repeat(np.arange(5), 8)
    res = filter_visibility(gi, gj, pose, cls, FilterParams())
    assert set(res["reason"]) == {"fewer_poses"}
    msg = nothing_left_message(res["reason"], res["area_before"], FilterParams(), 12)
    assert msg == ("filtering kept no class of 5 (5 fewer_poses); filter.min_poses is 16 but the "
                   "largest class is seen from 8 of the capture's 12 poses: lower filter.min_poses")
    sparse = FilterParams(min_poses=4)
    line = np.c_[np.zeros(12, int), np.arange(12)]  # a single row: never a 3 x 3 block
    res = filter_visibility(line[:, 0], line[:, 1], np.arange(12), np.zeros(12, int), sparse)
    assert "filter.block is 3): lower filter.block" in nothing_left_message(
        res["reason"], res["area_before"], sparse, 12)


def test_the_level_camera_check_switches_itself_off_where_it_would_gut_the_classes():
    assert level_check_verdict(44689, 44689 - 2238, 0.25) is None  # room: 5 % removed, kept
    msg = level_check_verdict(10000, 6000, 0.25)
    assert msg.startswith("classes.geometry switched off: it would exclude 4000 of 10000 retained "
                          "keypoints (40% > classes.geometry.max_excluded_fraction 0.25)")
    assert "max_ray_residual_deg: 0" in msg
    assert level_check_verdict(0, 0, 0.25) is None


def chain_adjacency(n: int):
    from landmarkdb.pose_graph import PositionGraph, position_adjacency
    return position_adjacency(np.c_[np.arange(n) * 1.0, np.zeros(n)], PositionGraph("rng"))


def test_pose_counts_are_the_thesis_grids_shares_of_the_capture():
    from landmarkdb.capture_scale import scaled_counts
    c = scaled_counts(chain_adjacency(51), 3, 16, 3)  # a car's 51 frames: 16 x 51 / 300 = 2.72
    assert (c.min_poses, c.delta, c.block_poses) == (3, 0, 3)
    assert "filter.min_poses 16 -> 3" in c.why() and "regions.delta 3 -> 0" in c.why()
    c = scaled_counts(chain_adjacency(150), 3, 16, 3)  # half the thesis grid: half its counts
    assert (c.min_poses, c.delta) == (8, 1)
    c = scaled_counts(chain_adjacency(900), 3, 16, 3)  # larger than the thesis grid: its values
    assert (c.min_poses, c.delta) == (16, 3)
    c = scaled_counts(chain_adjacency(12), 3, 16, 3)  # never below a pose's neighbourhood
    assert c.min_poses == 3


def test_grids_keep_the_configs_counts():
    from landmarkdb.capture_scale import dataset_counts
    from landmarkdb.pose_graph import PositionGraph
    poses = {"x": np.arange(20.0), "y": np.zeros(20)}
    settings = {"block": 3, "min_poses": 16, "delta": 3}
    assert dataset_counts(poses, None, settings) is None  # the grid: no scaling
    assert dataset_counts(poses, PositionGraph("rng"), None) is None  # switched off
    assert dataset_counts(poses, PositionGraph("rng"), settings).min_poses == 3


def test_a_setting_without_regions_says_which_value_would_form_them():
    from landmarkdb.regions import no_region_message, visibility_world
    n = 10
    adjacency = chain_adjacency(n)
    # every pose sees features 0-2, pose 0 also 3-5: 6 shared at eps 0, 3 at eps 1
    pose = np.r_[np.repeat(np.arange(n), 3), [0, 0, 0]]
    cls = np.r_[np.tile(np.arange(3), n), [3, 4, 5]]
    world, classes = visibility_world(adjacency, np.c_[np.arange(n), np.zeros(n)], pose, cls)
    msg = no_region_message(world, len(classes), 6, 1)
    assert "sees 6 of the 6 filtered features over its whole 1-neighbourhood" in msg
    assert msg.endswith("(at most 3): set regions.k to 3 or regions.eps to 0")
    assert no_region_message(world, len(classes), 7, 0).endswith("(at most 6): set regions.k to 6")
    assert "no region was needed" in no_region_message(world, len(classes), 3, 1)
    assert "the filter kept no class" in no_region_message(world, 0, 4, 1)
