"""Localization metrics: errors with heading wrap-around, recall with misses, medians, paired tests,
the aims."""

from __future__ import annotations

import math

import numpy as np
import pytest

from landmarkdb.localize.metrics import (aims, best_setting, localization_summary, mcnemar, online_savings,
                                        pose_errors, recall_key)


def test_heading_error_wraps_around():
    pos, yaw = pose_errors(np.array([[0.0, 0.0], [3.0, 4.0]]), np.array([359.0, 10.0]),
                           np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([1.0, 200.0]))
    assert pos.tolist() == [0.0, 5.0]
    assert yaw == pytest.approx([2.0, 170.0])


def test_a_query_without_estimate_is_a_miss_and_not_in_the_medians():
    success = np.array([True, True, True, False])
    pos = np.array([0.1, 0.4, 3.0, np.nan])
    yaw = np.array([1.0, 4.0, 1.0, np.nan])
    s = localization_summary(success, pos, yaw, np.array([0.01, 0.02, 0.03, 0.5]),
                             np.array([10, 20, 30, 0]))
    assert s[recall_key(0.25, 2.0)] == 0.25
    assert s[recall_key(0.5, 5.0)] == 0.5
    assert s[recall_key(5.0, 10.0)] == 0.75
    assert s["failure_rate"] == 0.25
    assert s["median_position_error_m"] == pytest.approx(0.4)
    assert s["median_heading_error_deg"] == pytest.approx(1.0)
    assert s["time_median_s"] == pytest.approx(0.025)
    assert s["time_p95_s"] == pytest.approx(np.percentile([0.01, 0.02, 0.03, 0.5], 95))


def test_without_truth_only_failures_and_times():
    s = localization_summary(np.array([True, False]), None, None, np.array([0.1, 0.2]), np.array([5, 1]))
    assert s["failure_rate"] == 0.5 and recall_key(0.5, 5.0) not in s


def test_region_hits_count_over_all_queries():
    s = localization_summary(np.array([True, True, False]), None, None, np.zeros(3), np.zeros(3),
                             np.array([True, False, None], dtype=object))
    assert s["region_contains_nearest_pose"] == pytest.approx(1 / 3)


def methods(recalls: dict[str, tuple[int, float]], protocol: str = "rig") -> dict:
    key = recall_key(0.25, 2.0)
    return {n: {"database": {"landmarks": lm}, protocol: {key: r}} for n, (lm, r) in recalls.items()}


def test_best_setting_is_the_best_region_database_ten_times_smaller_than_full():
    m = methods({"full": (1000, 0.9), "regions_A_k4_e0": (200, 0.95), "regions_A_k6_e0": (90, 0.88),
                 "regions_A_k8_e0": (50, 0.7), "regions_A_k4_e0_views": (60, 0.99), "kcover_A_k6_e0": (90, 0.8)})
    assert best_setting(m, views=False) == "A_k6_e0"  # k4 is larger than full / 10; views apart
    assert best_setting(m, views=True) == "A_k4_e0_views"
    assert best_setting(methods({"full": (100, 0.9), "regions_A_k4_e0": (50, 0.9)}), views=False) == "A_k4_e0"


def test_mcnemar_is_the_exact_binomial_test_of_the_discordant_pairs():
    a = np.array([True] * 10 + [False] * 2 + [True] * 20)
    b = np.array([False] * 10 + [True] * 2 + [True] * 20)
    t = mcnemar(a, b)
    assert (t["a_only"], t["b_only"]) == (10, 2)
    assert t["p_value"] == pytest.approx(2 * sum(math.comb(12, i) for i in range(3)) / 2 ** 12)
    assert mcnemar(a, a)["p_value"] == 1.0


def test_aims_are_judged_on_the_best_setting():
    m = methods({"full": (1000, 0.9), "regions_A_k6_e0": (90, 0.88), "kcover_A_k6_e0": (90, 0.89),
                 "flat_A_k6_e0": (90, 0.87), "online_A_k6_e0": (90, 0.88)})
    not_worse = {"a_only": 3, "b_only": 5, "p_value": 0.7}
    paired = {"A_k6_e0": {p: {"flat_vs_kcover": {"0.25m_2deg": not_worse}} for p in ("rig", "single")}}
    online = {"A_k6_e0": {"vs_full": {"rig": {"descriptors_searched_ratio": 0.05, "cpu_ratio": 0.1},
                                      "single": {"descriptors_searched_ratio": 0.05, "cpu_ratio": 0.3}}}}
    a = aims(m, paired, online)
    assert a["selection"]["met"] and a["selection"]["setting"] == "A_k6_e0"
    assert a["region_localizer"]["met"]  # 0.88 >= 0.95 * 0.9 with 11x fewer landmarks
    assert a["region_localizer"]["recall_share_of_full"] == pytest.approx(0.88 / 0.9)
    assert a["online_cost"]["met_by_protocol"] == {"rig": True, "single": False}  # single: CPU only 1/3.3
    assert not a["online_cost"]["met"]
    worse = {"a_only": 0, "b_only": 12, "p_value": 0.0005}
    paired["A_k6_e0"]["single"]["flat_vs_kcover"]["0.25m_2deg"] = worse
    assert not aims(m, paired, online)["selection"]["met"]
    m["regions_A_k6_e0"]["rig"][recall_key(0.25, 2.0)] = 0.8
    assert not aims(m, paired, online)["region_localizer"]["met"]


def test_online_savings_are_ratios_of_totals():
    kid = {"descriptors_searched": np.array([100, 100]), "matches": np.array([10, 10]),
           "seconds": np.array([1.0, 1.0]), "cpu_seconds": np.array([1.0, 3.0]), "success": np.array([True, False])}
    onl = {"descriptors_searched": np.array([20, 100]), "matches": np.array([4, 10]),
           "seconds": np.array([0.5, 1.0]), "cpu_seconds": np.array([0.5, 0.5]), "success": np.array([True, True])}
    s = online_savings(kid, onl)
    assert s["descriptors_searched_ratio"] == pytest.approx(0.6) and s["cpu_ratio"] == pytest.approx(0.25)
    assert s["matches_ratio"] == pytest.approx(0.7) and s["time_ratio"] == pytest.approx(0.75)
    assert s["success_kidnapped"] == 0.5 and s["success_online"] == 1.0 and s["bytes_touched_ratio"] is None


def test_timing_sidecar_round_trip_and_refusals(tmp_path):
    """<table>.seconds.json holds one number per table row; a missing file, a wrong count or a
    non-number is an InputError naming the sidecar."""
    from landmarkdb.artifacts import read_seconds, seconds_path, write_seconds
    from landmarkdb.errors import InputError

    table = tmp_path / "full.parquet"
    write_seconds(table, np.array([0.5, 0.25]), "wall seconds per query")
    assert seconds_path(table) == str(tmp_path / "full.seconds.json")
    assert read_seconds(table, 2) == [0.5, 0.25]
    with pytest.raises(InputError, match="full.seconds.json.*list of 3 numbers"):
        read_seconds(table, 3)
    (tmp_path / "full.seconds.json").write_text('{"seconds": [1, "x"]}')
    with pytest.raises(InputError, match="list of 2 numbers"):
        read_seconds(table, 2)
    with pytest.raises(InputError, match="other.seconds.json: missing"):
        read_seconds(tmp_path / "other.parquet", 1)
