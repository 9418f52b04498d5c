"""Localization metrics (issue 13, item 5): recall at position/heading thresholds, errors, failures,
region hits, database size and query time, per method and protocol; on-line savings; the aim.

A query without an estimate is a miss (never replaced by a fallback pose). Errors are measured
against the query's truth: the position, and the base yaw (a rig's first image, or the single
image). Median errors are over the successes.
"""

from __future__ import annotations

import numpy as np

THRESHOLDS = ((0.25, 2.0), (0.5, 5.0), (5.0, 10.0))  # (m, deg)
AIM_THRESHOLD = (0.5, 5.0)
AIM_LANDMARK_FACTOR = 10.0  # the best region database holds this many times fewer landmarks ...
AIM_RECALL_SHARE = 0.95     # ... at this share of the full database's recall


def recall_key(metres: float, degrees: float) -> str:
    return f"recall_{metres:g}m_{degrees:g}deg"


def pose_errors(est_xy: np.ndarray, est_yaw: np.ndarray, true_xy: np.ndarray, true_yaw: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Position error (m) and absolute heading error (deg, in [0, 180]); NaN without estimate."""
    pos = np.hypot(*(np.asarray(est_xy, float) - np.asarray(true_xy, float)).T)
    d = (np.asarray(est_yaw, float) - np.asarray(true_yaw, float) + 180.0) % 360.0 - 180.0
    return pos, np.abs(d)


def _median(values: np.ndarray) -> float | None:
    values = values[np.isfinite(values)]
    return float(np.median(values)) if len(values) else None


def localization_summary(success: np.ndarray, pos_err: np.ndarray | None,
                         yaw_err: np.ndarray | None, seconds: np.ndarray, matches: np.ndarray,
                         region_has_nearest: np.ndarray | None = None) -> dict:
    """Metrics of one method on one protocol's queries (errors None without truth)."""
    success = np.asarray(success, bool)
    n = len(success)
    out: dict = {"queries": n, "successes": int(success.sum()),
                 "failure_rate": float(1 - success.mean()) if n else None,
                 "time_median_s": _median(np.asarray(seconds, float)),
                 "time_p95_s": float(np.percentile(seconds, 95)) if n else None,
                 "matches_median": _median(np.asarray(matches, float))}
    if pos_err is not None:
        for m, d in THRESHOLDS:
            hit = success & (np.nan_to_num(pos_err, nan=np.inf) <= m) & (np.nan_to_num(yaw_err, nan=np.inf) <= d)
            out[recall_key(m, d)] = float(hit.mean()) if n else None
        out["median_position_error_m"] = _median(np.where(success, pos_err, np.nan))
        out["median_heading_error_deg"] = _median(np.where(success, yaw_err, np.nan))
    if region_has_nearest is not None:
        known = np.array([v is not None for v in region_has_nearest])
        hits = np.array([bool(v) for v in region_has_nearest])
        out["region_contains_nearest_pose"] = float(hits.sum() / n) if n and known.any() else None
    return out


def online_savings(kidnapped: dict, online: dict) -> dict:
    """What the on-line mode saves over the kidnapped one (columns of the per-query tables):
    share of descriptors searched and of matches, and the time ratio."""
    def ratio(key: str) -> float | None:
        a, b = float(np.sum(kidnapped[key])), float(np.sum(online[key]))
        return b / a if a > 0 else None
    return {"descriptors_searched_ratio": ratio("descriptors_searched"),
            "matches_ratio": ratio("matches"), "time_ratio": ratio("seconds"),
            "success_kidnapped": float(np.mean(kidnapped["success"])) if len(kidnapped["success"]) else None,
            "success_online": float(np.mean(online["success"])) if len(online["success"]) else None}


def aim(methods: dict, protocol: str = "rig") -> dict | None:
    """The issue's aim on one protocol: the best region database (highest recall at
    AIM_THRESHOLD among those with >= AIM_LANDMARK_FACTOR x fewer landmarks than the full
    database; of all region databases if none is that small) against the full database and its
    same-budget baselines. ``methods``: name -> {"database": {...}, protocol: summary}."""
    key = recall_key(*AIM_THRESHOLD)
    full = methods.get("full")
    regions = {n: m for n, m in methods.items() if n.startswith("regions_") and protocol in m}
    if full is None or protocol not in full or not regions or key not in full[protocol]:
        return None
    n_full = full["database"]["landmarks"]
    small = {n: m for n, m in regions.items() if m["database"]["landmarks"] * AIM_LANDMARK_FACTOR <= n_full}
    pool = small or regions
    best = max(sorted(pool), key=lambda n: pool[n][protocol][key] or 0.0)
    setting = best[len("regions_"):]
    r_best, r_full = pool[best][protocol][key] or 0.0, full[protocol][key] or 0.0
    baselines = {b: methods[f"{b}_{setting}"][protocol][key]
                 for b in ("kcover", "random", "ilp") if f"{b}_{setting}" in methods}
    landmarks = pool[best]["database"]["landmarks"]
    return {"protocol": protocol, "best": best, "recall": r_best, "full_recall": r_full,
            "recall_share_of_full": r_best / r_full if r_full > 0 else None,
            "landmarks": landmarks, "full_landmarks": n_full,
            "landmark_factor": n_full / landmarks if landmarks else None,
            "baselines_recall": baselines,
            "smaller_by_factor": bool(small),
            "met_recall": bool(r_full > 0 and r_best >= AIM_RECALL_SHARE * r_full),
            "beats_baselines": bool(baselines) and all(r_best > (v or 0.0) for v in baselines.values())}


def localization_metrics(tables: dict[str, dict[str, np.ndarray]], databases: dict[str, dict],
                         queries) -> dict:
    """The "localization" metrics fragment of every method: ``tables`` maps a method (the table's
    name, e.g. ``regions_<setting>``) to its columns with ``seconds`` from the timing sidecar,
    ``databases`` to its provenance's database record; ``queries`` is the
    :class:`~.queries.QuerySet` with its truth. Per method and protocol a
    :func:`localization_summary`, the on-line savings per setting and the aim."""
    methods = {}
    for name, col in tables.items():
        entry = {"database": databases[name]}
        protocol = np.asarray(col["protocol"]).astype(str)
        pos = yaw = None
        if queries.has_truth:
            pos, yaw = pose_errors(np.c_[col["x"], col["y"]], col["yaw_deg"], queries.truth_xy,
                                   queries.truth_yaw_deg)
        region = name.startswith(("regions_", "online_"))
        for p in sorted(set(protocol)):
            sel = protocol == p
            entry[p] = localization_summary(col["success"][sel], None if pos is None else pos[sel],
                                            None if yaw is None else yaw[sel], col["seconds"][sel],
                                            col["matches"][sel],
                                            col["region_has_nearest"][sel] if region else None)
        methods[name] = entry
    online = {}
    for name in methods:
        if name.startswith("online_"):
            setting = name[len("online_"):]
            online[setting] = online_savings(tables[f"regions_{setting}"], tables[name])
    return {"methods": methods, "online": online, "truth": queries.has_truth,
            "aim": {p: aim(methods, p) for p in ("rig", "single")}}
