"""Summaries of the simulation experiment next to the thesis's Tables 8.2–8.4 (SPEC §5.4).

:func:`summarise` turns the measurement rows (``sim_runs.ROW_SCHEMA``) into the metrics record
written to reports/sim/metrics.json; :func:`tables_markdown` renders it as Markdown tables, each
cell "ours (thesis)". Means are over worlds; seconds are medians per world. Tables 8.2–8.4 use the
thesis's hole rule at ``delta``; the fair comparison puts every algorithm's regions beside its
coverage and largest hole, with bounded holes at each bounded δ (``bounded`` in the record), and our
algorithm against the best of the thesis's six.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pyarrow as pa

from ..thesis import ALGORITHMS as THESIS_ALGORITHMS
from ..thesis import SIM_FEATURES_PER_POSE as THESIS_FEATURES_PER_POSE
from ..thesis import SIM_POSES as THESIS_POSES
from ..thesis import SIM_REGIONS as THESIS_REGIONS

REFERENCE, OURS = "B.2", "SC+LS"


def _mean(values: list) -> float | None:
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def _algorithms(rows: list[dict]) -> dict:
    by_alg: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        by_alg[r["algorithm"]].append(r)
    return {a: {
        "regions_mean": _mean([r["regions"] for r in rs]),
        "poses_per_region_mean": _mean([r["poses_per_region"] for r in rs]),
        "features_used_mean": _mean([r["features_used"] for r in rs]),
        "coverage_mean": _mean([r["coverage"] for r in rs]),
        "largest_hole_mean": _mean([r["largest_hole"] for r in rs]),
        "largest_hole_max": max((r["largest_hole"] for r in rs if r["largest_hole"] is not None),
                                default=None),
        "worlds_hole_over_delta": sum(1 for r in rs if (r["largest_hole"] or 0) > r["delta"]),
        "seconds_median": float(np.median([r["seconds"] for r in rs])),
        "worlds": len(rs),
    } for a, rs in by_alg.items()}


def _versus(algs: dict) -> dict | None:
    """Ours against the reference: ratio of mean regions, coverage difference, seconds ratio."""
    if OURS not in algs or REFERENCE not in algs:
        return None
    ours, ref = algs[OURS], algs[REFERENCE]
    return {
        "regions_ratio": ours["regions_mean"] / ref["regions_mean"] if ref["regions_mean"] else None,
        "coverage_difference": ours["coverage_mean"] - ref["coverage_mean"],
        "seconds_median_ratio": (ours["seconds_median"] / ref["seconds_median"]
                                 if ref["seconds_median"] else None),
    }


def _versus_best(algs: dict) -> dict | None:
    """Ours against the best (fewest mean regions) of the thesis's six algorithms."""
    six = {a: s for a, s in algs.items() if a in THESIS_ALGORITHMS}
    if OURS not in algs or not six:
        return None
    best = min(six, key=lambda a: six[a]["regions_mean"])
    return {"best": best, "regions_ratio": algs[OURS]["regions_mean"] / six[best]["regions_mean"]
            if six[best]["regions_mean"] else None}


def _block(rows: list[dict], d: int) -> dict:
    algs = _algorithms(rows)
    return {"delta": d, "algorithms": algs, f"{OURS}_vs_{REFERENCE}": _versus(algs),
            f"{OURS}_vs_best": _versus_best(algs)}


