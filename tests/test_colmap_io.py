"""COLMAP import into the dataset format and export of our results (landmarkdb.colmap_io)."""

from __future__ import annotations

import itertools

import numpy as np
import pyarrow.parquet as pq
import pycolmap
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from landmarkdb.camera import world_from_cam
from landmarkdb.colmap_io import (export_model, floor_basis, grid_angle, import_model, main,
                                  pinhole_camera)
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.errors import InputError

SPACING = 0.5
GRID = [(i, j) for j in range(2) for i in range(3)]
HEADINGS = (0.0, 90.0, 200.0)


def pinhole(model: str = "PINHOLE", params=(300.0, 310.0, 160.5, 120.5)) -> pycolmap.Camera:
    return pycolmap.Camera(model=model, width=320, height=240, params=list(params), camera_id=1)


def synthetic_model(tmp_path, camera=None, frame=None, scale=3.0, offset=(5.0, -2.0, 7.0),
                    text=False, cells=GRID):
    """A COLMAP model of level cameras at a grid of poses (headings HEADINGS) in an arbitrary
    model frame (rotation ``frame``, ``scale`` model units per metre, ``offset``), and dummy image
    files under images/cam/. Returns (model dir, images dir, truth rows)."""
    frame = Rotation.from_rotvec([0.3, -0.5, 0.8]) if frame is None else frame
    rec = pycolmap.Reconstruction()
    rec.add_camera_with_trivial_rig(camera or pinhole())
    images = tmp_path / "images"
    (images / "cam").mkdir(parents=True)
    truth = []
    F = frame.as_matrix()
    for pose, (i, j) in enumerate(cells):
        centre_m = scale * F @ np.array([i * SPACING, j * SPACING, 1.2]) + np.asarray(offset)
        for h in HEADINGS:
            name = f"cam/p{pose}_h{int(h):03d}.png"
            (images / name).write_bytes(b"not decoded by the import")
            R = world_from_cam(h).T @ F.T  # cam_from_model
            rot = pycolmap.Rotation3d(Rotation.from_matrix(R).as_quat())
            image = pycolmap.Image(name=name, camera_id=1, image_id=len(truth) + 1)
            rec.add_image_with_trivial_frame(image, pycolmap.Rigid3d(rot, -R @ centre_m))
            truth.append({"image": name.replace("/", "_"), "pose": pose, "i": i, "j": j, "yaw": h})
    model = tmp_path / "sparse"
    model.mkdir()
    (rec.write_text if text else rec.write)(model)
    return model, images, truth


@pytest.mark.parametrize("text", [False, True])
def test_import_recovers_poses_of_an_arbitrarily_placed_model(tmp_path, text):
    model, images, truth = synthetic_model(tmp_path, text=text)
    poses = import_model(model, images, tmp_path / "mine", spacing=SPACING, scale=1 / 3.0)
    back = read_poses(tmp_path / "mine" / "poses.csv")
    assert back.equals(poses)
    copied = sorted(p.name for p in (tmp_path / "mine" / "images").iterdir())
    assert copied == sorted(t["image"] for t in truth)
    rows = {n: k for k, n in enumerate(poses.column("image").to_pylist())}
    col = {c: np.asarray(poses.column(c)) for c in ("pose", "grid_i", "grid_j", "x", "y", "yaw_deg")}
    for a, b in itertools.combinations(truth, 2):
        ra, rb = rows[a["image"]], rows[b["image"]]
        assert (col["pose"][ra] == col["pose"][rb]) == (a["pose"] == b["pose"])
        true_d = SPACING * np.hypot(a["i"] - b["i"], a["j"] - b["j"])
        d = np.hypot(col["x"][ra] - col["x"][rb], col["y"][ra] - col["y"][rb])
        assert d == pytest.approx(true_d, abs=1e-9)
        manhattan = (abs(col["grid_i"][ra] - col["grid_i"][rb])
                     + abs(col["grid_j"][ra] - col["grid_j"][rb]))
        assert manhattan == abs(a["i"] - b["i"]) + abs(a["j"] - b["j"])
        turn = (col["yaw_deg"][ra] - col["yaw_deg"][rb]) - (a["yaw"] - b["yaw"])
        assert (turn + 180) % 360 - 180 == pytest.approx(0, abs=1e-7)  # same turns, not mirrored
    cam = read_camera(tmp_path / "mine" / "camera.yaml")
    assert (cam.width, cam.height, cam.fx, cam.fy) == (320, 240, 300.0, 310.0)
    assert (cam.cx, cam.cy) == (160.0, 120.0)  # COLMAP's (0.5, 0.5) pixel centre moved to (0, 0)


