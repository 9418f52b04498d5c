"""The report's localization section: the methods tables (the selection with one localizer, and
each database with its own), recall against database size, the paired tests, the on-line cost,
the aims, and a floor map of where the best region database fails."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from ..localize.metrics import AIM_THRESHOLD, THRESHOLDS, recall_key, split_name
from . import figures as fg
from . import html as h
from .data import ReportData, parse_setting

Figures = dict[str, bytes]
FAMILIES = {"regions": ("region database (ours)", "C0", "o"), "online": ("region database, on-line", "C9", "."),
            "flat": ("region landmarks, flat localizer", "C4", "P"),
            "kcover": ("K-cover", "C1", "s"), "kcover-online": ("K-cover, on-line", "C5", "v"),
            "random": ("random", "C2", "^"), "ilp": ("summarization ILP", "C3", "D"),
            "full": ("full database", "k", "*"), "full-online": ("full database, on-line", "0.3", "X"),
            "nearest": ("nearest database pose", "0.5", "x")}
ONE_LOCALIZER = ("full", "flat", "kcover", "ilp", "random", "nearest")  # the selection measured alone
OWN_LOCALIZER = ("full", "regions", "online", "kcover", "kcover-online", "full-online")
HEADER = (["method", *[f"recall ({m:g} m, {d:g}°)" for m, d in THRESHOLDS], "median pos. error (m)",
           "median heading error (°)", "failures", "region holds nearest pose", "landmarks", "KiB",
           "descriptors searched / query", "KiB touched / query", "CPU / query (ms)", "prior used"])


def family(name: str) -> str:
    """Method family of a per-query table name (regions_<setting>, full, ...)."""
    return split_name(name)[0]


def _order(name: str) -> tuple:
    fam, setting = split_name(name)
    return (parse_setting(setting) if setting else ("", 0, 0), setting or "",
            list(FAMILIES).index(fam) if fam in FAMILIES else 99, name)


def scaled_header(scaled: dict | None) -> list[str]:
    """HEADER, plus after the metric recalls the recalls at the thresholds scaled to a capture."""
    if not scaled:
        return HEADER
    sp = scaled["spacing_m"] / scaled["reference_spacing_m"]
    extra = [f"recall ({m:.3g} m = {m0:g} m × {sp:.3g}, {d:g}°)"
             for (m, d), (m0, _) in zip(scaled["thresholds"], THRESHOLDS)]
    n = 1 + len(THRESHOLDS)
    return HEADER[:n] + extra + HEADER[n:]


def methods_rows(methods: dict, protocol: str, families=tuple(FAMILIES), scaled: bool = False
                 ) -> list[list[object]]:
    """One table row per method of ``families`` on one protocol (``scaled``: with the recalls at
    the thresholds scaled to the capture, as :func:`scaled_header` heads them)."""
    rows = []
    for name in sorted(methods, key=_order):
        m, db = methods[name].get(protocol), methods[name]["database"]
        if m is None or family(name) not in families:
            continue
        touched = m.get("bytes_touched_mean")
        rows.append([name] + [h.percent(m.get(recall_key(*t))) for t in THRESHOLDS]
                    + ([h.percent(r) for r in m.get("recall_scaled", [None] * len(THRESHOLDS))] if scaled else [])
                    + [m.get("median_position_error_m"), m.get("median_heading_error_deg"),
                       h.percent(m.get("failure_rate")), h.percent(m.get("region_contains_nearest_pose")),
                       db["landmarks"], db["bytes"] / 1024, m.get("descriptors_searched_mean"),
                       touched / 1024 if touched is not None else None, m.get("cpu_mean_ms"),
                       h.percent(m.get("prior_used_share"))])
    return rows


def recall_figure(methods: dict, protocol: str) -> bytes:
    """Recall at AIM_THRESHOLD against database landmarks (log x), every method."""
    key = recall_key(*AIM_THRESHOLD)
    fig = fg.new_figure(7.0, 4.2)
    ax = fig.add_subplot()
    drawn = False
    for fam, (label, colour, marker) in FAMILIES.items():
        pts = [(methods[n]["database"]["landmarks"], methods[n][protocol][key]) for n in sorted(methods)
               if family(n) == fam and protocol in methods[n] and methods[n][protocol].get(key) is not None
               and methods[n]["database"]["landmarks"] > 0]
        if pts:
            x, y = np.array(pts, float).T
            ax.scatter(x, y, c=colour, marker=marker, label=label, s=40 if fam == "full" else 22)
            drawn = True
    if not drawn:
        return fg.png(fg.message("no localization with ground truth"))
    ax.set_xscale("log")
    ax.set_xlabel("database landmarks (log scale)")
    ax.set_ylabel(f"recall at ({AIM_THRESHOLD[0]:g} m, {AIM_THRESHOLD[1]:g}°)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"{protocol} queries")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return fg.png(fig)


def failure_map(queries: pa.Table, table: pa.Table, grid_xy: np.ndarray, name: str, protocol: str) -> bytes:
    """Where ``name`` localizes the queries of one protocol within AIM_THRESHOLD, where it
    fails or is wrong, on the floor with the database poses."""
    proto = np.asarray(table.column("protocol").to_pylist()) == protocol
    tx, ty = np.asarray(queries.column("x")), np.asarray(queries.column("y"))
    tyaw = np.asarray(queries.column("yaw_deg"))
    ex, ey, eyaw = (np.asarray(table.column(c)) for c in ("x", "y", "yaw_deg"))
    ok = np.asarray(table.column("success"))
    err = np.hypot(ex - tx, ey - ty)
    dyaw = np.abs((eyaw - tyaw + 180) % 360 - 180)
    good = ok & (err <= AIM_THRESHOLD[0]) & (dyaw <= AIM_THRESHOLD[1])
    fig, ax = fg.floor_map(7.0, 4.2, grid_xy, size=4, shade="0.8")
    for sel, colour, label in ((proto & good, "C2", "localized"), (proto & ok & ~good, "C1", "wrong pose"),
                               (proto & ~ok, "C3", "no pose")):
        ax.scatter(tx[sel], ty[sel], s=16, c=colour, label=f"{label} ({int(sel.sum())})")
    wrong = proto & ok & ~good
    for i in np.flatnonzero(wrong):
        ax.plot([tx[i], ex[i]], [ty[i], ey[i]], c="C1", lw=0.5, alpha=0.6)
    fg.finish_floor_map(ax, f"{name}, {protocol} queries")
    return fg.png(fig)


def _paired_rows(paired: dict) -> list[list[object]]:
    key = f"{AIM_THRESHOLD[0]:g}m_{AIM_THRESHOLD[1]:g}deg"
    rows = []
    for setting in sorted(paired, key=lambda s: (parse_setting(s), s)):
        for protocol, tests in sorted(paired[setting].items()):
            for comparison, by_threshold in sorted(tests.items()):
                t = by_threshold.get(key)
                if t:
                    rows.append([setting, protocol, comparison.replace("_vs_", " vs "), t["a_only"], t["b_only"],
                                 t["p_value"]])
    return rows


def _aims_text(aims: dict) -> str:
    """One paragraph per aim with the numbers it was judged on."""
    yes = {True: "met", False: "not met"}
    thr = f"({AIM_THRESHOLD[0]:g} m, {AIM_THRESHOLD[1]:g}°)"
    parts = []
    if "selection" in aims:
        a = aims["selection"]
        tests = "; ".join(f"{p}: {t['a_only']} vs {t['b_only']} discordant, p = {h.fmt(t['p_value'])}"
                          for p, t in a["mcnemar"].items() if t)
        parts.append(f"Selection ({yes[a['met']]}): with one localizer, the landmarks of {a['setting']} against "
                     f"K-cover of the same size at {thr}, exact McNemar test ({tests}).")
    if "region_localizer" in aims:
        a = aims["region_localizer"]
        parts.append(f"Region localizer ({yes[a['met']]}): {a['setting']} holds {a['landmarks']} landmarks "
                     f"({h.fmt(a['landmark_factor'])}× fewer than the full database's {a['full_landmarks']}) and "
                     f"localizes {h.percent(a['recall'])} of the rig queries at {thr}, "
                     f"{h.percent(a['recall_share_of_full'])} of the full database's {h.percent(a['full_recall'])} "
                     f"(K-cover of the same size: {h.percent(a['kcover_recall'])}).")
    if "single_views" in aims:
        a = aims["single_views"]
        parts.append(f"Single images with view-level regions ({yes[a['met']]}): {a['setting']} "
                     f"{h.percent(a['recall'])} against K-cover of the same size {h.percent(a['kcover_recall'])} "
                     f"(best pose-level database {a['pose_level_best']}: {h.percent(a['pose_level_recall'])}).")
    if "online_cost" in aims and aims["online_cost"]["vs_full"]:
        a = aims["online_cost"]
        per = "; ".join(f"{p}: {h.percent(c['descriptors_searched_ratio'])} of its descriptors at "
                        f"{h.percent(c['cpu_ratio'])} of its CPU" for p, c in a["vs_full"].items() if p != "all")
        parts.append(f"On-line cost ({yes[a['met']]}): {a['setting']} on-line against the full database "
                     f"({per}; aim: at most 20 % of each on each protocol).")
    return "".join(h.paragraph(p) for p in parts)


def localization_section(data: ReportData) -> tuple[h.Section, Figures]:
    loc = data.metrics.get("localization")
    empty = {"localization_recall": fg.png(fg.message("no localization")),
             "localization_failures": fg.png(fg.message("no localization"))}
    if not loc:
        body = h.note("No query set (data/<dataset>/queries/): nothing was localized.") + h.row(
            *(h.figure(png, name, "Nothing localized.") for name, png in empty.items()))
        return h.Section("localization", "Localization", body), empty
    methods = loc["methods"]
    truth = loc.get("truth", False)
    parts = [h.paragraph(
        "Every query is localized with no prior (kidnapped robot), except the on-line rows (*-online and "
        "online_*: queries along a nearest-neighbour path, the previous estimate as prior; the region "
        "database searches the neighbourhood of the region holding it, K-cover and the full database the "
        "landmarks seen from database poses within the same radius; all fall back to the whole database). "
        "A query without an estimate is a miss. Every database is accepted by one rule (enough inliers among "
        "all of the query's matches). flat_*: a region setting's landmarks localized like the full database; "
        "kcover/random/ilp: as many landmarks chosen by the baselines; nearest: the best-matching database "
        "image's pose. CPU is one thread's process time per query (matching and pose).")]
    if truth:
        parts.append(_aims_text(loc.get("aims") or {}))
    scaled = loc.get("scaled_thresholds")
    if scaled:
        parts.append(h.paragraph(
            f"A capture without a grid: recall also at the metric thresholds with the distances scaled "
            f"by its median neighbour spacing ({scaled['spacing_m']:.3g} m) over the rendered room's grid "
            f"spacing ({scaled['reference_spacing_m']:g} m), at which the metric ones are read; angles "
            "unchanged."))
    figs: Figures = dict(empty)
    for protocol in ("rig", "single"):
        for families, title in ((ONE_LOCALIZER, "the selection, one localizer"),
                                (OWN_LOCALIZER, "each database with its own localizer")):
            rows = methods_rows(methods, protocol, families, bool(scaled))
            if rows:
                parts.append(h.table(scaled_header(scaled), rows, caption=f"{protocol} queries: {title}"))
    paired = _paired_rows(loc.get("paired", {}))
    if paired:
        parts.append(h.table(["setting", "protocol", "comparison", "only the first right", "only the second right",
                              "McNemar p (exact)"], paired,
                             caption=f"Paired tests on the same queries at ({AIM_THRESHOLD[0]:g} m, "
                                     f"{AIM_THRESHOLD[1]:g}°)"))
    if truth:
        figs["localization_recall"] = recall_figure(methods, "rig")
        parts.append(h.figure(figs["localization_recall"], "recall against database size",
                              f"Recall of rig queries at ({AIM_THRESHOLD[0]:g} m, {AIM_THRESHOLD[1]:g}°) "
                              "against database landmarks."))
        best = ((loc.get("aims") or {}).get("region_localizer") or {}).get("setting")
        name = f"regions_{best}"
        if best and data.queries is not None and name in data.localization:
            from ..dataset import unique_poses
            u = unique_poses(data.poses)
            figs["localization_failures"] = failure_map(data.queries, data.localization[name],
                                                        np.c_[u["x"], u["y"]], name, "rig")
            parts.append(h.figure(figs["localization_failures"], "where the best region database fails",
                                  f"Rig queries of {name}: localized within ({AIM_THRESHOLD[0]:g} m, "
                                  f"{AIM_THRESHOLD[1]:g}°), wrong, or without a pose (lines: true to "
                                  "estimated position)."))
    else:
        parts.append(h.note("The query set has no poses.csv: only estimates and timings are reported."))
    missing = [n for n in figs if figs[n] is empty[n]]  # not drawn: still embedded, as a note
    if missing:
        parts.append(h.row(*(h.figure(figs[n], n, "Not available for this run.") for n in missing)))
    online = loc.get("online", {})
    rows = [[s, key.replace("_", " "), p, h.percent(o["descriptors_searched_ratio"]),
             h.percent(o["bytes_touched_ratio"]), h.percent(o["cpu_ratio"]), h.percent(o["success_kidnapped"]),
             h.percent(o["success_online"])]
            for s, entry in sorted(online.items(), key=lambda kv: (parse_setting(kv[0]), kv[0]))
            for key, by_protocol in entry.items() for p, o in by_protocol.items()]
    if rows:
        parts.append(h.table(["setting", "on-line run against", "queries", "descriptors searched", "bytes touched", "CPU",
                              "success (reference)", "success (on-line)"], rows,
                             caption="On-line cost: totals over all queries, as a share of the reference run"))
    return h.Section("localization", "Localization", "".join(parts)), figs