def summarise(table: pa.Table, k: int, eps: int, delta: int) -> dict:
    """The metrics record (see module docstring) of a decompositions table."""
    rows = table.to_pylist()
    whole = [r for r in rows if r["instance"] == "world"]
    settings: dict[str, dict] = {}
    for sid in sorted({r["setting_id"] for r in whole}):
        mine = [r for r in whole if r["setting_id"] == sid]
        worlds = {r["world"]: r for r in mine}
        entry = {
            "name": mine[0]["setting"],
            "worlds": len(worlds),
            "features_per_pose": _mean([r["features_per_pose"] for r in worlds.values()]),
            "features_per_pose_thesis": THESIS_FEATURES_PER_POSE.get(sid),
            "poses_mean": _mean([r["poses"] for r in worlds.values()]),
            "world_indices": [min(worlds), max(worlds)],
        }
        thesis = [r for r in mine if r["holes"] == "thesis"]
        for d in sorted({r["delta"] for r in thesis}):
            block = _block([r for r in thesis if r["delta"] == d], d)
            algs = block["algorithms"]
            if d == delta:
                for a, s in algs.items():
                    s["regions_thesis"] = THESIS_REGIONS.get(sid, {}).get(a)
                    s["poses_per_region_thesis"] = THESIS_POSES.get(sid, {}).get(a)
                entry.update(block)
            else:
                entry.setdefault("other_deltas", {})[str(d)] = block
        bounded = [r for r in mine if r["holes"] == "bounded"]
        entry["bounded"] = {str(d): _block([r for r in bounded if r["delta"] == d], d)
                            for d in sorted({r["delta"] for r in bounded})}
        settings[str(sid)] = entry
    return {"k": k, "eps": eps, "delta": delta, "settings": settings, "optimum": _optimum(rows)}


def _optimum(rows: list[dict]) -> dict:
    """Ratios regions / optimum on the windows whose optimum was proven (δ = 0)."""
    exact = [r for r in rows if r["instance"] == "window" and r["algorithm"] == "MILP"]
    solved = {(r["setting_id"], r["world"]) for r in exact if r["optimum_status"] == "optimal"}
    ratios: dict[str, list[float]] = defaultdict(list)
    per_setting: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    counts: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r["instance"] != "window" or (r["setting_id"], r["world"]) not in solved:
            continue
        sid = str(r["setting_id"])
        if r["algorithm"] == "MILP":
            counts[sid]["optimum"].append(r["optimum"])
        elif r["optimum"]:
            ratios[r["algorithm"]].append(r["regions"] / r["optimum"])
            per_setting[sid][r["algorithm"]].append(r["regions"] / r["optimum"])
            counts[sid][r["algorithm"]].append(r["regions"])
    statuses: dict[str, int] = defaultdict(int)
    for r in exact:
        statuses[r["optimum_status"]] += 1
    return {
        "windows": len(exact),
        "worlds": len(solved),
        "window_poses_mean": _mean([r["poses"] for r in exact]),
        "status": dict(statuses),
        "milp_seconds_median": float(np.median([r["seconds"] for r in exact])) if exact else None,
        "milp_seconds_max": float(np.max([r["seconds"] for r in exact])) if exact else None,
        "ratio_mean": {a: float(np.mean(v)) for a, v in ratios.items()},
        "ratio_max": {a: float(np.max(v)) for a, v in ratios.items()},
        "ratio_mean_by_setting": {s: {a: float(np.mean(v)) for a, v in d.items()}
                                  for s, d in sorted(per_setting.items())},
        "ratio_max_by_setting": {s: {a: float(np.max(v)) for a, v in d.items()}
                                 for s, d in sorted(per_setting.items())},
        "regions_mean_by_setting": {s: {a: float(np.mean(v)) for a, v in d.items()}
                                    for s, d in sorted(counts.items())},
        "optimum_mean": _mean([r["optimum"] for r in exact if (r["setting_id"], r["world"]) in solved]),
    }


def _cell(value: float | None, thesis: float | None, digits: int = 1) -> str:
    text = "–" if value is None else f"{value:.{digits}f}"
    return text if thesis is None else f"{text} ({thesis:.{digits}f})"


def _table(title: str, metrics: dict, field: str, thesis: dict | None, digits: int = 1) -> list[str]:
    settings = metrics["settings"]
    algs = list(next(iter(settings.values()))["algorithms"]) if settings else []
    lines = [f"### {title}", "", "| Setting | " + " | ".join(algs) + " |",
             "|---|" + "---|" * len(algs)]
    for sid, s in settings.items():
        ref = (thesis or {}).get(int(sid), {})
        cells = [_cell(s["algorithms"][a][field], ref.get(a), digits) for a in algs]
        lines.append(f"| {sid} ({s['name']}, {s['worlds']} worlds) | " + " | ".join(cells) + " |")
    return lines + [""]


