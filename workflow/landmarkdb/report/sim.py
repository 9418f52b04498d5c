"""The simulator's report page (reports/sim/index.html): Tables 8.2-8.4 of the thesis next to ours.

Built from reports/sim/metrics.json (:func:`landmarkdb.simulator.summary.summarise`), the example world
drawing reports/sim/world.png and the simulator jobs' benchmark seconds.
"""

from __future__ import annotations

import json
from collections.abc import Mapping

import numpy as np

from . import figures as fg
from . import html as h
from .page import Report
from .sections import times_block


def _settings(metrics: dict) -> list[tuple[str, dict]]:
    return sorted(metrics.get("settings", {}).items(), key=lambda kv: int(kv[0]))


def _algorithms(metrics: dict) -> list[str]:
    """Algorithms in the order of the first setting's table."""
    first = next(iter(metrics.get("settings", {}).values()), {})
    return list(first.get("algorithms", {}))


def _fixed(value: float | None, decimals: int) -> str:
    return "–" if value is None else f"{value:.{decimals}f}"


def _matrix(metrics: dict, field: str, thesis_field: str | None = None, block: str | None = None,
            decimals: int = 1) -> str:
    """Settings x algorithms table of one field with ``decimals`` decimals; with ``thesis_field``
    each cell is 'ours (thesis)'; ``block`` picks another delta's results (``other_deltas``), or
    with the prefix "bounded:" a bounded-holes run (``bounded``)."""
    algs = _algorithms(metrics)
    rows = []
    for sid, s in _settings(metrics):
        if block and block.startswith("bounded:"):
            source = s.get("bounded", {}).get(block.removeprefix("bounded:"), {})
        else:
            source = s.get("other_deltas", {}).get(block, {}) if block else s
        cells = []
        for a in algs:
            e = source.get("algorithms", {}).get(a, {})
            text = _fixed(e.get(field), decimals)
            thesis = e.get(thesis_field) if thesis_field else None
            cells.append(text if thesis is None else f"{text} ({_fixed(thesis, decimals)})")
        rows.append([f"{sid} ({s.get('name', '')}, {s.get('worlds')} worlds)", *cells])
    return h.table(["setting", *algs], rows, right=range(1, len(algs) + 1))


def comparison_figure(metrics: dict, field: str, thesis_field: str, ylabel: str) -> bytes:
    """One panel per setting: our mean per algorithm (bars) and the thesis's (grey bars beside)."""
    settings, algs = _settings(metrics), _algorithms(metrics)
    if not settings or not algs:
        return fg.png(fg.message("no simulation results"))
    fig = fg.new_figure(3.0 * len(settings), 3.1)
    axes = fig.subplots(1, len(settings), squeeze=False)[0]
    x = np.arange(len(algs))
    for ax, (sid, s) in zip(axes, settings):
        a = s.get("algorithms", {})
        ours = [a.get(n, {}).get(field) for n in algs]
        thesis = [a.get(n, {}).get(thesis_field) for n in algs]
        ax.bar(x - 0.2, [np.nan if v is None else v for v in ours], 0.4, color="C0", label="ours")
        ax.bar(x + 0.2, [np.nan if v is None else v for v in thesis], 0.4, color="0.7", label="thesis")
        ax.set_xticks(x, algs, fontsize=8, rotation=45)
        ax.set_title(f"setting {sid} ({s.get('name', '')})", fontsize=9)
    axes[0].set_ylabel(ylabel)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside upper center", ncols=2, frameon=False,
               fontsize=8)
    return fg.png(fig)


