"""Degenerate but valid input runs through to the report, which says what could not be done.

Two user datasets made from the rendered room-tiny preset run together (one Snakemake invocation,
both reports as targets): ``blank`` has one uniform grey image (no keypoints) and a pose whose four
images are all grey (it sees no feature, fewer than any k); ``single`` is one pose with its four
images. The filter is relaxed so that classes of these 12-pose and 1-pose grids survive it, and
the settings k = 4 and k = 100000 (more features than any pose sees) are decomposed.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pyarrow.compute as pc
import pytest
import yaml

from conftest import copy_workflow, snakemake, user_dataset
from landmarkdb.artifacts import read_parquet
from landmarkdb.dataset import read_poses

BIG_K = 100_000
OVERLAY = {
    "features": {"chunks": 1},
    "classes": {"blocks": 1},
    "filter": {"min_poses": 1, "block": 1, "trim_min_neighbours": 0},
    "regions": {"algorithms": ["B.2"], "k": [4, BIG_K], "eps": [0], "delta": 3},
}
BLANK_IMAGE = "p0000_h000.png"
BLIND_POSE = 11  # its four images p0011_h*.png are blank


def blank(path: Path) -> None:
    cv2.imwrite(str(path), np.full((240, 320), 128, np.uint8))


def only_pose_zero(d: Path) -> None:
    lines = (d / "poses.csv").read_text().splitlines()
    keep = [lines[0]] + [line for line in lines[1:] if line.split(",")[1] == "0"]
    (d / "poses.csv").write_text("\n".join(keep) + "\n")
    listed = {line.split(",")[0] for line in keep[1:]}
    for p in (d / "images").iterdir():
        if p.name not in listed:
            p.unlink()


@pytest.fixture(scope="module")
def run(tmp_path_factory, tiny_dataset):
    root = copy_workflow(tmp_path_factory.mktemp("degenerate") / "repo")
    d = user_dataset(tiny_dataset, root / "data" / "blank")
    for p in [d / "images" / BLANK_IMAGE, *(d / "images").glob(f"p{BLIND_POSE:04d}_*.png")]:
        blank(p)
    only_pose_zero(user_dataset(tiny_dataset, root / "data" / "single"))
    (root / "overlay.yaml").write_text(yaml.safe_dump(OVERLAY))
    proc = snakemake(root, "--cores", "2", "reports/blank/index.html", "reports/single/index.html",
                     "--configfile", "overlay.yaml", "--config", "dataset=blank")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return root


def metrics(root: Path, dataset: str) -> dict:
    return json.loads((root / "reports" / dataset / "metrics.json").read_text())


def decomposition(m: dict, k: int) -> dict:
    (entry,) = [e for e in pose_settings(m) if e["k"] == k]
    return entry


def pose_settings(m: dict) -> list[dict]:
    """The decomposition entries of the pose-level settings (regions.views adds view-level ones)."""
    return [e for e in m["decomposition"] if e["nodes"] == "poses"]


@pytest.mark.slow
def test_images_without_keypoints_are_kept_empty(run):
    data = run / "data" / "blank"
    names = read_poses(data / "poses.csv").column("image").to_pylist()
    features = read_parquet(data / "features.parquet", ["image"])
    counts = dict(zip(*np.unique(features.column("image").to_numpy(zero_copy_only=False),
                                 return_counts=True)))
    blind = {n for n in names if n.startswith(f"p{BLIND_POSE:04d}_")}
    assert set(counts) == set(names) - blind - {BLANK_IMAGE} and min(counts.values()) > 10
    fitted = read_parquet(data / "poses.parquet", ["image", "method", "registered"])
    for method in ("ours", "colmap_incremental", "colmap_global"):
        rows = fitted.filter(pc.equal(fitted.column("method"), method))
        registered = dict(zip(rows.column("image").to_pylist(), rows.column("registered").to_pylist()))
        assert set(registered) == set(names)  # every image has a row ...
        assert not any(registered[n] for n in blind)  # ... a pose without keypoints has no pose
        if method != "ours":  # ours may place the blank image by its pose's other images
            assert not registered[BLANK_IMAGE]


@pytest.mark.slow
def test_pose_seeing_fewer_than_k_features_is_left_out(run):
    data = run / "data" / "blank"
    vis = read_parquet(data / "visibility_filtered.parquet", ["pose", "class"])
    seen = dict(zip(*np.unique(np.asarray(vis.column("pose")), return_counts=True)))
    assert BLIND_POSE not in seen
    coverable = {int(p) for p, n in seen.items() if n >= 4}
    regions = read_parquet(data / "regions" / "B.2_k4_e0.parquet")
    covered = set(regions.column("pose").to_pylist())
    assert regions.num_rows and covered <= coverable
    entry = decomposition(metrics(run, "blank"), 4)
    assert entry["regions"] == len(set(regions.column("region").to_pylist())) >= 1
    landmarks = read_parquet(data / "landmarks" / "B.2_k4_e0.parquet", ["region", "pose", "feature"])
    assert BLIND_POSE not in landmarks.column("pose").to_pylist()
    assert landmarks.num_rows >= 4


@pytest.mark.slow
def test_setting_where_no_region_can_be_formed_is_reported(run):
    m = metrics(run, "blank")
    assert decomposition(m, BIG_K)["regions"] == 0
    assert m["landmarks"][f"B.2_k{BIG_K}_e0"]["features"] == 0
    assert read_parquet(run / "data" / "blank" / "regions" / f"B.2_k{BIG_K}_e0.parquet").num_rows == 0
    assert read_parquet(run / "data" / "blank" / "landmarks" / f"B.2_k{BIG_K}_e0.parquet").num_rows == 0
    html = (run / "reports" / "blank" / "index.html").read_text()
    assert f"No region: no pose sees {BIG_K} filtered features: lower regions.k or regions.eps." in html
    assert (run / "reports" / "blank" / "figures" / f"decomposition_B.2_k{BIG_K}_e0.png").stat().st_size


@pytest.mark.slow
def test_single_pose_dataset_runs_and_says_no_region_can_be_formed(run):
    data = run / "data" / "single"
    assert read_poses(data / "poses.csv").num_rows == 4
    assert set(read_parquet(data / "features.parquet", ["image"]).column("image").to_pylist()) == \
        {f"p0000_h{h:03d}.png" for h in (0, 90, 180, 270)}
    m = metrics(run, "single")
    assert m["classes"]["mutual_matches"] == 0  # no second pose to match with
    assert m["filtering"]["classes_after"] > 0
    # the one pose sees k = 4 features, but a region must cover more than delta = 3 new poses
    assert decomposition(m, 4)["regions"] == 0 and decomposition(m, 4)["holes"] == 1
    assert all(e["regions"] == 0 for e in pose_settings(m))
    html = (run / "reports" / "single" / "index.html").read_text()
    assert "No region could be formed in any setting" in html
    assert "k-coverable, but no candidate region covers more than delta = 3 new poses" in html
