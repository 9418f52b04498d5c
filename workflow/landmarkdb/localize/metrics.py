"""Localization metrics: recall at position/heading thresholds, errors, failures, region hits,
database size and the cost of a query (descriptors searched, bytes touched, CPU), per method and
protocol; paired tests between region databases and K-cover; the on-line mode's cost; the aims.

A query without an estimate is a miss (never replaced by a fallback pose). Errors are measured
against the query's truth: the position, and the base yaw (a rig's first image, or the single
image). Median errors are over the successes. Method names are ``<method>_<setting>`` (or
``full``, ``nearest``): ``regions`` and ``online`` the region localizer, ``flat`` the setting's
landmarks localized like the full database, ``kcover``/``random``/``ilp`` the same-budget
baselines, ``kcover-online``/``full-online`` the flat on-line runs (``localize.runs``).

The aims, at :data:`AIM_THRESHOLD` (on a 25 cm grid the nearest pose is always within 18 cm, so
(0.5 m, 5°) mostly tests the heading):

* ``selection``: with one localizer, the landmark set of the best setting is not significantly
  worse than K-cover of the same size (exact McNemar test, p > 0.05, or more hits), both protocols;
* ``region_localizer``: the best pose-level region database (highest rig recall with its own
  localizer among those with >= :data:`AIM_LANDMARK_FACTOR` x fewer landmarks) reaches
  >= :data:`AIM_RECALL_SHARE` of the full database's rig recall;
* ``single_views``: single images with the best view-level setting's region localizer at least as
  often right as K-cover of the same size (covering views);
* ``online_cost``: the on-line mode of that best database searches <= 1 / :data:`AIM_COST_FACTOR`
  of the full database's descriptors per query, at <= 1 / :data:`AIM_COST_FACTOR` of its CPU, on
  each protocol.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import binomtest

THRESHOLDS = ((0.25, 2.0), (0.5, 5.0), (5.0, 10.0))  # (m, deg); the first leads every table
AIM_THRESHOLD = (0.25, 2.0)
REFERENCE_SPACING_M = 0.25  # the rendered room's grid spacing, at which THRESHOLDS are read: a
# capture without a grid is also scored at THRESHOLDS with the distances scaled by its median
# neighbour spacing over this (in "room spacings"; angles unchanged)
AIM_LANDMARK_FACTOR = 10.0  # the best region database holds this many times fewer landmarks ...
AIM_RECALL_SHARE = 0.95     # ... at this share of the full database's recall
AIM_COST_FACTOR = 5.0       # on-line: at most 1/5 of the full database's descriptors and CPU
AIM_P_VALUE = 0.05          # "not significantly worse": McNemar p above this (or more hits)


def recall_key(metres: float, degrees: float) -> str:
    return f"recall_{metres:g}m_{degrees:g}deg"


def split_name(name: str) -> tuple[str, str | None]:
    """(method, setting) of a per-query table's name: ``kcover_B.2_k6_e1`` -> (kcover, B.2_k6_e1)."""
    method, _, setting = name.partition("_")
    return method, setting or None


