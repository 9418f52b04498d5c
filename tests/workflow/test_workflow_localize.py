"""End to end: the localize stage on room-tiny with a relaxed filter (so that regions exist).

One Snakemake run of target ``localize`` on a copy of the rendered preset: query set, query SIFT,
3-D points, every localizer of one region setting, the full database and the nearest pose, and
the metrics fragment.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from conftest import copy_workflow, snakemake
from landmarkdb.artifacts import read_provenance, read_seconds
from landmarkdb.localize.points import POINTS_SCHEMA
from landmarkdb.localize.queries import read_queries
from landmarkdb.localize.tables import ESTIMATES_SCHEMA

SETTING, VIEWS = "B.2_k4_e0", "B.2_k4_e0_views"
OVERLAY = {
    "features": {"chunks": 1},
    "classes": {"blocks": 1},
    "filter": {"min_poses": 1, "block": 1, "trim_min_neighbours": 0},
    "regions": {"algorithms": ["B.2"], "k": [4], "eps": [0],
                "views": {"algorithms": ["B.2"], "k": [4], "eps": [0]}},
    "localize": {"queries": {"counts": {"room-tiny": {"poses": 4, "single": 3}}}, "settings": [SETTING, VIEWS]},
}
SETTING_METHODS = ("regions", "online", "flat", "kcover", "random", "ilp", "kcover-online", "full-online")
METHODS = ["full", "nearest"] + [f"{m}_{s}" for s in (SETTING, VIEWS) for m in SETTING_METHODS]


@pytest.fixture(scope="module")
def run(tmp_path_factory, tiny_dataset):
    root = copy_workflow(tmp_path_factory.mktemp("localize") / "repo")
    shutil.copytree(tiny_dataset, root / "data" / "room-tiny", symlinks=True)
    (root / "overlay.yaml").write_text(yaml.safe_dump(OVERLAY))
    proc = snakemake(root, "--cores", "2", "localize", "--configfile", "overlay.yaml",
                     "--config", "dataset=room-tiny")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return root / "data" / "room-tiny"


@pytest.mark.slow
def test_query_set_is_rendered_in_the_dataset_format(run):
    q = read_queries(run / "queries")
    assert q.protocol == ["rig"] * 4 + ["single"] * 3 and q.has_truth
    files = sorted(p.name for p in (run / "queries" / "images").iterdir() if not p.name.startswith("."))
    assert files == sorted(q.images) and len(files) == 4 * 4 + 3
    gt = pq.read_table(run / "queries" / "gt" / "cameras.parquet")
    assert sorted(gt.column("image").to_pylist()) == files
    features = pq.read_table(run / "queries" / "features.parquet")
    assert set(features.column("image").to_pylist()) == set(files)


@pytest.mark.slow
def test_points_follow_the_contract(run):
    table = pq.read_table(run / "points.parquet")
    assert table.schema.remove_metadata() == POINTS_SCHEMA
    assert table.num_rows > 20
    assert (np.asarray(table.column("members_used")) >= 2).all()
    assert np.median(np.asarray(table.column("reprojection_error_px"))) < 3.0
    truth = json.loads((run / "metrics" / "points_truth.json").read_text())["points_truth"]
    assert set(truth) == {"classes", "points"} and truth["points"]["purity"] is not None


@pytest.mark.slow
def test_every_method_localizes_every_query(run):
    n = len(read_queries(run / "queries").pose)
    for method in METHODS:
        path = run / "localization" / f"{method}.parquet"
        table = pq.read_table(path)
        assert table.schema.remove_metadata() == ESTIMATES_SCHEMA, method
        assert table.num_rows == n
        ok = np.asarray(table.column("success"))
        x = np.asarray(table.column("x"))
        assert np.isnan(x[~ok]).all() and np.isfinite(x[ok]).all()  # a failure has no pose
        db = read_provenance(path)["database"]
        assert db["landmarks"] > 0 and db["bytes"] > 0, method  # the relaxed filter keeps regions
        searched = np.asarray(table.column("descriptors_searched"))
        assert (searched > 0).all() and (np.asarray(table.column("bytes_touched")) > 0).all()
        seconds = read_seconds(path, n)  # the timings live beside the table, not in it
        assert all(s > 0 for s in seconds) and all(s > 0 for s in read_seconds(path, n, "cpu_seconds"))
    for s in (SETTING, VIEWS):
        sizes = {m: read_provenance(run / "localization" / f"{m}_{s}.parquet")["database"]["landmarks"]
                 for m in ("regions", "flat", "kcover", "random", "ilp", "kcover-online")}
        assert len(set(sizes.values())) == 1, sizes  # every baseline has the region database's size
    full = pq.read_table(run / "localization" / "full.parquet")
    assert (np.asarray(full.column("descriptors_searched")) == read_provenance(
        run / "localization" / "full.parquet")["database"]["descriptors"]).all()
    nearest = pq.read_table(run / "localization" / "nearest.parquet")
    assert np.asarray(nearest.column("success")).all()


@pytest.mark.slow
def test_metrics_fragment(run):
    loc = json.loads((run / "metrics" / "localization.json").read_text())["localization"]
    assert set(loc["methods"]) == set(METHODS)
    full = loc["methods"]["full"]["rig"]
    assert full["queries"] == 4 and full["recall_0.25m_2deg"] <= full["recall_0.5m_5deg"] <= full["recall_5m_10deg"]
    assert full["recall_0.25m_2deg"] >= 0.5  # rendered rig queries in a 12-pose room: most are found
    assert loc["aims"]["region_localizer"]["setting"] == SETTING
    assert loc["aims"]["single_views"]["setting"] == VIEWS
    for s in (SETTING, VIEWS):
        assert set(loc["paired"][s]["rig"]) == {"regions_vs_kcover", "flat_vs_kcover", "online_vs_kcover-online"}
        assert loc["online"][s]["vs_full"]["all"]["descriptors_searched_ratio"] < 1  # the region search is smaller
