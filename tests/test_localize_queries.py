"""Query sets: the rendered plan (off-grid, clear of obstacles, rig offsets, seeded) and the reader."""

from __future__ import annotations

import numpy as np
import pytest

from landmarkdb.artifacts import write_text
from landmarkdb.dataset import poses_to_csv
from landmarkdb.errors import InputError
from landmarkdb.localize.queries import QueryPlanParams, path_order, query_plan, read_queries, sampling_area

PARAMS = QueryPlanParams(poses=20, single=10, seed=5, clearance_m=0.3)


def test_plan_is_off_grid_inside_the_area_and_seeded(tiny_preset):
    poses, cameras = query_plan(tiny_preset, PARAMS)
    x0, y0, x1, y1 = sampling_area(tiny_preset)
    x, y = np.asarray(poses.column("x")), np.asarray(poses.column("y"))
    assert ((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)).all()
    spacing = tiny_preset["grid"]["spacing"]
    off = np.hypot((x - x0) % spacing, (y - y0) % spacing)
    assert (off > 1e-6).all()  # continuous positions, not grid points
    assert len(set(poses.column("pose").to_pylist())) == 30
    again = query_plan(tiny_preset, PARAMS)
    assert again[0].equals(poses) and again[1].equals(cameras)
    other = query_plan(tiny_preset, QueryPlanParams(20, 10, 6, 0.3))
    assert not other[0].equals(poses)


def test_positions_keep_clear_of_obstacles(tiny_preset):
    preset = dict(tiny_preset, obstacles=[[2.1, 1.6, 2.5, 2.0, 0.8]])  # a box inside the area
    poses, _ = query_plan(preset, QueryPlanParams(200, 0, 1, 0.2))
    x, y = np.asarray(poses.column("x")), np.asarray(poses.column("y"))
    gap = np.hypot(np.maximum(0, np.maximum(2.1 - x, x - 2.5)), np.maximum(0, np.maximum(1.6 - y, y - 2.0)))
    assert (gap > 0.2).all()


def test_rig_images_share_the_centre_and_keep_the_database_offsets(tiny_preset, tmp_path):
    poses, cameras = query_plan(tiny_preset, PARAMS)
    (tmp_path / "images").mkdir()
    for name in poses.column("image").to_pylist():
        (tmp_path / "images" / name).write_bytes(b"x")  # read_queries checks that each is there
    write_text(tmp_path / "poses.csv", poses_to_csv(poses))
    q = read_queries(tmp_path)
    assert q.protocol == ["rig"] * 20 + ["single"] * 10
    heads = np.array(tiny_preset["headings_deg"], float)
    cx = np.asarray(cameras.column("center_x"))
    true_yaw = np.asarray(cameras.column("yaw_deg"))
    for k in range(20):
        m = q.members(k)
        assert np.allclose(q.offset_deg[m], heads - heads[0])
        assert np.ptp(cx[m]) == 0.0
        assert true_yaw[m[0]] == pytest.approx(q.truth_yaw_deg[k])  # the base image is the truth
    assert np.allclose(q.truth_xy[:, 0], np.asarray(poses.column("x"))[np.r_[np.arange(0, 80, 4), 80:90]])


def test_queries_without_poses_csv_are_single_images_without_truth(tmp_path):
    (tmp_path / "images").mkdir()
    for name in ("b.png", "a.jpg"):
        (tmp_path / "images" / name).write_bytes(b"x")
    q = read_queries(tmp_path)
    assert q.images == ["a.jpg", "b.png"] and q.protocol == ["single", "single"] and not q.has_truth


def test_bad_query_poses_csv_names_the_line(tmp_path):
    (tmp_path / "poses.csv").write_text("image,pose,x,y,yaw_deg\na.png,0,1.0,2.0,x\n")
    with pytest.raises(InputError, match="line 2"):
        read_queries(tmp_path)


def test_path_order_is_a_nearest_neighbour_chain():
    xy = np.array([[0.0, 0.0], [5.0, 0.0], [1.0, 0.0], [2.5, 0.0]])
    assert path_order(xy).tolist() == [0, 2, 3, 1]


def test_a_query_that_is_a_database_image_is_refused(tmp_path):
    from landmarkdb.errors import InputError
    from landmarkdb.localize.queries import check_not_in_database
    (tmp_path / "db").mkdir()
    (tmp_path / "q").mkdir()
    (tmp_path / "db" / "a.png").write_bytes(b"image a")
    (tmp_path / "db" / "b.png").write_bytes(b"image b")
    (tmp_path / "q" / "x.png").write_bytes(b"image x")
    check_not_in_database(tmp_path / "q", ["x.png"], tmp_path / "db")  # disjoint: fine
    (tmp_path / "q" / "y.png").write_bytes(b"image b")  # the same bytes under another name
    with pytest.raises(InputError, match=r"y.png: is the database image .*b.png: a query must never"):
        check_not_in_database(tmp_path / "q", ["x.png", "y.png"], tmp_path / "db")