def pose_errors(est_xy: np.ndarray, est_yaw: np.ndarray, true_xy: np.ndarray, true_yaw: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Position error (m) and absolute heading error (deg, in [0, 180]); NaN without estimate."""
    pos = np.hypot(*(np.asarray(est_xy, float) - np.asarray(true_xy, float)).T)
    d = (np.asarray(est_yaw, float) - np.asarray(true_yaw, float) + 180.0) % 360.0 - 180.0
    return pos, np.abs(d)


def hits(success: np.ndarray, pos_err: np.ndarray, yaw_err: np.ndarray, metres: float, degrees: float
         ) -> np.ndarray:
    """Per query: localized within (metres, degrees)."""
    return (np.asarray(success, bool) & (np.nan_to_num(pos_err, nan=np.inf) <= metres)
            & (np.nan_to_num(yaw_err, nan=np.inf) <= degrees))


def _median(values: np.ndarray) -> float | None:
    values = values[np.isfinite(values)]
    return float(np.median(values)) if len(values) else None


def _mean(values) -> float | None:
    values = np.asarray(values, float)
    return float(values.mean()) if len(values) else None


def scaled_thresholds(spacing_m: float) -> tuple[tuple[float, float], ...]:
    """THRESHOLDS with the distances scaled to a capture of median neighbour spacing ``spacing_m``
    (see REFERENCE_SPACING_M)."""
    return tuple((m * spacing_m / REFERENCE_SPACING_M, d) for m, d in THRESHOLDS)


def localization_summary(success: np.ndarray, pos_err: np.ndarray | None,
                         yaw_err: np.ndarray | None, seconds: np.ndarray, matches: np.ndarray,
                         region_has_nearest: np.ndarray | None = None, cost: dict | None = None,
                         scaled: tuple | None = None) -> dict:
    """Metrics of one method on one protocol's queries (errors None without truth); ``cost``
    holds per-query ``cpu_seconds``, ``descriptors_searched``, ``bytes_touched`` and, on-line,
    ``prior_used``; ``scaled``: thresholds scaled to the capture, whose recalls go to
    ``recall_scaled`` in their order."""
    success = np.asarray(success, bool)
    n = len(success)
    out: dict = {"queries": n, "successes": int(success.sum()),
                 "failure_rate": float(1 - success.mean()) if n else None,
                 "time_median_s": _median(np.asarray(seconds, float)),
                 "time_p95_s": float(np.percentile(seconds, 95)) if n else None,
                 "matches_median": _median(np.asarray(matches, float))}
    if cost is not None:
        out["cpu_mean_ms"] = None if not n else 1e3 * _mean(cost["cpu_seconds"])
        out["cpu_median_ms"] = None if not n else 1e3 * _median(np.asarray(cost["cpu_seconds"], float))
        out["descriptors_searched_mean"] = _mean(cost["descriptors_searched"])
        out["bytes_touched_mean"] = _mean(cost["bytes_touched"])
        if "prior_used" in cost:
            out["prior_used_share"] = _mean(np.asarray(cost["prior_used"], bool))
    if pos_err is not None:
        for m, d in THRESHOLDS:
            out[recall_key(m, d)] = float(hits(success, pos_err, yaw_err, m, d).mean()) if n else None
        if scaled is not None:
            out["recall_scaled"] = [float(hits(success, pos_err, yaw_err, m, d).mean()) if n else None
                                    for m, d in scaled]
        out["median_position_error_m"] = _median(np.where(success, pos_err, np.nan))
        out["median_heading_error_deg"] = _median(np.where(success, yaw_err, np.nan))
    if region_has_nearest is not None:
        known = np.array([v is not None for v in region_has_nearest])
        got = np.array([bool(v) for v in region_has_nearest])
        out["region_contains_nearest_pose"] = float(got.sum() / n) if n and known.any() else None
    return out


def mcnemar(a: np.ndarray, b: np.ndarray) -> dict:
    """Exact McNemar test of two methods' per-query hits on the same queries: ``a_only`` and
    ``b_only`` discordant counts and the two-sided binomial p-value (1 without discordant pairs)."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    a_only, b_only = int(np.count_nonzero(a & ~b)), int(np.count_nonzero(b & ~a))
    n = a_only + b_only
    p = float(binomtest(a_only, n, 0.5).pvalue) if n else 1.0
    return {"a_only": a_only, "b_only": b_only, "p_value": p}


def online_savings(kidnapped: dict, online: dict) -> dict:
    """What an on-line run costs against a kidnapped one (columns of the per-query tables):
    ratios of the totals of descriptors searched, bytes touched, matches, CPU and wall time."""
    def ratio(key: str) -> float | None:
        if key not in kidnapped or key not in online:
            return None
        a, b = float(np.sum(kidnapped[key])), float(np.sum(online[key]))
        return b / a if a > 0 else None
    return {"descriptors_searched_ratio": ratio("descriptors_searched"),
            "bytes_touched_ratio": ratio("bytes_touched"), "matches_ratio": ratio("matches"),
            "cpu_ratio": ratio("cpu_seconds"), "time_ratio": ratio("seconds"),
            "success_kidnapped": float(np.mean(kidnapped["success"])) if len(kidnapped["success"]) else None,
            "success_online": float(np.mean(online["success"])) if len(online["success"]) else None}


def _recall(methods: dict, name: str, protocol: str) -> float | None:
    return methods.get(name, {}).get(protocol, {}).get(recall_key(*AIM_THRESHOLD))


def best_setting(methods: dict, views: bool, protocol: str = "rig") -> str | None:
    """The setting whose region database (own localizer) has the highest recall on ``protocol``
    at AIM_THRESHOLD, among those >= AIM_LANDMARK_FACTOR x smaller than the full database if any
    (pose-level settings, or view-level ones with ``views``); ties: fewer landmarks, then name."""
    full = methods.get("full")
    pool = {s: m for n, m in methods.items() for meth, s in [split_name(n)]
            if meth == "regions" and s.endswith("_views") == views and protocol in m}
    if not pool:
        return None
    if full is not None:
        small = {s: m for s, m in pool.items()
                 if m["database"]["landmarks"] * AIM_LANDMARK_FACTOR <= full["database"]["landmarks"]}
        pool = small or pool
    return min(sorted(pool), key=lambda s: (-(pool[s][protocol].get(recall_key(*AIM_THRESHOLD)) or 0.0),
                                            pool[s]["database"]["landmarks"]))


def _not_worse(test: dict | None) -> bool:
    return test is not None and (test["p_value"] > AIM_P_VALUE or test["a_only"] >= test["b_only"])


def aims(methods: dict, paired: dict, online: dict) -> dict:
    """The four aims of the module doc, each with the numbers it was judged on."""
    out: dict = {}
    key = f"{AIM_THRESHOLD[0]:g}m_{AIM_THRESHOLD[1]:g}deg"
    full = methods.get("full")
    best = best_setting(methods, views=False)
    if best is not None:
        tests = {p: paired.get(best, {}).get(p, {}).get("flat_vs_kcover", {}).get(key) for p in ("rig", "single")}
        out["selection"] = {"setting": best, "mcnemar": tests,
                            "met": all(_not_worse(t) for t in tests.values())}
        r, f = _recall(methods, f"regions_{best}", "rig"), _recall(methods, "full", "rig")
        lm = methods[f"regions_{best}"]["database"]["landmarks"]
        n_full = full["database"]["landmarks"] if full else None
        out["region_localizer"] = {
            "setting": best, "recall": r, "full_recall": f, "landmarks": lm, "full_landmarks": n_full,
            "recall_share_of_full": r / f if r is not None and f else None,
            "landmark_factor": n_full / lm if n_full and lm else None,
            "kcover_recall": _recall(methods, f"kcover_{best}", "rig"),
            "met": bool(r is not None and f and n_full and lm and r >= AIM_RECALL_SHARE * f
                        and lm * AIM_LANDMARK_FACTOR <= n_full)}
        cost = online.get(best, {}).get("vs_full", {})
        met = {p: bool(c["descriptors_searched_ratio"] is not None and c["cpu_ratio"] is not None
                       and c["descriptors_searched_ratio"] <= 1 / AIM_COST_FACTOR
                       and c["cpu_ratio"] <= 1 / AIM_COST_FACTOR) for p, c in cost.items() if p != "all"}
        out["online_cost"] = {
            "setting": best, "vs_full": cost, "met_by_protocol": met,
            "prior_used_share": {p: methods.get(f"online_{best}", {}).get(p, {}).get("prior_used_share")
                                 for p in ("rig", "single")},
            "met": bool(met) and all(met.values())}
    views = best_setting(methods, views=True, protocol="single")
    if views is not None:
        r, k = _recall(methods, f"regions_{views}", "single"), _recall(methods, f"kcover_{views}", "single")
        out["single_views"] = {
            "setting": views, "recall": r, "kcover_recall": k,
            "pose_level_best": best, "pose_level_recall": _recall(methods, f"regions_{best}", "single") if best else None,
            "mcnemar": paired.get(views, {}).get("single", {}).get("regions_vs_kcover", {}).get(key),
            "met": bool(r is not None and k is not None and r >= k)}
    return out


def _paired_tests(hit: dict[str, dict[str, dict[str, np.ndarray]]], settings: list[str]) -> dict:
    """Per setting, protocol, comparison and threshold the McNemar test (``a`` = the region side)."""
    out: dict = {}
    for s in settings:
        for a, b in (("regions", "kcover"), ("flat", "kcover"), ("online", "kcover-online")):
            ha, hb = hit.get(f"{a}_{s}"), hit.get(f"{b}_{s}")
            if ha is None or hb is None:
                continue
            for p in ha:
                if p in hb:
                    out.setdefault(s, {}).setdefault(p, {})[f"{a}_vs_{b}"] = {
                        t: mcnemar(ha[p][t], hb[p][t]) for t in ha[p]}
    return out


def _protocol_rows(table: dict[str, np.ndarray], protocol: str | None) -> dict[str, np.ndarray]:
    if protocol is None:
        return table
    sel = np.asarray(table["protocol"]).astype(str) == protocol
    return {k: np.asarray(v)[sel] for k, v in table.items()}


def _online_costs(tables: dict[str, dict[str, np.ndarray]], settings: list[str]) -> dict:
    """Per setting and protocol (and ``all`` queries): the on-line region mode against the
    kidnapped one and the full database, and each flat on-line run against the full database."""
    out: dict = {}
    for s in settings:
        entry = {}
        pairs = {"vs_kidnapped": (f"regions_{s}", f"online_{s}"), "vs_full": ("full", f"online_{s}"),
                 "vs_full_online": (f"full-online_{s}", f"online_{s}"),
                 "kcover_online_vs_full": ("full", f"kcover-online_{s}"),
                 "full_online_vs_full": ("full", f"full-online_{s}")}
        for key, (a, b) in pairs.items():
            if a in tables and b in tables:
                protocols = sorted(set(np.asarray(tables[b]["protocol"]).astype(str)))
                entry[key] = {p or "all": online_savings(_protocol_rows(tables[a], p), _protocol_rows(tables[b], p))
                              for p in [None, *protocols]}
        if entry:
            out[s] = entry
    return out


def localization_metrics(tables: dict[str, dict[str, np.ndarray]], databases: dict[str, dict],
                         queries, spacing_m: float | None = None) -> dict:
    """The "localization" metrics fragment of every method: ``tables`` maps a method (the table's
    name, e.g. ``regions_<setting>``) to its columns with ``seconds`` and ``cpu_seconds`` from the
    timing sidecar, ``databases`` to its provenance's database record; ``queries`` is the
    :class:`~.queries.QuerySet` with its truth. Per method and protocol a
    :func:`localization_summary`; per setting the paired tests and the on-line costs; the aims.
    ``spacing_m``: a capture without a grid, also scored at :func:`scaled_thresholds`."""
    methods, hit = {}, {}
    scaled = scaled_thresholds(spacing_m) if spacing_m is not None else None
    for name, col in tables.items():
        entry = {"database": databases[name]}
        protocol = np.asarray(col["protocol"]).astype(str)
        pos = yaw = None
        if queries.has_truth:
            pos, yaw = pose_errors(np.c_[col["x"], col["y"]], col["yaw_deg"], queries.truth_xy,
                                   queries.truth_yaw_deg)
        region = split_name(name)[0] in ("regions", "online")
        for p in sorted(set(protocol)):
            sel = protocol == p
            cost = {c: col[c][sel] for c in ("cpu_seconds", "descriptors_searched", "bytes_touched") if c in col}
            if "prior_used" in col and "online" in split_name(name)[0]:
                cost["prior_used"] = col["prior_used"][sel]
            entry[p] = localization_summary(col["success"][sel], None if pos is None else pos[sel],
                                            None if yaw is None else yaw[sel], col["seconds"][sel],
                                            col["matches"][sel],
                                            col["region_has_nearest"][sel] if region else None,
                                            cost if len(cost) == 3 + ("prior_used" in cost) else None,
                                            scaled)
            if pos is not None:
                hit.setdefault(name, {})[p] = {f"{m:g}m_{d:g}deg": hits(col["success"][sel], pos[sel], yaw[sel], m, d)
                                               for m, d in THRESHOLDS}
        methods[name] = entry
    settings = sorted({s for n in tables for _, s in [split_name(n)] if s})
    paired = _paired_tests(hit, settings)
    online = _online_costs(tables, settings)
    out = {"methods": methods, "paired": paired, "online": online, "truth": queries.has_truth,
           "aim_threshold": list(AIM_THRESHOLD),
           "aims": aims(methods, paired, online) if queries.has_truth else {}}
    if scaled is not None:
        out["scaled_thresholds"] = {"spacing_m": spacing_m, "reference_spacing_m": REFERENCE_SPACING_M,
                                    "thresholds": [list(t) for t in scaled]}
    return out
