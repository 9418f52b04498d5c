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


CAMERA_SETS = ("rig", "forward")
BASELINE_PREFIXES = ("kcover_", "ilp_", "random_")  # same-size baseline databases (tracking.databases)


def parse_method(method: str) -> tuple[str, str, str]:
    """(tracker, camera set, database) of a method name ``<tracker>-<rig|forward>-<database>``;
    ("odometry", "", "") for dead reckoning."""
    for c in CAMERA_SETS:
        tracker, sep, database = method.partition(f"-{c}-")
        if sep:
            return tracker, c, database
    return method, "", ""


def methods_rows(methods: dict) -> list[list[object]]:
    def key(name):
        tracker, camera, database = parse_method(name)
        return tracker, camera, database

    rows = []
    for name in sorted(methods, key=key):
        m = methods[name]
        db = m.get("database") or {}
        tracker, camera, database = parse_method(name)
        searched = m.get("descriptors_searched_per_frame_mean")
        rows.append([tracker, camera or "—", database or "—", db.get("landmarks", "—"),
                     m["position_error_median_m"], m["position_error_p95_m"],
                     m["heading_error_median_deg"], m["heading_error_p95_deg"],
                     h.percent(m["within_share"]), h.percent(m["within_share_tracked"]),
                     ", ".join("—" if v is None else str(v) for v in m["frames_to_converge"]),
                     ", ".join("—" if v is None else str(v) for v in m["frames_to_recover"]),
                     m["matches_per_frame_median"], "—" if searched is None else round(searched),
                     1000 * m["seconds_per_frame_median"], 1000 * m.get("seconds_per_frame_mean", np.nan)])
    return rows


def _families(tables: dict[str, pa.Table], trajectory: str) -> dict[str, list[str]]:
    """The tables of one trajectory by tracker family, families in a fixed order. Dead reckoning
    is left out (it drifts off and would set the axes), and so are the same-size baselines (their
    rows are in the table; drawn too, they hide the region and full databases' lines)."""
    out: dict[str, list[str]] = {}
    for n in sorted(tables):
        method, traj = _split(n)
        tracker, _, database = parse_method(method)
        if traj == trajectory and tracker != "odometry" and not database.startswith(BASELINE_PREFIXES):
            out.setdefault(tracker, []).append(n)
    order = ["mcl", "mcl-switch", "ekf-active", "ekf-all", "single"]
    return {f: out[f] for f in sorted(out, key=lambda f: (order.index(f) if f in order else len(order), f))}


def _style(name: str, databases: list[str]) -> dict:
    """One colour per database, solid for the rig, dashed for the forward camera."""
    _, camera, database = parse_method(_split(name)[0])
    return {"color": f"C{databases.index(database) % 10}", "ls": "-" if camera == "rig" else "--"}


def _databases(tables: dict[str, pa.Table]) -> list[str]:
    return sorted({parse_method(_split(n)[0])[2] for n in tables})


