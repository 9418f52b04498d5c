"""Captures with known poses (Strecha, KITTI) -> datasets with their truth; end to end on the two
real captures of ../shared/real when they are there."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from PIL import Image
from scipy.spatial.transform import Rotation

from conftest import ROOT, copy_workflow, snakemake
from landmarkdb.camera import world_from_cam
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.errors import InputError
from landmarkdb.import_poses import import_capture, main

# The real captures live beside the repository (CI clones it next to shared/); LANDMARKDB_REAL
# points elsewhere, e.g. from a git worktree.
REAL = Path(os.environ.get("LANDMARKDB_REAL", ROOT.parent / "shared" / "real"))
K = np.array([[500.0, 0, 160.0], [0, 505.0, 120.0], [0, 0, 1]])


def true_cameras(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(world_from_cam rotations, centres) of n cameras on a curve in a frame whose up is z, with
    a few degrees of pitch and roll."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1.5, n)
    centres = np.c_[8 * np.cos(t), 8 * np.sin(t), rng.normal(0, 0.1, n)]
    rots = np.array([world_from_cam(np.degrees(a) + 100, *rng.normal(0, 3, 2)) for a in t])
    return rots, centres


def image(path: Path, size=(320, 240)) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.new("L", size, 128).save(path)


def strecha_folder(root: Path, rots: np.ndarray, centres: np.ndarray, frame: np.ndarray) -> Path:
    """Strecha files of the cameras in another world frame (x_src = frame @ x)."""
    for k, (R, C) in enumerate(zip(rots, centres)):
        name = f"{k:04d}.jpg"
        image(root / "images" / name)
        lines = [" ".join(map(str, row)) for row in K] + ["0 0 0"]
        lines += [" ".join(map(str, row)) for row in frame @ R] + [" ".join(map(str, frame @ C)), "320 240"]
        (root / "gt_cameras").mkdir(exist_ok=True)
        (root / "gt_cameras" / f"{name}.camera").write_text("\n".join(lines) + "\n")
    return root


def kitti_folder(root: Path, rots: np.ndarray, centres: np.ndarray) -> Path:
    """KITTI files: world = camera 0's frame, so up is -y (x_src = frame @ x, frame: z up -> -y)."""
    frame = np.array([[0.0, -1, 0], [0, 0, -1], [1, 0, 0]])  # rows: src axes in z-up coordinates
    rows = [np.c_[frame @ R, frame @ C].ravel() for R, C in zip(rots, centres)]
    root.mkdir(parents=True)
    np.savetxt(root / "poses.txt", rows)
    (root / "calib.txt").write_text("P0: " + " ".join(map(str, np.c_[K, np.zeros(3)].ravel())) + "\n")
    for k in range(len(rots)):
        image(root / "images" / f"{k:06d}.png")
    return root


def level_errors(truth, rots: np.ndarray) -> np.ndarray:
    """Angle (deg) between each imported camera's up and the source's, both in world z-up terms."""
    q = np.c_[tuple(np.asarray(truth.column(c)) for c in ("qx", "qy", "qz", "qw"))]
    up_imported = -Rotation.from_quat(q).inv().as_matrix()[:, :, 1] @ np.array([0, 0, 1.0])
    up_source = -rots[:, :, 1] @ np.array([0, 0, 1.0])
    return np.degrees(np.abs(np.arccos(np.clip(up_imported, -1, 1)) - np.arccos(np.clip(up_source, -1, 1))))


@pytest.mark.parametrize("fmt", ["strecha", "kitti"])
def test_import_keeps_the_true_poses_up_to_a_level_rigid_motion(tmp_path, fmt):
    rots, centres = true_cameras(9)
    frame = Rotation.from_rotvec([0.4, -1.1, 0.3]).as_matrix()
    src = (strecha_folder(tmp_path / "src", rots, centres, frame) if fmt == "strecha"
           else kitti_folder(tmp_path / "src", rots, centres))
    poses = import_capture(fmt, src, tmp_path / "ds")
    ds = tmp_path / "ds"
    assert read_poses(ds / "poses.csv").equals(poses) and poses.column("grid_i").null_count == 9
    cam = read_camera(ds / "camera.yaml")
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (500.0, 505.0, 160.0, 120.0)
    truth = pq.read_table(ds / "gt" / "cameras.parquet")
    assert truth.column_names[:6] == ["image", "pose", "qw", "qx", "qy", "qz"]
    c = np.c_[tuple(np.asarray(truth.column(k)) for k in ("center_x", "center_y", "center_z"))]
    d = lambda p: np.linalg.norm(p[:, None] - p[None], axis=2)  # noqa: E731
    assert np.allclose(d(c), d(centres), atol=1e-9)  # a rigid motion of the truth
    # Up is the cameras' own (Strecha: mean image-down axis, 3 deg tilts average out; KITTI: -y)
    assert np.abs(c[:, 2]).max() < 0.5 and level_errors(truth, rots).max() < (2.0 if fmt == "strecha" else 1e-6)
    assert np.allclose(poses.column("x"), c[:, 0]) and np.allclose(poses.column("y"), c[:, 1])


