"""End to end: the poses stage of the workflow on the room-tiny preset (fixture tiny_run)."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pyarrow.parquet as pq
import pycolmap

from landmarkdb.artifacts import read_provenance
from landmarkdb.dataset import read_poses
from landmarkdb.poses.tables import CENTRE, QUAT_CFW

METHODS = ["ours", "ours_refined", "colmap_incremental", "colmap_global", "truth"]


def test_pairs_and_poses_tables(tiny_run):
    data = tiny_run / "data" / "room-tiny"
    names = read_poses(data / "poses.csv").column("image").to_pylist()
    pairs = pq.read_table(data / "pairs.parquet").to_pandas()
    assert len(pairs) > 0 and (pairs.pose_a != pairs.pose_b).all()
    assert set(pairs.model) <= {"essential", "homography"} and (pairs.weight >= 0).all()
    first = pairs.drop_duplicates("pair")
    assert (first.model == "essential").all()  # every pair leads with its essential matrix
    assert (first.matches == first.keypoint_a.map(len)).all()
    assert read_provenance(data / "pairs.parquet")["stage"] == "poses"

    poses = pq.read_table(data / "poses.parquet").to_pandas()
    assert sorted(poses.method.unique()) == sorted(METHODS)
    assert all(poses[poses.method == m].image.tolist() == names for m in METHODS)
    values = poses[QUAT_CFW + CENTRE].to_numpy()
    reg = poses.registered.to_numpy()
    assert np.isfinite(values[reg]).all() and np.isnan(values[~reg]).all()
    # an unregistered image has a null pose and a reason, a registered one no reason
    assert (poses.unregistered_reason.isna().to_numpy() == reg).all()
    q = poses.loc[reg, QUAT_CFW].to_numpy()
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0)
    truth = pq.read_table(data / "gt" / "cameras.parquet").to_pandas()
    t = poses[poses.method == "truth"]
    assert np.allclose(t[CENTRE].to_numpy(), truth[CENTRE].to_numpy())
    # room-tiny (48 images of 320 x 240 px) is coarse: with descriptor matches (~43 inliers per
    # pair) ours registered all 48 images at ~2.4° median rotation error, with class
    # correspondences alone 0 to 32; the accuracy targets are for room. Whatever is registered
    # shares one centre per pose.
    ours = poses[(poses.method == "ours") & poses.registered]
    pose_of = dict(zip(names, read_poses(data / "poses.csv").column("pose").to_pylist()))
    spread = ours.groupby(ours.image.map(pose_of))[CENTRE].agg(lambda x: x.max() - x.min())
    assert (spread.to_numpy() < 1e-9).all()


def test_metrics_and_colmap_files(tiny_run, tmp_path):
    data = tiny_run / "data" / "room-tiny"
    metrics = json.loads((data / "metrics" / "poses.json").read_text())["poses"]
    poses = pq.read_table(data / "poses.parquet").to_pandas()
    for method in METHODS[:4]:
        m = metrics[method]
        assert m["reference"] == "truth" and m["seconds"] > 0
        assert m["registered"] == poses[poses.method == method].registered.sum()
        for key in ("rot_err_deg_median", "rot_err_deg_max", "pos_err_m_median"):
            assert m[key] is None or m[key] >= 0
    ours = metrics["ours"]
    assert ours["seconds"] == ours["pair_seconds"] + ours["fit_seconds"]
    refined = metrics["ours_refined"]
    assert refined["seconds"] == ours["seconds"] + refined["refine_seconds"]
    assert refined["images_refined"] + refined["images_not_refined"] == ours["registered"]
    assert ours["camera_tilt_deg_median"] >= 0 and "unregistered_images" in ours
    # one database per image-graph component, together every image that has a pair
    components = json.loads((data / "colmap" / "components.json").read_text())
    images, pairs = 0, 0
    for k, names in enumerate(components["components"]):
        copy = tmp_path / f"{k}.db"  # opening a database rewrites it: the run's stays untouched
        shutil.copyfile(data / "colmap" / "databases" / f"{k}.db", copy)
        db = pycolmap.Database.open(copy)
        try:
            assert sorted(i.name for i in db.read_all_images()) == sorted(names)
            images, pairs = images + db.num_images(), pairs + db.num_matched_image_pairs()
        finally:
            db.close()
    assert images + components["images_in_no_component"] == metrics["images"]
    assert 0 < pairs <= metrics["pairs"]["candidates"]
    for mapper in ("incremental", "global"):
        # every model of every component is scored, and each image is in at most one
        built = sorted((data / "colmap").glob(f"*/{mapper}/sparse/*/images.bin"))
        m = metrics[f"colmap_{mapper}"]
        assert len(m.get("models", [])) == len(built)
        assert sum(e["registered"] for e in m.get("models", [])) == m["registered"]
        method = poses[(poses.method == f"colmap_{mapper}") & poses.registered]
        assert set(method.model) <= {e["model"] for e in m.get("models", [])}
