"""The simulator's report page on a hand-made reports/sim/metrics.json."""

from __future__ import annotations

import re

from landmarkdb.report.figures import message, png
from landmarkdb.report.sim import build_sim_report


def _algorithms(regions: list[float], thesis: bool) -> dict:
    out = {}
    for name, r in zip(("B.2", "SC+LS"), regions):
        out[name] = {"regions_mean": r, "poses_per_region_mean": 1000 / r, "coverage_mean": 0.9321,
                     "features_used_mean": 4 * r, "seconds_median": 0.0123, "worlds": 3}
        if thesis and name == "B.2":
            out[name] |= {"regions_thesis": 112.63, "poses_per_region_thesis": 80.99}
    return out


def _metrics(optimum: bool = True) -> dict:
    return {
        "k": 4, "eps": 1, "delta": 9,
        "settings": {
            "2": {"name": "rect-type2", "worlds": 3, "features_per_pose": 93.1,
                  "features_per_pose_thesis": 95, "poses_mean": 6100.0,
                  "algorithms": _algorithms([44.0, 46.0], True),
                  "SC+LS_vs_B.2": {"regions_ratio": 1.045, "coverage_difference": 0.008,
                                   "seconds_median_ratio": 2.22},
                  "other_deltas": {"0": {"delta": 0, "algorithms": _algorithms([86.0, 69.0], False),
                                         "SC+LS_vs_B.2": {"regions_ratio": 0.802, "coverage_difference": 0.0,
                                                          "seconds_median_ratio": 2.86}}}},
            "1": {"name": "rect-type1", "worlds": 3, "features_per_pose": 31.9,
                  "features_per_pose_thesis": 30, "poses_mean": 4760.0,
                  "algorithms": _algorithms([93.0, 105.0], True)},
        },
        "optimum": ({"windows": 4, "worlds": 4, "window_poses_mean": 124.75, "status": {"optimal": 4},
                     "milp_seconds_median": 0.07, "milp_seconds_max": 0.19,
                     "ratio_mean": {"B.2": 1.1125, "SC+LS": 1.0}, "ratio_max": {"B.2": 1.25, "SC+LS": 1.0}}
                    if optimum else {"windows": 0}),
    }


def _row(page: str, first: str) -> list[str]:
    rows = re.findall(rf"<tr><td>{re.escape(first)}</td>(.*?)</tr>", page)
    assert rows, first
    return re.findall(r"<td[^>]*>(.*?)</td>", rows[0])


def test_sim_report_puts_ours_beside_the_thesis():
    world = png(message("a world"))
    report = build_sim_report(_metrics(), world, {"decompose/rect-type1/0.tsv": 2.5})
    page = report.html
    assert set(report.figures) == {"world", "regions", "poses_per_region", "stage_times"}
    assert world in report.figures.values() and page.count("data:image/png;base64,") == 4
    assert _row(page, "1 (rect-type1)") == ["3", "4,760", "31.9", "30"]  # Table 8.4, settings in order
    assert page.index("1 (rect-type1") < page.index("2 (rect-type2")
    assert _row(page, "1 (rect-type1, 3 worlds)")[:2] == ["93.0 (112.6)", "105.0"]  # Table 8.2
    assert "Mean regions at delta = 0" in page and "86.0" in page and "0.932" in page
    assert ["SC+LS", "0", "0.802", "0", "2.86"] in [re.findall(r"<td[^>]*>(.*?)</td>", r)[1:]
                                                   for r in re.findall(r"<tr>(.*?)</tr>", page)]
    assert _row(page, "B.2")[:2] == ["1.11", "1.25"]  # ratio to the optimum
    assert _row(page, "decompose") == ["rect-type1", "1", "2.50", "2.50"]


def test_sim_report_without_optimum_world_or_benchmarks():
    page = build_sim_report(_metrics(optimum=False), None, {}).html
    assert "The exact optimum was not computed" in page
    assert "reports/sim/world.png is not available" in page
    assert "No benchmark files" in page
