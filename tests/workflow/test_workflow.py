"""End to end: the Snakemake workflow on the room-tiny preset, reruns and provenance."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import yaml

from conftest import snakemake
from landmarkdb.artifacts import checksum, read_provenance
from landmarkdb.dataset import read_camera, read_poses
from landmarkdb.features import FEATURES_SCHEMA, descriptors


def test_tiny_dataset_is_rendered(tiny_run, tiny_preset):
    data = tiny_run / "data" / "room-tiny"
    poses = read_poses(data / "poses.csv")
    nx, ny = tiny_preset["grid"]["shape"]
    assert poses.num_rows == nx * ny * len(tiny_preset["headings_deg"])
    files = sorted(p.name for p in (data / "images").iterdir() if not p.name.startswith("."))
    assert files == sorted(poses.column("image").to_pylist())
    cam = read_camera(data / "camera.yaml")
    assert (cam.width, cam.height) == (tiny_preset["camera"]["width"], tiny_preset["camera"]["height"])
    gt = pq.read_table(data / "gt" / "cameras.parquet")
    assert gt.column("image").to_pylist() == poses.column("image").to_pylist()
    assert read_provenance(data / "gt" / "cameras.parquet")["stage"] == "render"
    assert (data / "gt" / "scene.json").is_file()


def test_features_parquet(tiny_run, config):
    data = tiny_run / "data" / "room-tiny"
    table = pq.read_table(data / "features.parquet")
    assert table.schema.remove_metadata() == FEATURES_SCHEMA
    names = read_poses(data / "poses.csv").column("image").to_pylist()
    per_image = {n: 0 for n in names}
    for n in table.column("image").to_pylist():
        per_image[n] += 1
    assert set(per_image) == set(names) and min(per_image.values()) > 10
    desc = descriptors(table).astype(float)
    assert np.allclose(np.linalg.norm(desc, axis=1), 512, rtol=0.03)  # Lowe's 8-bit SIFT
    x, y = table.column("x").to_numpy(), table.column("y").to_numpy()
    cam = read_camera(data / "camera.yaml")
    assert (x >= 0).all() and (x < cam.width).all() and (y >= 0).all() and (y < cam.height).all()
    prov = read_provenance(data / "features.parquet")
    assert prov["stage"] == "features"
    assert prov["params"] == config["features"]["sift"]
    some = names[0]
    assert prov["inputs"][f"images/{some}"]["sha256"] == checksum(data / "images" / some)
    assert prov["inputs"]["poses"]["sha256"] == checksum(data / "poses.csv")
    assert "opencv-contrib-python-headless" in prov["versions"]


def test_changed_sift_parameter_reruns_features_only(tiny_run, tmp_path):
    dry = snakemake(tiny_run, "-n", "--config", "dataset=room-tiny")
    assert dry.returncode == 0 and "Nothing to be done" in dry.stdout + dry.stderr
    overlay = tmp_path / "sift.yaml"
    overlay.write_text(yaml.safe_dump({"features": {"sift": {"contrast_threshold": 0.05}}}))
    dry = snakemake(tiny_run, "-n", "--configfile", str(overlay), "--config", "dataset=room-tiny")
    out = dry.stdout + dry.stderr
    assert dry.returncode == 0, out
    assert "features_chunk" in out and "features_gather" in out
    assert "render_dataset" not in out


def test_metrics_and_regions_of_tiny_run(tiny_run):
    """room-tiny has 12 poses, fewer than filter.min_poses: no class survives filtering, so no
    region can be formed — the run must still finish and say so."""
    import json

    config = yaml.safe_load((tiny_run / "config.yaml").read_text())  # the test copy's regions grid

    metrics = json.loads((tiny_run / "reports" / "room-tiny" / "metrics.json").read_text())
    assert metrics["filtering"]["classes_after"] == 0
    r, v = config["regions"], config["regions"]["views"]
    for nodes, grid in (("poses", r), ("views", v)):
        settings = [(e["algorithm"], e["k"], e["eps"]) for e in metrics["decomposition"] if e["nodes"] == nodes]
        assert sorted(settings) == sorted((a, k, e) for a in grid["algorithms"] for k in grid["k"] for e in grid["eps"])
    assert all(e["regions"] == 0 for e in metrics["decomposition"])
    some = f"{r['algorithms'][0]}_k{r['k'][0]}_e{r['eps'][0]}"
    views = f"{v['algorithms'][0]}_k{v['k'][0]}_e{v['eps'][0]}_views"
    for name in (some, views):
        assert pq.read_table(tiny_run / "data" / "room-tiny" / "regions" / f"{name}.parquet").num_rows == 0
        assert metrics["landmarks"][name]["features"] == 0
