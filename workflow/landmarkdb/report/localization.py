"""The report's localization section (issue 13): the methods table, recall at (0.5 m, 5 deg)
against database size, and a floor map of where the best region database fails."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from ..localize.metrics import AIM_THRESHOLD, THRESHOLDS, recall_key
from . import figures as fg
from . import html as h
from .data import ReportData, parse_setting

Figures = dict[str, bytes]
FAMILIES = {"regions": ("region database (ours)", "C0", "o"), "online": ("region database, on-line", "C9", "."),
            "kcover": ("K-cover", "C1", "s"), "random": ("random", "C2", "^"), "ilp": ("summarization ILP", "C3", "D"),
            "full": ("full database", "k", "*"), "nearest": ("nearest database pose", "0.5", "x")}


def family(name: str) -> str:
    """Method family of a per-query table name (regions_<setting>, full, ...)."""
    return name.split("_", 1)[0]


def _order(name: str) -> tuple:
    fam = family(name)
    setting = name[len(fam) + 1:]
    return (list(FAMILIES).index(fam) if fam in FAMILIES else 99,
            parse_setting(setting) if setting else ("", 0, 0), name)


def methods_rows(methods: dict, protocol: str) -> list[list[object]]:
    """One table row per method on one protocol."""
    rows = []
    for name in sorted(methods, key=_order):
        m, db = methods[name].get(protocol), methods[name]["database"]
        if m is None:
            continue
        rows.append([name] + [h.percent(m.get(recall_key(*t))) for t in THRESHOLDS]
                    + [m.get("median_position_error_m"), m.get("median_heading_error_deg"),
                       h.percent(m.get("failure_rate")), h.percent(m.get("region_contains_nearest_pose")),
                       db["landmarks"], db["descriptors"], db["bytes"] / 1024,
                       1000 * (m.get("time_median_s") or 0), 1000 * (m.get("time_p95_s") or 0)])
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
    header = (["method", *[f"recall ({m:g} m, {d:g}°)" for m, d in THRESHOLDS], "median pos. error (m)",
               "median heading error (°)", "failures", "region holds nearest pose", "landmarks",
               "descriptors", "KiB", "time median (ms)", "time p95 (ms)"])
    parts = [h.paragraph(
        "Every query is localized with no prior (kidnapped robot), except the on-line rows "
        "(online_*: queries along a nearest-neighbour path, the previous query's region tried first). "
        "A query without an estimate is a miss. Region databases: ours, one per decomposition setting; "
        "kcover/random/ilp: the same number of landmarks chosen by the baselines, localized like the "
        "full database; nearest: the best-matching database image's pose.")]
    figs: Figures = dict(empty)
    for protocol in ("rig", "single"):
        rows = methods_rows(methods, protocol)
        if rows:
            parts.append(h.table(header, rows, caption=f"{protocol} queries"))
    if truth:
        figs["localization_recall"] = recall_figure(methods, "rig")
        parts.append(h.figure(figs["localization_recall"], "recall against database size",
                              "Recall of rig queries at (0.5 m, 5°) against database landmarks."))
        goal = (loc.get("aim") or {}).get("rig")
        if goal:
            parts.append(h.paragraph(
                f"Aim: best region database {goal['best']} holds {goal['landmarks']} landmarks "
                f"({h.fmt(goal['landmark_factor'])}× fewer than the full database's {goal['full_landmarks']}) "
                f"at {h.percent(goal['recall_share_of_full'])} of its recall at (0.5 m, 5°) "
                f"({h.percent(goal['recall'])} against {h.percent(goal['full_recall'])}); same-budget "
                "baselines: " + ", ".join(f"{b} {h.percent(v)}" for b, v in goal["baselines_recall"].items())
                + f". Aim met: {'yes' if goal['met_recall'] and goal['smaller_by_factor'] and goal['beats_baselines'] else 'no'}."))
            best = goal["best"]
            if data.queries is not None and best in data.localization:
                from ..dataset import unique_poses
                u = unique_poses(data.poses)
                figs["localization_failures"] = failure_map(data.queries, data.localization[best],
                                                            np.c_[u["x"], u["y"]], best, "rig")
                parts.append(h.figure(figs["localization_failures"], "where the best region database fails",
                                      f"Rig queries of {best}: localized within (0.5 m, 5°), wrong, or "
                                      "without a pose (lines: true to estimated position)."))
    else:
        parts.append(h.note("The query set has no poses.csv: only estimates and timings are reported."))
    missing = [n for n in figs if figs[n] is empty[n]]  # not drawn: still embedded, as a note
    if missing:
        parts.append(h.row(*(h.figure(figs[n], n, "Not available for this run.") for n in missing)))
    online = loc.get("online", {})
    if online:
        rows = [[s, h.percent(o["descriptors_searched_ratio"]), h.percent(o["matches_ratio"]),
                 h.percent(o["time_ratio"]), h.percent(o["success_kidnapped"]), h.percent(o["success_online"])]
                for s, o in sorted(online.items(), key=lambda kv: parse_setting(kv[0]))]
        parts.append(h.table(["setting", "descriptors searched (on-line / kidnapped)", "matches", "time",
                              "success kidnapped", "success on-line"], rows,
                             caption="On-line mode against the kidnapped robot"))
    return h.Section("localization", "Localization", "".join(parts)), figs
