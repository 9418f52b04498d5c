"""The HTML report: number formatting, figures, every section on hand-made data, and the page of
the session's tiny workflow run (and in headless Chromium when it is installed)."""

from __future__ import annotations

import base64
from dataclasses import replace
import importlib.util
import re
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import yaml

from conftest import snakemake
from landmarkdb.artifacts import read_json
from landmarkdb.errors import InputError
from landmarkdb.filtering import FilterParams
from landmarkdb.report import ReportData, build_report, sections
from landmarkdb.report import html as h
from landmarkdb.report.data import keypoints_per_image, parse_setting, region_poses, stage_times
from landmarkdb.report.inputs import read_benchmarks
from landmarkdb.report.maps import PoseGrid, decomposition_map
from report_data import CLASSES_METRICS, TRUTH_METRICS, synthetic_data

ROOT = Path(__file__).resolve().parents[1]
PNG = b"\x89PNG\r\n\x1a\n"


def _embedded(page: str) -> list[bytes]:
    return [base64.b64decode(m) for m in re.findall(r'src="data:image/png;base64,([^"]+)"', page)]


def _table_rows(page: str, first_cell: str) -> list[list[str]]:
    """The other cells of every table row whose first cell is ``first_cell``."""
    rows = re.findall(rf"<tr><td>{re.escape(first_cell)}</td>(.*?)</tr>", page)
    return [re.findall(r"<td[^>]*>(.*?)</td>", r) for r in rows]


def _table_row(page: str, first_cell: str) -> list[str]:
    rows = _table_rows(page, first_cell)
    assert len(rows) == 1, f"{len(rows)} table rows start with {first_cell!r}"
    return rows[0]


@pytest.fixture(scope="module")
def full() -> tuple[ReportData, object]:
    data = synthetic_data()
    return data, build_report(data)


def test_fmt_numbers_for_people():
    assert h.fmt(4976) == "4,976"
    assert h.fmt(0.978219) == "0.978"
    assert h.fmt(74.68536) == "74.7"
    assert h.fmt(12345.6) == "12,346"
    assert h.fmt(0.0288541) == "0.0289"
    assert h.fmt(2.5e-5) == "2.50e-05"
    assert h.fmt(None) == h.fmt(float("nan")) == "–"
    assert h.fmt(float("inf")) == "∞"
    assert h.fmt(True) == "yes"
    assert h.percent(0.0125) == "1.25 %"


def test_table_escapes_text_and_right_aligns_numbers():
    out = h.table(["a<b", "n"], [["<script>x</script>", 1234], ["y", None]], caption="c&d")
    assert "<script>" not in out and "&lt;script&gt;x&lt;/script&gt;" in out
    assert '<td class="num">1,234</td>' in out and '<td class="num">–</td>' in out
    assert "<th>a&lt;b</th>" in out and "<caption>c&amp;d</caption>" in out


def test_full_report_shows_every_section_with_its_numbers(full):
    data, report = full
    page = report.html
    for title in ("Dataset", "Feature classes", "Pose fit", "Filtering", "Region decomposition",
                  "Landmark database", "Stage times", "All metrics"):
        assert f"<h2>{title}</h2>" in page and f">{title}</a>" in page  # section and its nav link
    assert _table_row(page, "images") == [h.fmt(data.poses.num_rows)]
    assert _table_row(page, "classes retained") == [h.fmt(CLASSES_METRICS["classes_retained"])]
    assert _table_row(page, "asymmetric match") == ["123", "1,234"]
    purity = "purity: share of classes (≥ 2 poses) whose keypoints are all one scene feature"
    assert _table_row(page, purity) == [h.fmt(TRUTH_METRICS["purity"])]
    ours = _table_row(page, "ours")
    assert ours[0] == f"101 / {h.fmt(data.poses.num_rows)}"
    assert ours[2:6] == ["1.23", "5.68", "0.0456", "12.5"]
    # every COLMAP model scored on its own row, below the method's pooled one
    n = h.fmt(data.poses.num_rows)
    assert _table_row(page, "COLMAP global")[0] == f"103 / {n}"
    assert _table_row(page, "COLMAP global, model 0 (component 0)")[:5] == [
        f"60 / {n}", "57", "0.412", "3.50", "0.0222"]
    assert _table_row(page, "COLMAP global, model 1 (component 1)")[:3] == [f"43 / {n}", "40", "0.456"]
    f = data.metrics["filtering"]
    assert _table_row(page, "classes after filtering") == [h.fmt(f["classes_after"]), "554"]
    assert _table_row(page, "visibility region size after: median (poses)")[1] == "23"
    for e in data.metrics["decomposition"]:
        s = f"{e['algorithm']}_k{e['k']}_e{e['eps']}"
        regions, landmarks = _table_rows(page, s)  # the regions table, then the landmarks table
        assert regions[4] == h.fmt(e["regions"]) and regions[9] == h.fmt(e["coverage"])
        assert regions[11] == h.fmt(e["largest_hole"]) and e["largest_hole"] <= e["delta"]
        assert regions[12] == h.fmt(data.benchmarks[f"regions/{s}.tsv"])
        lm = data.metrics["landmarks"][s]
        assert landmarks[:2] == [h.fmt(lm["regions"]), h.fmt(lm["features"])]
        assert landmarks[5] == h.percent(lm["feature_ratio"])
    assert _table_row(page, "render") == ["render", "1", "1.50", "1.50"]
    assert _table_row(page, "features") == ["chunk", "2", "5.75", "3.50"]