def _other_delta_table(metrics: dict, d: str) -> list[str]:
    settings = metrics["settings"]
    first = next(iter(settings.values()))
    algs = list(first["other_deltas"][d]["algorithms"])
    lines = [f"### Regions and coverage at delta = {d}", "",
             "Each cell: mean regions / mean coverage of the k-coverable poses.", "",
             "| Setting | " + " | ".join(algs) + " |", "|---|" + "---|" * len(algs)]
    for sid, s in settings.items():
        block = s["other_deltas"][d]["algorithms"]
        lines.append(f"| {sid} | " + " | ".join(
            f"{block[a]['regions_mean']:.1f} / {block[a]['coverage_mean']:.3f}" for a in algs) + " |")
    return lines + [""]


def _fair(cell: dict) -> str:
    return (f"{cell['regions_mean']:.1f} / {cell['coverage_mean']:.3f} / "
            f"{cell['largest_hole_mean']:.1f} ({cell['largest_hole_max']})")


def _fair_tables(metrics: dict) -> list[str]:
    """Per run (the thesis's rule at delta, bounded holes at each bounded delta): every algorithm's
    regions / coverage / largest hole, and ours against the best of the six."""
    settings = metrics["settings"]
    first = next(iter(settings.values()))
    runs = [("thesis", str(metrics["delta"]), lambda s: s)]
    runs += [("bounded", d, lambda s, d=d: s["bounded"][d]) for d in first.get("bounded", {})]
    out = ["## Fair comparison: regions beside coverage and holes", "",
           "Each cell: mean regions / mean coverage of the k-coverable poses / mean largest hole "
           "(max over worlds), a hole being a connected patch of uncovered k-coverable poses. "
           f"Worlds {first['world_indices'][0]}-{first['world_indices'][1]} of each setting (held "
           "out: no tuning used them). \"thesis\": the thesis's rule (a region must newly cover more "
           "than delta poses), which bounds no hole; \"bounded\": every hole has at most delta "
           f"poses (delta 0: complete cover). {OURS} / best: mean regions of ours over those of the "
           "best of the six.", ""]
    for mode, d, pick in runs:
        algs = list(pick(first)["algorithms"])
        out += [f"### Holes {mode}, delta = {d}", "",
                "| Setting | " + " | ".join(algs) + f" | {OURS} / best of six |",
                "|---|" + "---|" * (len(algs) + 1)]
        for sid, s in settings.items():
            block = pick(s)
            v = block.get(f"{OURS}_vs_best")
            versus = f"{v['regions_ratio']:.3f} ({v['best']})" if v else "–"
            out.append(f"| {sid} ({s['name']}) | "
                       + " | ".join(_fair(block["algorithms"][a]) for a in algs)
                       + f" | {versus} |")
        secs = []
        for sid, s in settings.items():
            algs_s = pick(s)["algorithms"]
            if OURS in algs_s and REFERENCE in algs_s and algs_s[REFERENCE]["seconds_median"]:
                ratio = algs_s[OURS]["seconds_median"] / algs_s[REFERENCE]["seconds_median"]
                secs.append(f"{sid}: {ratio:.2f}")
        if secs:
            out += ["", f"Median CPU seconds {OURS} / {REFERENCE} per setting: " + ", ".join(secs)]
        out.append("")
    return out


def _optimum_by_setting(opt: dict) -> list[str]:
    by = opt.get("regions_mean_by_setting", {})
    if not by:
        return []
    algs = [a for a in next(iter(by.values())) if a != "optimum"]
    out = ["", "Per setting: mean regions on the proven windows (ratio to the optimum: mean, max).",
           "", "| Setting | optimum | " + " | ".join(algs) + " |", "|---|---|" + "---|" * len(algs)]
    for sid, d in by.items():
        cells = [f"{d[a]:.1f} ({opt['ratio_mean_by_setting'][sid][a]:.3f}, "
                 f"{opt['ratio_max_by_setting'][sid][a]:.3f})" for a in algs]
        out.append(f"| {sid} | {d['optimum']:.1f} | " + " | ".join(cells) + " |")
    return out