def error_figure(tables: dict[str, pa.Table], trajectory: str) -> bytes:
    """Position error per frame, one panel per tracker family (colour: database; solid: rig,
    dashed: forward camera)."""
    families = _families(tables, trajectory)
    if not families:
        return fg.png(fg.message("no tracking"))
    databases = _databases(tables)
    fig = fg.new_figure(9.0, 1.7 * len(families) + 0.6)
    axes = np.atleast_1d(fig.subplots(len(families), 1, sharex=True, sharey=True))
    for ax, (family, names) in zip(axes, families.items()):
        for name in names:
            t = tables[name]
            _, camera, database = parse_method(_split(name)[0])
            ax.plot(np.asarray(t.column("frame")), np.asarray(t.column("position_error_m")), lw=0.9,
                    label=f"{camera} {database}", **_style(name, databases))
        after = np.asarray(tables[names[0]].column("after_kidnap"))
        if after.any():
            ax.axvline(int(np.argmax(after)), color="k", ls="--", lw=1.0)
        ax.axhline(0.2, color="0.5", ls=":", lw=1.0)
        ax.set_yscale("log")
        ax.set_ylim(0.005, 10.0)
        ax.set_ylabel(f"{family}\nposition error (m)", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    axes[0].set_title(f"trajectory {trajectory}: position error per frame by tracker (dashed vertical: "
                      "kidnapping; dotted: 0.2 m)", fontsize=9)
    axes[-1].set_xlabel("frame")
    return fg.png(fig)


def path_figure(tables: dict[str, pa.Table], trajectory: str, grid_xy: np.ndarray) -> bytes:
    """True and estimated paths, one floor map per tracker family (estimates of every database
    and camera set: colour database, solid rig, dashed forward)."""
    families = _families(tables, trajectory)
    if not families:
        return fg.png(fg.message("no tracking"))
    databases = _databases(tables)
    cols = 2
    rows = (len(families) + cols - 1) // cols
    fig = fg.new_figure(10.0, 3.2 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, sharey=True)).ravel()
    first = tables[next(iter(families.values()))[0]]
    tx, ty = np.asarray(first.column("true_x")), np.asarray(first.column("true_y"))
    after = np.asarray(first.column("after_kidnap"))
    for ax, (family, names) in zip(axes, families.items()):
        ax.scatter(grid_xy[:, 0], grid_xy[:, 1], s=1.5, c="0.85")
        for seg in (~after, after):
            ax.plot(tx[seg], ty[seg], color="k", lw=2.0, label="true path" if seg is not after else None)
        for name in names:
            t = tables[name]
            _, camera, database = parse_method(_split(name)[0])
            ax.plot(np.asarray(t.column("x")), np.asarray(t.column("y")), lw=0.7,
                    label=f"{camera} {database}", **_style(name, databases))
        if after.any():
            k = int(np.argmax(after))
            ax.annotate("kidnapped", (tx[k], ty[k]), xytext=(tx[k - 1], ty[k - 1]),
                        arrowprops={"arrowstyle": "->", "color": "C3"}, color="C3", fontsize=7)
        ax.set_aspect("equal")
        ax.set_title(family, fontsize=9)
        ax.set_xlim(grid_xy[:, 0].min() - 1.0, grid_xy[:, 0].max() + 1.0)
        ax.set_ylim(grid_xy[:, 1].min() - 1.0, grid_xy[:, 1].max() + 1.0)
    for ax in axes[len(families):]:
        ax.set_axis_off()
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="outside right upper")
    fig.suptitle(f"trajectory {trajectory} on the floor: true and estimated paths, by tracker", fontsize=10)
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
        "and after recovery). CPU per frame: one thread, tracker plus descriptor matching, without SIFT. "
        "Cameras: rig (the database's heading offsets) or the forward camera alone. Databases: full, a "
        "region setting, or a same-size baseline (kcover_/ilp_ + the setting: as many landmarks, chosen "
        "without regions). mcl-switch: sigma-MCL with region switching (only the landmarks of the regions "
        "the particle cloud is in and their neighbours; the whole database when it is not located).")]
    header = ["tracker", "cameras", "database", "landmarks", "pos. error median (m)", "p95 (m)",
              "heading error median (°)", "p95 (°)", "within (all frames)", "within (tracked)",
              "frames to converge", "frames to recover", "matches per frame", "descriptors searched per frame",
              "CPU median (ms)", "CPU mean (ms)"]
    parts.append(h.table(header, methods_rows(trk["methods"])))
    if data.tracking:
        trajectory = sorted({_split(n)[1] for n in data.tracking})[0]
        u = unique_poses(data.poses)
        figs["tracking_errors"] = error_figure(data.tracking, trajectory)
        figs["tracking_paths"] = path_figure(data.tracking, trajectory, np.c_[u["x"], u["y"]])
        parts.append(h.figure(figs["tracking_errors"], "errors over frames",
                              f"Position error per frame on trajectory {trajectory}, one panel per tracker."))
        parts.append(h.figure(figs["tracking_paths"], "paths on the floor",
                              f"True and estimated paths of trajectory {trajectory} over the database poses."))
    return h.Section("tracking", "Tracking a moving robot", "".join(parts)), figs