def test_noise_is_seeded_odometry_error_and_the_cli_reports_bad_input(tmp_path, capsys):
    rots, centres = true_cameras(40)
    src = kitti_folder(tmp_path / "src", rots, centres)
    a = import_capture("kitti", src, tmp_path / "a", noise=True, seed=3)
    b = import_capture("kitti", src, tmp_path / "b", noise=True, seed=3, every=2)
    truth = pq.read_table(tmp_path / "a" / "gt" / "cameras.parquet")
    dx = np.asarray(a.column("x")) - np.asarray(truth.column("center_x"))
    dyaw = (np.asarray(a.column("yaw_deg")) - np.asarray(truth.column("yaw_deg")) + 180) % 360 - 180
    assert 0.02 < dx.std() < 0.09 and 1.0 < dyaw.std() < 3.5
    assert b.num_rows == 20 and b.column("image").to_pylist()[1] == "000002.png"
    (src / "calib.txt").write_text("P0: 1 2 3\n")
    assert main(["kitti", str(src), str(tmp_path / "c")]) == 1
    assert "calib.txt: line 1: P0" in capsys.readouterr().err and not (tmp_path / "c").exists()
    with pytest.raises(InputError, match="already exists"):
        import_capture("kitti", src, tmp_path / "a")


def test_held_out_queries_and_trajectory_never_enter_the_database(tmp_path, capsys):
    from landmarkdb.localize.queries import read_queries
    from landmarkdb.tracking.recording import read_recording
    rots, centres = true_cameras(12)
    src = kitti_folder(tmp_path / "src", rots, centres)
    assert main(["kitti", str(src), str(tmp_path / "ds"), "--noise", "--queries", "every:3", "--trajectory",
                 "drive", "--config", str(ROOT / "config.yaml")]) == 0
    ds = tmp_path / "ds"
    db = read_poses(ds / "poses.csv").column("image").to_pylist()
    queries = read_queries(ds / "queries")
    assert queries.images == ["000001.png", "000004.png", "000007.png", "000010.png"]  # between db images
    assert not set(db) & set(queries.images) and len(db) == 8
    assert sorted(p.name for p in (ds / "images").iterdir()) == db
    truth = pq.read_table(ds / "queries" / "gt" / "cameras.parquet")
    assert np.allclose(queries.truth_xy, np.c_[truth.column("center_x"), truth.column("center_y")])  # true, no noise
    rec = read_recording(ds / "trajectories" / "drive")
    assert rec.images.column("image").to_pylist() == queries.images and rec.offsets_deg == (0.0,)
    assert np.allclose(rec.truth[:, :2], queries.truth_xy) and rec.height_m == 1.65
    step = np.hypot(*np.diff(rec.truth[:, :2], axis=0).T)
    assert np.all(np.abs(np.hypot(rec.odometry[:, 0], rec.odometry[:, 1]) - step) < 0.5 * step)  # noisy
    assert not np.allclose(np.hypot(rec.odometry[:, 0], rec.odometry[:, 1]), step)
    capsys.readouterr()
    with pytest.raises(SystemExit):  # a trajectory is the held-out images: it needs --queries
        main(["kitti", str(src), str(tmp_path / "bad"), "--trajectory", "drive"])
    assert "--trajectory needs --queries" in capsys.readouterr().err and not (tmp_path / "bad").exists()
    with pytest.raises(SystemExit):
        main(["kitti", str(src), str(tmp_path / "bad"), "--queries", "every:1"])
    assert "every:N with N >= 2" in capsys.readouterr().err


