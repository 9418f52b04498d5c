"""Dataset format readers: valid input round-trips, bad input is named by file, line and key."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from landmarkdb.camera import Camera
from landmarkdb.render.capture import plan
from landmarkdb.dataset import (camera_to_yaml, check_images, check_pose_graph, unique_poses, has_grid_indices, poses_to_csv,
                                read_camera, read_gray, read_poses)
from landmarkdb.errors import InputError
from landmarkdb.pose_graph import PositionGraph

HEADER = "image,pose,grid_i,grid_j,x,y,yaw_deg\n"


def write(tmp_path, text, name="poses.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_poses_round_trip(tmp_path, tiny_preset):
    poses, _ = plan(tiny_preset)
    back = read_poses(write(tmp_path, poses_to_csv(poses)))
    assert back.equals(poses)


@pytest.mark.parametrize("body,needle", [
    ("", "no rows"),
    ("a.png,0,0,0,0.0,0.0\n", "line 2: column 'yaw_deg' must be a number"),
    ("a.png,zero,0,0,0.0,0.0,0\n", "line 2: column 'pose' must be an integer, got 'zero'"),
    ("a.png,0,0,0,nan,0.0,0\n", "line 2: column 'x' is not finite"),
    ("a.png,0,0,0,0,0,0\na.png,1,1,0,1,0,0\n", "line 3: image 'a.png' is listed twice"),
    ("a.png,0,0,0,0,0,0\nb.png,0,1,0,0,0,90\n", "pose 0 has other grid indices or position"),
    ("a.png,0,0,0,0,0,0\nb.png,1,0,0,1,0,0\n", "poses 0 and 1 share grid cell (0, 0)"),
    (",0,0,0,0,0,0\n", "line 2: column 'image' is empty"),
])
def test_bad_poses_csv(tmp_path, body, needle):
    p = write(tmp_path, HEADER + body)
    with pytest.raises(InputError, match="poses.csv") as info:
        read_poses(p)
    assert needle in str(info.value)


def test_missing_columns(tmp_path):
    with pytest.raises(InputError, match="missing column.*grid_i"):
        read_poses(write(tmp_path, "image,pose,grid_j,x,y,yaw_deg\na.png,0,0,0,0,0\n"))


def test_camera_round_trip(tmp_path):
    cam = Camera.from_hfov(640, 480, 60.0)
    assert read_camera(write(tmp_path, camera_to_yaml(cam), "camera.yaml")) == cam


@pytest.mark.parametrize("text,needle", [
    ("width: 640\nheight: 480\nfy: 500\ncx: 320\ncy: 240\n", "key 'fx' is missing"),
    ("width: 640\nheight: 480\nfx: 0\nfy: 500\ncx: 320\ncy: 240\n", "key 'fx' must be positive"),
    ("width: 640\nheight: 480\nfx: -5\nfy: 500\ncx: 320\ncy: 240\n", "key 'fx' must be positive"),
    ("width: 640\nheight: 480\nfx: abc\nfy: 500\ncx: 320\ncy: 240\n", "key 'fx' must be a number"),
    ("width: 640.5\nheight: 480\nfx: 5\nfy: 500\ncx: 320\ncy: 240\n", "key 'width' must be an integer"),
    ("model: OPENCV\nwidth: 640\n", "only PINHOLE is supported"),
    ("- 1\n- 2\n", "must be a mapping"),
    ("width: [1\n", "not valid YAML"),
])
def test_bad_camera(tmp_path, text, needle):
    with pytest.raises(InputError, match="camera.yaml") as info:
        read_camera(write(tmp_path, text, "camera.yaml"))
    assert needle in str(info.value)


def _images(tmp_path, names):
    d = tmp_path / "images"
    d.mkdir()
    img = np.random.default_rng(0).integers(0, 255, (48, 64, 3), dtype=np.uint8)
    for n in names:
        cv2.imwrite(str(d / n), img)
    return d


def _table(tmp_path, names):
    rows = "".join(f"{n},{k},{k},0,{k}.0,0.0,0\n" for k, n in enumerate(names))
    return read_poses(write(tmp_path, HEADER + rows))


def test_images_listed_and_present(tmp_path):
    d = _images(tmp_path, ["a.png", "b.png"])
    (d / ".snakemake_timestamp").write_text("")  # hidden files are ignored
    check_images(_table(tmp_path, ["a.png", "b.png"]), d, "poses.csv")
    with pytest.raises(InputError, match="line 4: image 'c.png' is not in"):
        check_images(_table(tmp_path, ["a.png", "b.png", "c.png"]), d, "poses.csv")
    (d / "notes.txt").write_text("hello")
    with pytest.raises(InputError, match="notes.txt: is not listed in poses.csv"):
        check_images(_table(tmp_path, ["a.png", "b.png"]), d, "poses.csv")


def test_bad_image_files(tmp_path):
    d = _images(tmp_path, ["good.png"])
    cam = Camera(64, 48, 50.0, 50.0, 31.5, 23.5)
    assert read_gray(d / "good.png", cam).shape == (48, 64)
    (d / "empty.png").write_bytes(b"")
    with pytest.raises(InputError, match="empty.png: is empty"):
        read_gray(d / "empty.png", cam)
    data = (d / "good.png").read_bytes()
    (d / "cut.png").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="cut.png: cannot be decoded"):
        read_gray(d / "cut.png", cam)
    (d / "text.png").write_text("not an image at all")
    with pytest.raises(InputError, match="text.png: cannot be decoded"):
        read_gray(d / "text.png", cam)
    with pytest.raises(InputError, match=r"good.png: is 64x48 px but camera.yaml says 80x60"):
        read_gray(d / "good.png", Camera(80, 60, 50.0, 50.0, 39.5, 29.5))


def test_pose_rows_maps_ids_and_names_unknown_ones():
    from landmarkdb.dataset import pose_rows

    ids = np.array([3, 7, 9])
    assert pose_rows(ids, np.array([9, 3, 3]), "vis.parquet").tolist() == [2, 0, 0]
    for bad in ([4], [10]):
        with pytest.raises(InputError, match="vis.parquet: column 'pose' holds ids"):
            pose_rows(ids, np.array(bad), "vis.parquet")


NO_GRID = "image,pose,x,y,yaw_deg\n"


def test_poses_without_grid_indices_are_snapped(tmp_path, tiny_preset):
    poses, _ = plan(tiny_preset)
    spacing = tiny_preset["grid"]["spacing"]
    rows = zip(*(poses.column(c).to_pylist() for c in ("image", "pose", "x", "y", "yaw_deg")))
    text = NO_GRID + "".join(f"{n},{p},{x + 0.3 * spacing},{y - 0.2 * spacing},{h}\n"
                             for n, p, x, y, h in rows)
    back = read_poses(write(tmp_path, text), snap_spacing=spacing)
    assert back.column("grid_i").equals(poses.column("grid_i"))  # the preset's grid starts at 0, 0
    assert back.column("grid_j").equals(poses.column("grid_j"))
    with_grid = read_poses(write(tmp_path, poses_to_csv(poses), "grid.csv"), snap_spacing=100.0)
    assert with_grid.equals(poses)  # given grid indices win over the spacing


def test_empty_grid_columns_count_as_absent(tmp_path):
    p = write(tmp_path, HEADER + "a.png,0,,,2.0,1.0,0\nb.png,1,,,2.5,1.0,0\nc.png,1,,,2.5,1.0,90\n")
    assert not has_grid_indices(p)
    back = read_poses(p, snap_spacing=0.5)
    assert back.column("grid_i").to_pylist() == [0, 1, 1]
    assert back.column("grid_j").to_pylist() == [0, 0, 0]
    assert has_grid_indices(write(tmp_path, HEADER + "a.png,0,0,0,2.0,1.0,0\n", "g.csv"))


@pytest.mark.parametrize("body,spacing,needle", [
    ("a.png,0,1.0,2.0,0\nb.png,1,1.1,2.0,0\n", 0.25,
     "poses 0 at (1, 2) and 1 at (1.1, 2) snap to one grid cell (0, 0) at "
     "pose_graph.snap_spacing 0.25 m"),
    ("a.png,0,1.0,2.0,0\nb.png,0,1.5,2.0,90\n", None, "pose 0 has other grid indices or position"),
    ("a.png,0,1.0,2.0,0\nb.png,0,1.5,2.0,90\n", 0.25, "pose 0 has other grid indices or position"),
])
def test_bad_poses_without_grid_indices(tmp_path, body, spacing, needle):
    with pytest.raises(InputError, match="poses.csv") as info:
        read_poses(write(tmp_path, NO_GRID + body), snap_spacing=spacing)
    assert needle in str(info.value)


def test_partly_empty_grid_column_is_an_error(tmp_path):
    with pytest.raises(InputError, match="line 3: column 'grid_i' must be an integer, got ''"):
        read_poses(write(tmp_path, HEADER + "a.png,0,0,0,0,0,0\nb.png,1,,0,1,0,0\n"), snap_spacing=1.0)


def test_poses_without_grid_indices_keep_null_grid_and_need_a_position_graph(tmp_path):
    p = write(tmp_path, NO_GRID + "a.png,0,0.0,0.0,0\nb.png,1,1.7,0.2,0\nc.png,2,3.1,0.9,0\n")
    poses = read_poses(p)
    assert poses.column("grid_i").null_count == 3 and unique_poses(poses)["grid_i"] is None
    check_pose_graph(poses, 4, p, PositionGraph("rng"))  # a curve: every pose has a neighbour
    with pytest.raises(InputError, match="pose_graph.graph is grid: give them, set "
                                         "pose_graph.snap_spacing"):
        check_pose_graph(poses, 4, p, None)
    with pytest.raises(InputError, match=r"line 2: pose 0 at \(0, 0\) has no neighbour in the radius "
                                         r"pose graph .*raise pose_graph.radius \(now 0.5\)"):
        check_pose_graph(poses, 4, p, PositionGraph("radius", radius=0.5))