def test_full_report_embeds_every_named_figure(full):
    data, report = full
    expected = {"keypoints", "poses_per_class", "pose_fit", "region_sizes", "visibility_regions",
                "stage_times", "localization_recall", "localization_failures",
                "tracking_errors", "tracking_paths"} | {
        f"decomposition_{s}" for s in data.regions}
    assert set(report.figures) == expected
    embedded = _embedded(report.html)
    assert all(png.startswith(PNG) for png in report.figures.values())
    assert all(png in embedded for png in report.figures.values())
    assert report.html.startswith("<!DOCTYPE html>") and "<script" not in report.html


def test_report_without_ground_truth_says_so():
    data = synthetic_data(truth=False)
    assert not data.has_truth()
    classes, _ = sections.classes_section(data)
    assert "No ground truth for this dataset" in classes.body and "purity:" not in classes.body
    poses, figs = sections.poses_section(data)
    assert "No ground truth: each method is compared with another one" in poses.body
    assert "<tr><td>ground truth</td>" not in poses.body
    assert _table_row(poses.body, "COLMAP incremental")[-1] == "ours"  # its reference is named
    assert figs["pose_fit"].startswith(PNG)


def test_report_without_regions_says_why_and_still_draws_every_figure():
    data = synthetic_data(filter_params=FilterParams(min_poses=1000))
    assert data.metrics["filtering"]["classes_after"] == 0
    assert all(e["regions"] == 0 for e in data.metrics["decomposition"])
    filtering, ffigs = sections.filtering_section(data)
    assert "Filtering removed every class (60 before)" in filtering.body
    regions, rfigs = sections.regions_section(data)
    assert "No region can be formed in any setting: filtering kept none of the 60 classes" in regions.body
    assert "dropped: 60 fewer poses" in regions.body
    assert set(rfigs) == {f"decomposition_{s}" for s in data.regions}
    assert all(png.startswith(PNG) for png in (*ffigs.values(), *rfigs.values()))
    for s in data.regions:
        assert _table_row(regions.body, s)[4] == "0"
    assert not _embedded(regions.body)  # twelve empty maps would say nothing more than the note


def test_setting_whose_candidates_all_fall_under_the_hole_rule_is_explained():
    """Classes survive filtering, but with a huge delta the hole rule rejects every region: the
    setting's note says so and its map (k-coverable poses, all marked uncovered) is shown."""
    data = synthetic_data(settings=((2, 0),), delta=10_000)
    assert data.metrics["filtering"]["classes_after"] > 0 and data.metrics["decomposition"][0]["regions"] == 0
    regions, figs = sections.regions_section(data)
    coverable = _table_row(regions.body, "B.2_k2_e0")[8]
    assert int(coverable.replace(",", "")) > 0
    assert (f"No region: {coverable} poses are k-coverable, but no candidate region covers more than "
            "delta = 10,000 new poses (the hole rule): lower regions.delta") in regions.body
    assert "each setting below says why" in regions.body
    assert _embedded(regions.body) == [figs["decomposition_B.2_k2_e0"]]


def test_report_of_a_stage_less_run_degrades_to_notes():
    poses = synthetic_data(n_classes=4, settings=()).poses
    report = build_report(ReportData(dataset="bare", metrics={}, poses=poses))
    for text in ("features.parquet is not available", "No classes metrics in metrics.json",
                 "No pose metrics in metrics.json", "filter_stats.parquet is not available",
                 "No decomposition settings", "No landmark metrics", "No benchmark files"):
        assert text in report.html
    assert "dataset without ground truth" in report.html


def test_keypoints_per_image_counts_images_without_keypoints():
    poses = pa.table({"image": ["a.png", "b.png", "c.png"]})
    features = pa.table({"image": ["c.png", "a.png", "c.png"]})
    assert keypoints_per_image(poses, features).tolist() == [1, 0, 2]