# One region setting (measured on both captures), localized and tracked; fewer jobs per stage.
SETTING = "SC+LS_k10_e1"
FAST = {"regions": {"k": [10], "eps": [1], "views": {"k": [4], "eps": [0]}}, "features": {"chunks": 2},
        "classes": {"blocks": 2}, "localize": {"settings": [SETTING]},
        "tracking": {"databases": ["full", SETTING]}}


@pytest.mark.slow
@pytest.mark.parametrize("name,fmt", [("castle-P19", "strecha"), ("kitti-seq1", "kitti")])
def test_real_capture_runs_end_to_end_with_defaults(tmp_path, name, fmt):
    """Import to report on a real capture with the default config: every third image held out as a
    query (kitti-seq1: also as a one-camera trajectory), nominal poses with 5 cm / 2 deg noise.
    Measured with the full defaults (castle-P19: 13 database images and 6 queries, kitti-seq1: 34
    and 17): the filter keeps 362 and 774 classes (min_poses scaled 16 -> 3), SC+LS k10 eps1 covers
    9 of 13 and 33 of 34 poses with 60 and 360 landmarks; the full database localizes 3 of 6 and 17
    of 17 queries within (0.25 m, 2 deg), the region database 2 of 6 and 17 of 17; the single-frame
    tracker on the region database keeps 95 % of kitti's frames within (0.2 m, 6 deg)."""
    if not (REAL / name).is_dir():
        pytest.skip(f"real capture {REAL / name} not found (clone the repository beside shared/, "
                    "or set LANDMARKDB_REAL)")
    root = copy_workflow(tmp_path / "repo")
    ds = root / "data" / "real"
    assert main([fmt, str(REAL / name), str(ds), "--noise", "--symlink", "--queries", "every:3",
                 "--config", str(root / "config.yaml")] + (["--trajectory", "drive"] if fmt == "kitti" else [])) == 0
    (tmp_path / "fast.yaml").write_text(yaml.safe_dump(FAST))
    run = snakemake(root, "--cores", "2", "--configfile", str(tmp_path / "fast.yaml"), "--config",
                    "dataset=real", timeout=2400)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    metrics = json.loads((root / "reports" / "real" / "metrics.json").read_text())
    n = len(read_poses(ds / "poses.csv"))
    poses = metrics["poses"]
    assert poses["ours"]["reference"] == "truth" and poses["colmap_global"]["registered"] >= 0.6 * n
    ours = poses["ours"]  # measured: castle 9 of 13 at 0.21 deg, 8 cm; kitti 34 of 34 at 0.16 deg, 10 cm
    assert ours["registered"] >= 0.6 * n and ours["rot_err_deg_median"] < 1.0 and ours["pos_err_m_median"] < 0.5
    filtering = metrics["filtering"]
    assert filtering["scaled_counts"]["min_poses"] == 3 and filtering["classes_after"] > 100
    regions = pq.read_table(ds / "regions" / f"{SETTING}.parquet")
    assert len(set(regions.column("pose").to_pylist())) >= n / 2  # regions cover half the poses
    assert pq.read_table(ds / "landmarks" / f"{SETTING}.parquet").num_rows >= 10
    loc = metrics["localization"]
    assert loc["truth"] and loc["scaled_thresholds"]["spacing_m"] > 1.0
    queries = loc["methods"]["full"]["single"]["queries"]
    assert queries == (6 if fmt == "strecha" else 17)
    full = loc["methods"]["full"]["single"]["recall_0.25m_2deg"]
    region = loc["methods"][f"regions_{SETTING}"]["single"]["recall_0.25m_2deg"]
    assert full >= (0.3 if fmt == "strecha" else 0.8) and region >= (0.15 if fmt == "strecha" else 0.8)
    assert {f"{m}_{SETTING}" for m in ("kcover", "ilp", "random")} <= set(loc["methods"])
    if fmt == "kitti":
        tracking = metrics["tracking"]["methods"]
        assert tracking[f"single-forward-{SETTING}"]["within_share"] >= 0.8
        assert tracking["single-forward-full"]["within_share"] >= 0.8
        assert any(m.startswith("mcl-forward") for m in tracking)
    html = (root / "reports" / "real" / "index.html").read_text()
    assert "pose graph (no grid indices)" in html and "pose counts scaled to the capture" in html
