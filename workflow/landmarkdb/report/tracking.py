"""The report's tracking section: a table per method, position and heading error over
the frames of one trajectory (kidnapping marked), and that trajectory on the floor with the true
and estimated paths."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from ..dataset import unique_poses
from . import figures as fg
from . import html as h
from .data import ReportData

Figures = dict[str, bytes]
FIGURES = ("tracking_errors", "tracking_paths")


def _split(name: str) -> tuple[str, str]:
    """(method, trajectory) of a per-frame table name ``<method>_<trajectory>``."""
    method, trajectory = name.rsplit("_", 1)
    return method, trajectory


def methods_rows(methods: dict) -> list[list[object]]:
    rows = []
    for name, m in sorted(methods.items()):
        db = m.get("database") or {}
        rows.append([name, db.get("landmarks", "—"),
                     m["position_error_median_m"], m["position_error_p95_m"],
                     m["heading_error_median_deg"], m["heading_error_p95_deg"],
                     h.percent(m["within_share"]), h.percent(m["within_share_tracked"]),
                     ", ".join("—" if v is None else str(v) for v in m["frames_to_converge"]),
                     ", ".join("—" if v is None else str(v) for v in m["frames_to_recover"]),
                     m["matches_per_frame_median"], 1000 * m["seconds_per_frame_median"],
                     1000 * m["seconds_per_frame_p95"]])
    return rows


def _shown(tables: dict[str, pa.Table], trajectory: str) -> list[str]:
    """The methods drawn in the figures: rig trackers and the floors, on the given trajectory."""
    names = [n for n in sorted(tables) if _split(n)[1] == trajectory]
    return [n for n in names if "-forward-" not in n and not n.startswith("ekf-all")]


def error_figure(tables: dict[str, pa.Table], trajectory: str) -> bytes:
    names = _shown(tables, trajectory)
    if not names:
        return fg.png(fg.message("no tracking"))
    fig = fg.new_figure(8.0, 5.0)
    axes = fig.subplots(2, 1, sharex=True)
    for i, name in enumerate(names):
        t = tables[name]
        frame = np.asarray(t.column("frame"))
        for ax, col in zip(axes, ("position_error_m", "heading_error_deg")):
            ax.plot(frame, np.asarray(t.column(col)), lw=1.0, color=f"C{i % 10}", label=_split(name)[0])
    after = np.asarray(tables[names[0]].column("after_kidnap"))
    for ax, limit, label in zip(axes, (0.2, 6.0), ("position error (m)", "heading error (°)")):
        if after.any():
            ax.axvline(int(np.argmax(after)), color="k", ls="--", lw=1.0)
        ax.axhline(limit, color="0.5", ls=":", lw=1.0)
        ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_title(f"trajectory {trajectory}: errors per frame (dashed: kidnapping; dotted: 0.2 m, 6°)")
    axes[1].set_xlabel("frame")
    axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return fg.png(fig)


def path_figure(tables: dict[str, pa.Table], trajectory: str, grid_xy: np.ndarray) -> bytes:
    names = [n for n in _shown(tables, trajectory) if n.startswith(("mcl", "ekf", "odometry"))]
    if not names:
        return fg.png(fg.message("no tracking"))
    fig, ax = fg.floor_map(8.0, 4.6, grid_xy, size=3, shade="0.85")
    t0 = tables[names[0]]
    tx, ty = np.asarray(t0.column("true_x")), np.asarray(t0.column("true_y"))
    after = np.asarray(t0.column("after_kidnap"))
    for seg in (~after, after):
        ax.plot(tx[seg], ty[seg], color="k", lw=2.0, label="true path" if seg is not after else None)
    for i, name in enumerate(names):
        t = tables[name]
        ax.plot(np.asarray(t.column("x")), np.asarray(t.column("y")), lw=0.8, color=f"C{i % 10}",
                label=_split(name)[0])
    if after.any():
        k = int(np.argmax(after))
        ax.annotate("kidnapped", (tx[k], ty[k]), xytext=(tx[k - 1], ty[k - 1]),
                    arrowprops={"arrowstyle": "->", "color": "C3"}, color="C3", fontsize=8)
    fg.finish_floor_map(ax, f"trajectory {trajectory} on the floor: true and estimated paths")
    return fg.png(fig)


def tracking_section(data: ReportData) -> tuple[h.Section, Figures]:
    trk = data.metrics.get("tracking")
    figs: Figures = {name: fg.png(fg.message("no tracking")) for name in FIGURES}
    if not trk:
        body = h.note("No trajectory (data/<dataset>/trajectories/): nothing was tracked.") + "".join(
            h.figure(png, name, "nothing tracked") for name, png in figs.items())
        return h.Section("tracking", "Tracking a moving robot", body), figs
    p = trk["protocol"]
    parts = [h.paragraph(
        "Every tracker starts with the pose unknown (MCL: particles uniform over the free floor; EKF: "
        "at its first pair-hypothesis fix; dead reckoning is given the true start) and is kidnapped "
        f"before frame {h.fmt(p['kidnap_fraction'])} × frames (moved at least {h.fmt(p['kidnap_min_distance_m'])} m "
        "to another frame of its trajectory, odometry reporting the step it would have made). "
        f"Within: position error ≤ {h.fmt(p['max_error_m'])} m and heading error ≤ {h.fmt(p['max_error_deg'])}°; "
        f"converged / recovered: first frame from which {p['stable_frames']} frames are within "
        "(one number per trajectory, — never). Errors: pooled over the tracked frames (after convergence "
        "and after recovery). Time per frame: tracker plus descriptor matching, without SIFT. Method "
        "names: tracker-cameras-database (rig: the database's heading offsets; forward: the forward "
        "camera alone).")]
    header = ["method", "landmarks", "pos. error median (m)", "p95 (m)", "heading error median (°)", "p95 (°)",
              "within (all frames)", "within (tracked)", "frames to converge", "frames to recover",
              "matches per frame", "time median (ms)", "time p95 (ms)"]
    parts.append(h.table(header, methods_rows(trk["methods"])))
    if data.tracking:
        trajectory = sorted({_split(n)[1] for n in data.tracking})[0]
        u = unique_poses(data.poses)
        figs["tracking_errors"] = error_figure(data.tracking, trajectory)
        figs["tracking_paths"] = path_figure(data.tracking, trajectory, np.c_[u["x"], u["y"]])
        parts.append(h.figure(figs["tracking_errors"], "errors over frames",
                              f"Position and heading error per frame on trajectory {trajectory} (rig trackers)."))
        parts.append(h.figure(figs["tracking_paths"], "paths on the floor",
                              f"True and estimated paths of trajectory {trajectory} over the database poses."))
    return h.Section("tracking", "Tracking a moving robot", "".join(parts)), figs