def test_simple_pinhole_and_zero_distortion_convert_radial_models_do_not():
    cam = pinhole_camera(pinhole("SIMPLE_PINHOLE", (250.0, 100.5, 80.5)), "m")
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (250.0, 250.0, 100.0, 80.0)
    assert pinhole_camera(pinhole("OPENCV", (250.0, 260.0, 100.5, 80.5, 0, 0, 0, 0)), "m").fy == 260.0
    with pytest.raises(InputError, match="distortion"):
        pinhole_camera(pinhole("SIMPLE_RADIAL", (250.0, 100.5, 80.5, 0.01)), "m")
    with pytest.raises(InputError, match="not a pinhole"):
        pinhole_camera(pinhole("OPENCV_FISHEYE", (250.0, 250.0, 100.5, 80.5, 0, 0, 0, 0)), "m")


def test_import_rejects_bad_input(tmp_path):
    radial = pinhole("RADIAL", (300.0, 160.5, 120.5, 0.1, 0))
    model, images, _ = synthetic_model(tmp_path / "radial", camera=radial)
    with pytest.raises(InputError, match="undistort"):
        import_model(model, images, tmp_path / "a", spacing=SPACING, scale=1 / 3.0)
    model, images, _ = synthetic_model(tmp_path / "ok")
    with pytest.raises(InputError, match="snap to one grid cell"):
        import_model(model, images, tmp_path / "b", spacing=2.5 * SPACING, merge_radius=0.1,
                     scale=1 / 3.0)
    (images / "cam" / "p0_h000.png").unlink()
    with pytest.raises(InputError, match="p0_h000.png: image of the model not found"):
        import_model(model, images, tmp_path / "c", spacing=SPACING, scale=1 / 3.0)
    with pytest.raises(InputError, match="COLMAP model folder not found"):
        import_model(tmp_path / "nothing", images, tmp_path / "d", spacing=SPACING)
    assert not any((tmp_path / d).exists() for d in "abcd")  # nothing written on failure


def test_floor_basis_choices():
    centres = np.array([[0, 0, 1], [1, 0, 1.0], [0, 2, 1.0], [1, 2, 1.0]])
    up = np.tile([0, 0, 1.0], (4, 1))
    for choice in ("+z", "cameras", "plane"):
        assert np.allclose(floor_basis(centres, up, choice, "m"), np.eye(3))
    flipped = floor_basis(centres, up, "-z", "m")
    assert np.allclose(flipped[2], [0, 0, -1]) and np.isclose(np.linalg.det(flipped), 1)
    with pytest.raises(InputError, match="collinear"):
        floor_basis(np.array([[0, 0, 1], [1, 0, 1], [2, 0, 1.0]]), up[:3], "plane", "m")


@settings(max_examples=20, deadline=None)
@given(st.floats(-44.0, 44.0), st.integers(0, 2**32 - 1))
def test_grid_angle_recovers_the_turn_of_a_grid(angle, seed):
    rng = np.random.default_rng(seed)
    xy = np.array([(i, j) for i in range(4) for j in range(3)], dtype=float) * 0.25
    xy = xy @ Rotation.from_euler("z", angle, degrees=True).as_matrix()[:2, :2].T + rng.normal(0, 5, 2)
    assert grid_angle(xy) == pytest.approx(angle, abs=1e-6)