def test_setting_names_and_region_tables():
    assert parse_setting("B.2_k10_e1") == ("B.2", 10, 1)
    with pytest.raises(ValueError, match="not a region setting"):
        parse_setting("B.2-k4")
    table = pa.table({"region": [1, 0, 1, 0], "pose": [7, 5, 3, 2], "features": [[1], [2], [1], [2]]})
    assert [r.tolist() for r in region_poses(table)] == [[2, 5], [3, 7]]
    assert region_poses(table.slice(0, 0)) == []


def test_stage_times_group_jobs_in_pipeline_order():
    groups = stage_times({"regions/B.2_k4_e0.tsv": 2.0, "features/chunk_1.tsv": 3.0, "render.tsv": 1.0,
                          "features/chunk_0.tsv": 5.0, "regions/B.2_k4_e1.tsv": 4.0,
                          "classes/gather.tsv": 0.5, "landmarks/B.2_k4_e0.tsv": 0.25})
    assert [(g.stage, g.job, g.jobs, g.total_s, g.max_s) for g in groups] == [
        ("render", "render", 1, 1.0, 1.0), ("features", "chunk", 2, 8.0, 5.0),
        ("classes", "gather", 1, 0.5, 0.5), ("regions", "decompose", 2, 6.0, 4.0),
        ("landmarks", "database", 1, 0.25, 0.25)]
    sim = stage_times({"decompose/rect-type1/1.tsv": 2.0, "worlds/rect-type1/0.tsv": 1.0,
                       "decompose/rect-type1/0.tsv": 3.0})  # the simulator's chunk folders
    assert [(g.stage, g.job, g.jobs, g.total_s) for g in sim] == [
        ("worlds", "rect-type1", 1, 1.0), ("decompose", "rect-type1", 2, 5.0)]


def test_benchmark_and_json_readers(tmp_path):
    (tmp_path / "features").mkdir()
    (tmp_path / "features" / "chunk_0.tsv").write_text("s\th:m:s\n2.5\t0:00:02\n3.5\t0:00:03\n")
    (tmp_path / "render.tsv").write_text("s\th:m:s\n1.25\t0:00:01\n")
    assert read_benchmarks(tmp_path) == {"features/chunk_0.tsv": 3.0, "render.tsv": 1.25}  # mean of repeats
    assert read_benchmarks(tmp_path / "missing") == {}
    (tmp_path / "bad.tsv").write_text("seconds\n1\n")
    with pytest.raises(InputError, match="bad.tsv: a benchmark file needs a column 's'"):
        read_benchmarks(tmp_path)
    (tmp_path / "m.json").write_text("[1, 2]")
    with pytest.raises(InputError, match="m.json: must hold a JSON object"):
        read_json(tmp_path / "m.json")