def build_sim_report(metrics: dict, world_png: bytes | None, benchmarks: Mapping[str, float]) -> Report:
    """The simulator's page and its figures (names: regions, poses_per_region, stage_times)."""
    settings = _settings(metrics)
    k, eps, delta = metrics.get("k"), metrics.get("eps"), metrics.get("delta")
    figures: dict[str, bytes] = {}
    parts: list[h.Section] = []

    intro = [h.paragraph(f"Random worlds of thesis §8.1–8.2 (four settings), every decomposition "
                         f"algorithm on each, with k = {h.fmt(k)}, eps = {h.fmt(eps)} and "
                         f"delta = {h.fmt(delta)}. Means over worlds; cells read “ours (thesis)”. "
                         "Poses per region are counted after expansion by eps.")]
    if settings:
        rows = [[f"{sid} ({s.get('name', '')})", s.get("worlds"), s.get("poses_mean"),
                 s.get("features_per_pose"), s.get("features_per_pose_thesis")] for sid, s in settings]
        intro.append(h.table(["setting", "worlds", "poses per world (mean)", "features visible per pose",
                              "thesis (Table 8.4)"], rows, caption="Worlds (Table 8.4)"))
    else:
        intro.append(h.note("No settings in reports/sim/metrics.json."))
    if world_png:
        figures["world"] = world_png
        intro.append(h.figure(world_png, "a simulated world with its decomposition",
                              "One simulated world (like thesis Fig. 8.1): perimeter green, obstacles blue, "
                              "features red, the regions of one decomposition in colour."))
    else:
        intro.append(h.note("reports/sim/world.png is not available."))
    parts.append(h.Section("worlds", "Worlds", "".join(intro)))

    figures["regions"] = comparison_figure(metrics, "regions_mean", "regions_thesis", "mean regions")
    figures["poses_per_region"] = comparison_figure(metrics, "poses_per_region_mean",
                                                    "poses_per_region_thesis", "mean poses per region")
    parts.append(h.Section("regions", "Regions (Table 8.2)",
                           _matrix(metrics, "regions_mean", "regions_thesis")
                           + h.figure(figures["regions"], "mean regions per algorithm",
                                      "Mean number of regions per decomposition: ours and the thesis's.")))
    parts.append(h.Section("poses", "Poses per region (Table 8.3)",
                           _matrix(metrics, "poses_per_region_mean", "poses_per_region_thesis")
                           + h.figure(figures["poses_per_region"], "mean poses per region",
                                      "Mean number of poses per region: ours and the thesis's.")))
    more = (h.heading("Coverage of the k-coverable poses (not tabulated in the thesis)")
            + _matrix(metrics, "coverage_mean", decimals=3)
            + h.heading("Features used: the union of the landmarks (thesis Fig. 8.3, not tabulated)")
            + _matrix(metrics, "features_used_mean")
            + h.heading("Median seconds per world (the decompose call, one thread)")
            + _matrix(metrics, "seconds_median", decimals=3))
    deltas = sorted({d for _, s in settings for d in s.get("other_deltas", {})}, key=int)
    for d in deltas:
        more += h.heading(f"Mean regions at delta = {d}") + _matrix(metrics, "regions_mean", block=d)
        more += h.heading(f"Coverage at delta = {d}") + _matrix(metrics, "coverage_mean", block=d, decimals=3)
    for d in sorted({d for _, s in settings for d in s.get("bounded", {})}, key=int):
        block = f"bounded:{d}"
        more += (h.heading(f"Holes bounded by delta = {d}: mean regions, coverage, mean largest hole")
                 + _matrix(metrics, "regions_mean", block=block)
                 + _matrix(metrics, "coverage_mean", block=block, decimals=3)
                 + _matrix(metrics, "largest_hole_mean", block=block))
    parts.append(h.Section("more", "Coverage, features, seconds", more))

    versus = []
    for sid, s in settings:
        others = s.get("other_deltas", {})
        blocks = [(delta, s)] + [(int(d), others[d]) for d in sorted(others, key=int)]
        for d, b in blocks:
            for key, v in b.items():
                if key.endswith("_vs_B.2") and isinstance(v, dict):
                    versus.append([sid, key.removesuffix("_vs_B.2"), d, v.get("regions_ratio"),
                                   v.get("coverage_difference"), v.get("seconds_median_ratio")])
    opt = metrics.get("optimum", {})
    body = ""
    if versus:
        body += h.table(["setting", "algorithm", "delta", "regions / B.2's", "coverage − B.2's",
                         "median seconds / B.2's"], versus, caption="Against B.2, the thesis's best")
    if opt.get("windows"):
        rows = [[a, v, opt.get("ratio_max", {}).get(a)] for a, v in opt.get("ratio_mean", {}).items()]
        body += (h.paragraph(f"Exact optimum (MILP) on {h.fmt(opt['windows'])} windows of mean "
                             f"{h.fmt(opt.get('window_poses_mean'))} poses (status {opt.get('status')}), "
                             f"delta = 0; MILP seconds median {h.fmt(opt.get('milp_seconds_median'))}, "
                             f"max {h.fmt(opt.get('milp_seconds_max'))}.")
                 + h.table(["algorithm", "regions / optimum: mean", "max"], rows,
                           caption="Ratio to the exact optimum"))
    else:
        body += h.note("The exact optimum was not computed (simulate.optimum.worlds = 0).", info=True)
    parts.append(h.Section("optimum", "Against B.2 and the optimum", body))

    times, figs = times_block(benchmarks)
    figures.update(figs)
    parts.append(h.Section("times", "Stage times", times))
    parts.append(h.Section("metrics", "All metrics",
                           h.details("metrics.json", json.dumps(metrics, indent=1, sort_keys=True))))
    subtitle = f"{len(settings)} settings, {sum(s.get('worlds') or 0 for _, s in settings)} worlds"
    return Report(h.page("landmarkdb report: simulator (thesis ch. 8)", subtitle, parts), figures)
