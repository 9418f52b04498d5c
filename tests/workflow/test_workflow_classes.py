"""End to end: the classes stage of the workflow on the room-tiny preset (fixture tiny_run)."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import yaml

from conftest import snakemake
from landmarkdb.artifacts import read_provenance
from landmarkdb.classes.tables import CLASSES_SCHEMA, VISIBILITY_SCHEMA
from landmarkdb.dataset import read_poses


def test_classes_and_visibility(tiny_run, config):
    data = tiny_run / "data" / "room-tiny"
    classes = pq.read_table(data / "classes.parquet")
    features = pq.read_table(data / "features.parquet", columns=["image", "keypoint"])
    assert classes.schema.remove_metadata() == CLASSES_SCHEMA
    assert classes.column("image").equals(features.column("image"))
    assert classes.column("keypoint").equals(features.column("keypoint"))
    poses = read_poses(data / "poses.csv")
    image_pose = dict(zip(poses.column("image").to_pylist(), poses.column("pose").to_pylist()))
    pose = classes.column("pose").to_numpy()
    assert pose.tolist() == [image_pose[n] for n in classes.column("image").to_pylist()]

    cls = classes.column("class").fill_null(-1).to_numpy()
    reason = classes.column("excluded")
    assert ((cls < 0) == reason.is_valid().to_numpy(zero_copy_only=False)).all()
    kept = cls >= 0
    assert kept.any() and (~kept).any()
    # one feature per pose per retained class; ids 0..n-1
    pc = np.c_[pose[kept], cls[kept]]
    assert len(np.unique(pc, axis=0)) == len(pc)
    assert np.array_equal(np.unique(cls[kept]), np.arange(cls.max() + 1))

    vis = pq.read_table(data / "visibility.parquet")
    assert vis.schema.remove_metadata() == VISIBILITY_SCHEMA
    assert np.array_equal(np.c_[vis.column("pose"), vis.column("class")], np.unique(pc, axis=0))

    prov = read_provenance(data / "classes.parquet")
    assert prov["stage"] == "classes"
    assert {k: prov["params"][k] for k in ("eps", "tau")} == {k: config["classes"][k] for k in ("eps", "tau")}

    counts = json.loads((data / "metrics" / "classes.json").read_text())["classes"]
    assert counts["classes_retained"] == cls.max() + 1
    assert counts["image_features"] == classes.num_rows
    # members the geometry check removed leave their class retained; the rest exclude components
    removed = np.array([r == "inconsistent_geometry" for r in reason.to_pylist()])
    component = classes.column("component").to_numpy()
    excluded_components = np.unique(component[~kept & ~removed])
    assert sum(counts["classes_excluded"].values()) == len(excluded_components)
    assert not np.isin(component[removed], excluded_components).any()
    assert counts["image_features_excluded"]["inconsistent_geometry"] == removed.sum()
    assert sum(counts["poses_per_class_histogram"].values()) == counts["classes_retained"]


def test_classes_truth_scores(tiny_run):
    scores = json.loads((tiny_run / "data" / "room-tiny" / "metrics" / "classes_truth.json").read_text())
    s = scores["classes"]
    assert s["truth_classes_evaluated"] > 100
    # measured 0.88 purity, 0.98 precision, 0.40 recall on room-tiny (tau 250, eps 5): a broken
    # matcher (e.g. no symmetry check, or classes merged wholesale) falls far below these floors
    assert s["purity"] >= 0.8 and s["pairwise_precision"] >= 0.95 and s["pairwise_recall"] >= 0.25
    assert s["keypoints_without_surface"] == 0


def test_changed_tau_reruns_the_classes_stage_only(tiny_run, tmp_path):
    overlay = tmp_path / "tau.yaml"
    overlay.write_text(yaml.safe_dump({"classes": {"tau": 200}}))
    dry = snakemake(tiny_run, "-n", "--configfile", str(overlay), "--config", "dataset=room-tiny")
    out = dry.stdout + dry.stderr
    assert dry.returncode == 0, out
    assert "classes_match" in out and "classes_gather" in out and "classes_truth" in out
    assert "features_chunk" not in out and "render_dataset" not in out