def test_decomposition_map_draws_overlapping_regions_apart():
    """Two overlapping regions on a 6 x 4 grid: one numbered outline each on the overview, one
    panel each below; a k-coverable pose outside both is marked."""
    pose = np.arange(24)
    grid = PoseGrid.from_arrays(pose, pose % 6, pose // 6)
    a, b = pose[(pose % 6) < 4], pose[(pose % 6) >= 2]
    b = b[b != 23]
    coverable = np.ones(24, bool)
    fig = decomposition_map(grid, [a, b], coverable, "two regions")
    overview, *panels = fig.axes
    assert len(panels) == 2
    assert sorted(t.get_text() for t in overview.texts) == ["1", "2"]
    assert len(overview.collections) >= 3  # two outlines (contour sets) and the cross at pose 23
    assert [p.get_title() for p in panels] == ["region 1: 16 poses", "region 2: 15 poses"]
    single = decomposition_map(grid, [pose], coverable, "one region")
    assert len(single.axes) == 1  # no small multiples for a single region


def test_tiny_run_writes_the_report(tiny_run, tmp_path):
    """room-tiny with the default config: filtering removes every class, so the page must say that
    no region can be formed, and every figure file of the rule must exist; Snakemake's own report
    of the run builds with the captions."""
    config = yaml.safe_load((tiny_run / "config.yaml").read_text())  # the test copy's regions grid
    out = tiny_run / "reports" / "room-tiny"
    page = (out / "index.html").read_text()
    assert "No region can be formed in any setting" in page
    assert "rendered preset with ground truth" in page
    figures = sorted((out / "figures").glob("*.png"))
    names = {p.name for p in figures}
    assert {"keypoints.png", "pose_fit.png", "region_sizes.png", "stage_times.png"} <= names
    maps = [p for p in figures if p.name.startswith("decomposition_")]
    r = config["regions"]
    assert len(maps) == len(r["algorithms"]) * len(r["k"]) * len(r["eps"])
    embedded = _embedded(page)
    assert all(p.read_bytes() in embedded for p in figures if p not in maps)
    assert not any(p.read_bytes() in embedded for p in maps)  # empty maps: written, not shown
    smk = snakemake(tiny_run, "--cores", "1", "--config", "dataset=room-tiny", "--report",
                    str(tmp_path / "report.html"))
    assert smk.returncode == 0, smk.stderr[-2000:]
    assert "Region decomposition of one setting" in (tmp_path / "report.html").read_text()


def _screenshot_module():
    path = ROOT / "benchmarks" / "screenshot_report.py"
    spec = importlib.util.spec_from_file_location("screenshot_report", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_page_renders_in_headless_chromium(full, tmp_path):
    shot = _screenshot_module()
    if shot.chromium() is None:
        pytest.skip("chromium is not installed")
    from PIL import Image

    page = tmp_path / "index.html"
    page.write_text(full[1].html)
    image = np.asarray(Image.open(shot.screenshot(page, tmp_path / "page.png", 1400, 3000)).convert("RGB"))
    assert image.shape[1] == 1400 and image.shape[0] == 3000  # the page is longer than the window
    band = image[2:12]  # the header's padding above its title, across the whole width
    assert (np.abs(band.astype(int) - [0x17, 0x32, 0x4D]).sum(axis=2) < 30).all()  # the CSS applied
    ink = (image.min(axis=2) < 128).mean(axis=1)
    assert (ink > 0).mean() > 0.5  # text and figures on most rows, not a blank page


def test_localization_section_shows_methods_aims_tests_and_failure_map():
    import pyarrow as pa

    from landmarkdb.localize.metrics import aims
    from landmarkdb.localize.tables import ESTIMATES_SCHEMA
    from landmarkdb.report.localization import localization_section

    data = synthetic_data()
    key = "recall_0.25m_2deg"
    rig = {"queries": 3, "failure_rate": 1 / 3, key: 1 / 3, "recall_0.5m_5deg": 1 / 3, "recall_5m_10deg": 2 / 3,
           "median_position_error_m": 0.3, "median_heading_error_deg": 1.0, "time_median_s": 0.01,
           "time_p95_s": 0.02, "cpu_mean_ms": 5.0, "descriptors_searched_mean": 40.0, "bytes_touched_mean": 5000.0}
    methods = {n: {"database": {"landmarks": lm, "descriptors": 2 * lm, "bytes": 100 * lm}, "rig": dict(rig)}
               for n, lm in (("full", 1000), ("regions_B.2_k4_e0", 50), ("kcover_B.2_k4_e0", 50),
                             ("flat_B.2_k4_e0", 50))}
    methods["kcover_B.2_k4_e0"]["rig"][key] = 0.0
    test = {"a_only": 1, "b_only": 0, "p_value": 1.0}
    paired = {"B.2_k4_e0": {p: {"flat_vs_kcover": {"0.25m_2deg": test}} for p in ("rig", "single")}}
    loc = {"methods": methods, "truth": True, "online": {}, "paired": paired, "aims": aims(methods, paired, {})}
    queries = pa.table({"x": [1.0, 2.0, 3.0], "y": [1.0, 1.0, 1.0], "yaw_deg": [0.0, 90.0, 180.0],
                        "protocol": ["rig"] * 3})
    est = {c: [] for c in ESTIMATES_SCHEMA.names}
    for q, (x, ok) in enumerate(((1.1, True), (4.0, True), (float("nan"), False))):
        row = dict(query=q, pose=q, protocol="rig", x=x, y=1.0, yaw_deg=[0.0, 90.0, float("nan")][q], success=ok,
                   region=0 if ok else -1, region_has_nearest=ok, matches=10, inliers=5 if ok else 0,
                   candidates=1, descriptors_searched=100, bytes_touched=13200, prior_used=False)
        for c in est:
            est[c].append(row[c])
    data = replace(data, metrics={**data.metrics, "localization": loc}, queries=queries,
                   localization={"regions_B.2_k4_e0": pa.table(est, schema=ESTIMATES_SCHEMA)})
    section, figs = localization_section(data)
    html = section.body
    assert "regions_B.2_k4_e0" in html and "flat_B.2_k4_e0" in html
    assert "Region localizer (met)" in html  # 20x fewer landmarks, the full database's recall
    assert "Selection (met)" in html and "flat vs kcover" in html  # the paired test's row
    assert set(figs) == {"localization_recall", "localization_failures"}
    assert all(p.startswith(PNG) and p in _embedded(html) for p in figs.values())
    methods["regions_B.2_k4_e0"]["rig"][key] = 0.2
    loc["aims"] = aims(methods, paired, {})
    section, _ = localization_section(replace(data, metrics={**data.metrics, "localization": loc}))
    assert "Region localizer (not met)" in section.body