def test_truth_exported_and_imported_again_matches_the_dataset(tiny_run, tmp_path):
    data = tiny_run / "data" / "room-tiny"
    rec = export_model(data, tmp_path / "colmap", method="truth")
    original = read_poses(data / "poses.csv")
    names = original.column("image").to_pylist()
    assert rec.num_reg_images() == len(names) and rec.num_points3D() > 0
    truth = pq.read_table(data / "gt" / "cameras.parquet").to_pandas().set_index("image").loc[names]
    for image in rec.images.values():  # the model holds the true poses, untouched by triangulation
        centre = truth.loc[image.name, ["center_x", "center_y", "center_z"]].to_numpy(float)
        assert np.allclose(image.projection_center(), centre, atol=1e-9)
    db = pycolmap.Database.open(tmp_path / "colmap" / "database.db")
    try:
        image = db.read_image_with_name(names[5])
        stored = db.read_descriptors(image.image_id).data
    finally:
        db.close()
    features = pq.read_table(data / "features.parquet").to_pandas()
    mine = features[features.image == names[5]].sort_values("keypoint")
    assert np.array_equal(stored, np.stack(mine.descriptor.to_numpy()))

    for kwargs, dest in (({"up": "+z", "align": False}, "exact"), ({}, "default")):
        back = import_model(tmp_path / "colmap" / "sparse" / "0", data / "images", tmp_path / dest,
                            spacing=0.25, **kwargs).to_pandas().set_index("image").loc[names]
        orig = original.to_pandas().set_index("image")
        assert (back[["pose", "grid_i", "grid_j"]] == orig[["pose", "grid_i", "grid_j"]]).all().all()
        assert np.abs(back[["x", "y"]].to_numpy() - orig[["x", "y"]].to_numpy()).max() < 0.1  # jitter
        assert np.abs((back.yaw_deg - orig.yaw_deg + 180) % 360 - 180).max() < 5  # 1 deg jitter
    exact = read_poses(tmp_path / "exact" / "poses.csv").to_pandas().set_index("image").loc[names]
    mean_centre = truth.groupby("pose")[["center_x", "center_y"]].transform("mean")
    assert np.abs(exact[["x", "y"]].to_numpy() - mean_centre.to_numpy()).max() < 1e-9
    assert np.abs((exact.yaw_deg - truth.yaw_deg + 180) % 360 - 180).max() < 0.05  # 0.3 deg tilts


def test_cli_reports_bad_input_in_one_line(tiny_run, tmp_path, capsys):
    args = ["export", str(tiny_run / "data" / "room-tiny"), str(tmp_path / "x"), "--method", "nope"]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "no method 'nope'" in err and err.count("\n") == 1


def test_import_without_a_spacing_writes_a_position_graph_dataset(tmp_path):
    model, images, truth = synthetic_model(tmp_path)
    poses = import_model(model, images, tmp_path / "mine", scale=1 / 3.0)  # no hand-picked spacing
    assert poses.column("grid_i").null_count == poses.num_rows
    back = read_poses(tmp_path / "mine" / "poses.csv")
    assert back.equals(poses) and len(set(back.column("pose").to_pylist())) == len(GRID)
    xy = np.unique(np.c_[back.column("x"), back.column("y")].round(6), axis=0)
    d = np.linalg.norm(xy[:, None] - xy[None], axis=2)
    assert np.allclose(np.sort(d[d > 0])[:7], SPACING)  # the 3 x 2 grid's 7 sides, metric


def test_import_refuses_what_the_pipeline_would_refuse_and_leaves_nothing(tmp_path):
    model, images, _ = synthetic_model(tmp_path, cells=[(0, 0), (1, 0), (3, 0)])
    with pytest.raises(InputError, match="no neighbour in the 4-connected pose graph"):
        import_model(model, images, tmp_path / "mine", spacing=SPACING, scale=1 / 3.0)
    assert not (tmp_path / "mine" / "poses.csv").exists() and not (tmp_path / "mine" / "images").exists()