def tables_markdown(metrics: dict) -> str:
    """Tables 8.2–8.4 side by side with the thesis's numbers, plus coverage, δ = 0, the optimum
    ratios, our algorithm against B.2, and the median seconds per world."""
    k, eps, delta = metrics["k"], metrics["eps"], metrics["delta"]
    settings = metrics["settings"]
    out = ["# Simulation experiment (thesis §8.3, Tables 8.2–8.4)", "",
           f"k = {k}, eps = {eps}, delta = {delta}. Each cell: ours (thesis); means over worlds. "
           f"{OURS} is our algorithm (not in the thesis). Poses per region are counted after "
           "expansion by eps.", ""]
    out += _table("Table 8.2: mean number of regions per decomposition", metrics, "regions_mean",
                  THESIS_REGIONS)
    out += _table("Table 8.3: mean number of poses per region", metrics, "poses_per_region_mean",
                  THESIS_POSES)
    out += ["### Table 8.4: mean number of features visible per pose", "",
            "| Setting | features per pose | poses per world |", "|---|---|---|"]
    for sid, s in settings.items():
        out.append(f"| {sid} ({s['name']}) | {_cell(s['features_per_pose'], s['features_per_pose_thesis'])}"
                   f" | {s['poses_mean']:.0f} |")
    out += ["", *_table("Coverage: fraction of the k-coverable poses eps-covered (not tabulated in "
                        "the thesis)", metrics, "coverage_mean", None, digits=3)]
    out += _table("Features used (union of the landmarks; thesis Fig. 8.3, not tabulated)", metrics,
                  "features_used_mean", None)
    out += _table("Median CPU seconds per world (decompose call only, one thread)", metrics,
                  "seconds_median", None, digits=3)
    for d in sorted(next(iter(settings.values())).get("other_deltas", {}), key=int):
        out += _other_delta_table(metrics, d)
    key = f"{OURS}_vs_{REFERENCE}"
    out += [f"### {OURS} against {REFERENCE}", "",
            "regions ratio = mean regions of ours / mean regions of B.2 (below 0.9 = at least 10 % "
            "fewer); coverage difference in fractions of the k-coverable poses.", "",
            "| Setting | delta | regions ratio | coverage difference | median seconds ratio |",
            "|---|---|---|---|---|"]
    for sid, s in settings.items():
        blocks = [(delta, s.get(key))] + [(int(d), b.get(key)) for d, b in
                                          sorted(s.get("other_deltas", {}).items(), key=lambda x: int(x[0]))]
        for d, v in blocks:
            if v:
                out.append(f"| {sid} | {d} | {v['regions_ratio']:.3f} | {v['coverage_difference']:+.3f} "
                           f"| {v['seconds_median_ratio']:.2f} |")
    opt = metrics["optimum"]
    out += ["", "### Ratio to the exact optimum (MILP) on windows, delta = 0", ""]
    if opt["windows"]:
        out += [f"{opt['windows']} windows (mean {opt['window_poses_mean']:.0f} poses), MILP status "
                f"{opt['status']}; ratios over the {opt['worlds']} windows solved to optimality "
                f"(mean optimum {opt['optimum_mean'] or 0:.1f} regions). MILP seconds: median "
                f"{opt['milp_seconds_median']:.1f}, max {opt['milp_seconds_max']:.1f}.", "",
                "| Algorithm | mean ratio | max ratio |", "|---|---|---|"]
        for a, v in opt["ratio_mean"].items():
            out.append(f"| {a} | {v:.3f} | {opt['ratio_max'][a]:.3f} |")
        out += _optimum_by_setting(opt)
    else:
        out.append("Not computed (simulate.optimum.worlds = 0).")
    out += ["", *_fair_tables(metrics)]
    return "\n".join(out) + "\n"
