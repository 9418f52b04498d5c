"""A user's own dataset end to end: renamed images, poses.csv without grid indices, camera.yaml
written by hand; the pipeline runs to the report with `--config dataset=mine`."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import yaml

from landmarkdb.artifacts import read_provenance
from landmarkdb.dataset import read_camera, read_poses, unique_poses
from landmarkdb.pose_graph import PositionGraph, grid_adjacency, position_adjacency


def test_own_dataset_without_grid_indices_runs_to_the_report(tiny_run, config, tmp_path):
    root = tmp_path / "repo"
    root.mkdir()
    for name in ("Snakefile", "config.yaml"):
        shutil.copy2(tiny_run / name, root / name)
    shutil.copytree(tiny_run / "workflow", root / "workflow")
    tiny = tiny_run / "data" / "room-tiny"
    src = read_poses(tiny / "poses.csv")
    mine = root / "data" / "mine"
    (mine / "images").mkdir(parents=True)
    rows = ["image,pose,x,y,yaw_deg"]
    renamed = {}
    for k, (name, pose, x, y, yaw) in enumerate(zip(*(src.column(c).to_pylist()
                                                        for c in ("image", "pose", "x", "y", "yaw_deg")))):
        new = f"shot_{(7 * k) % src.num_rows:03d}.png"  # other names, other order of names
        renamed[new] = name
        shutil.copy2(tiny / "images" / name, mine / "images" / new)
        rows.append(f"{new},{100 + pose},{x},{y},{yaw}")
    (mine / "poses.csv").write_text("\n".join(rows) + "\n")
    cam = read_camera(tiny / "camera.yaml")
    (mine / "camera.yaml").write_text(f"model: PINHOLE\nwidth: {cam.width}\nheight: {cam.height}\n"
                                      f"fx: {cam.fx}\nfy: {cam.fy}\ncx: {cam.cx}\ncy: {cam.cy}\n")
    fast = tmp_path / "fast.yaml"  # one decomposition setting, fewer jobs: a quicker run
    fast.write_text(yaml.safe_dump({"regions": {"k": [4], "eps": [1]}, "features": {"chunks": 2},
                                    "classes": {"blocks": 2}}))
    exe = Path(sys.executable).with_name("snakemake")  # with this copy's package (PYTHONPATH)
    run = subprocess.run([str(exe), "--cores", "2", "--configfile", str(fast), "--config", "dataset=mine"],
                         cwd=root, capture_output=True, text=True, timeout=900,
                         env={**os.environ, "PYTHONPATH": str(root / "workflow")})
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]

    # Without grid indices the default pose graph joins the poses by position (pose_graph.graph
    # auto -> rng); on room-tiny's grid positions that is its 4-connected grid.
    assert config["pose_graph"]["graph"] == "auto" and config["pose_graph"]["snap_spacing"] is None
    assert read_poses(mine / "poses.csv").column("grid_i").null_count == len(rows) - 1
    up = unique_poses(src)
    assert (position_adjacency(np.c_[up["x"], up["y"]], PositionGraph("rng"))
            != grid_adjacency(up["grid_i"], up["grid_j"], 4)).nnz == 0
    data = mine
    for name in ("classes.parquet", "visibility_filtered.parquet", "regions/B.2_k4_e1.parquet"):
        assert read_provenance(data / name)["params"]["pose_graph"] == {"kind": "rng"}
    ours = pq.read_table(data / "features.parquet", columns=["image"]).column("image").to_pylist()
    theirs = pq.read_table(tiny / "features.parquet", columns=["image"]).column("image").to_pylist()
    count = lambda names: dict(zip(*np.unique(names, return_counts=True)))  # noqa: E731
    assert {renamed[n]: c for n, c in count(ours).items()} == count(theirs)  # same pixels, same SIFT

    assert not (data / "gt").exists() and not (data / "metrics" / "classes_truth.json").exists()
    metrics = json.loads((root / "reports" / "mine" / "metrics.json").read_text())
    assert "purity" not in metrics["classes"] and "pairwise_precision" not in metrics["classes"]
    assert metrics["classes"]["classes_retained"] > 0
    methods = {k: v for k, v in metrics["poses"].items() if isinstance(v, dict) and "reference" in v}
    assert methods and all(v["reference"] != "truth" for v in methods.values())
    html = (root / "reports" / "mine" / "index.html").read_text()
    assert "no (user dataset)" in html and "dataset without ground truth" in html
