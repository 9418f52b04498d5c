"""Charts of the report (matplotlib's Agg canvas on explicit Figure objects, no pyplot state).

Every function returns a :class:`matplotlib.figure.Figure`; :func:`png` renders it. A chart with
nothing to show still returns a figure, one that says so, so that callers never special-case it.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from ..quaternion import to_matrix

METHOD_COLOURS = {"ours": "C0", "colmap_incremental": "C1", "colmap_global": "C2", "truth": "C3"}
METHOD_LABELS = {"ours": "ours", "ours_refined": "ours + bundle adjustment",
                 "colmap_incremental": "COLMAP incremental",
                 "colmap_global": "COLMAP global", "truth": "ground truth"}


def new_figure(width_in: float, height_in: float) -> Figure:
    """A figure on its own Agg canvas."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def png(fig: Figure, dpi: int = 100) -> bytes:
    """The figure as PNG bytes (no timestamp in the metadata, so equal figures give equal bytes)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()


def floor_map(width_in: float, height_in: float, grid_xy: np.ndarray, size: float, shade: str
              ) -> tuple[Figure, Axes]:
    """A map of the floor (x, y in metres) with the database poses as grey dots; (figure, axes)."""
    fig = new_figure(width_in, height_in)
    ax = fig.add_subplot()
    ax.scatter(grid_xy[:, 0], grid_xy[:, 1], s=size, c=shade, label="database poses")
    return fig, ax


def finish_floor_map(ax: Axes, title: str) -> None:
    """Equal metres on both axes, their labels, the title, and the legend outside on the right."""
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))


def message(text: str, width_in: float = 6.0, height_in: float = 1.2) -> Figure:
    """A figure that only states why there is nothing to plot."""
    fig = new_figure(width_in, height_in)
    fig.text(0.5, 0.5, text, ha="center", va="center", fontsize=11, color="0.3", wrap=True)
    return fig


def histogram(values: np.ndarray, xlabel: str, title: str, bins: int | np.ndarray = 30,
              empty: str = "no values") -> Figure:
    """Histogram with the mean and median marked."""
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        return message(empty)
    fig = new_figure(5.6, 3.2)
    ax = fig.add_subplot()
    ax.hist(values, bins=bins, color="C0", edgecolor="white", linewidth=0.5)
    ax.axvline(values.mean(), color="C3", linewidth=1.2, label=f"mean {values.mean():.1f}")
    ax.axvline(np.median(values), color="C1", linewidth=1.2, linestyle="--",
               label=f"median {np.median(values):.1f}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("count")
    ax.set_title(title, fontsize=11)
    ax.legend(frameon=False, fontsize=9)
    return fig


def bars(labels: Sequence[str], counts: Sequence[float], xlabel: str, ylabel: str, title: str,
         empty: str = "no values") -> Figure:
    """Bar chart of counts in given bins, each bar labelled with its count."""
    if not len(labels):
        return message(empty)
    fig = new_figure(5.6, 3.2)
    ax = fig.add_subplot()
    x = np.arange(len(labels))
    drawn = ax.bar(x, counts, color="C0")
    ax.bar_label(drawn, fontsize=8, padding=1)
    ax.set_xticks(x, labels, fontsize=9)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=11)
    ax.margins(y=0.15)
    return fig


def region_sizes(before: np.ndarray, after: np.ndarray, thesis: Mapping[str, float] | None = None) -> Figure:
    """Feature visibility regions by size before and after filtering (like thesis Fig. 8.7)."""
    before, after = np.asarray(before, dtype=float), np.asarray(after, dtype=float)
    if len(before) == 0:
        return message("no feature classes to filter")
    fig = new_figure(6.4, 3.4)
    ax = fig.add_subplot()
    top = max(before.max(), after.max() if len(after) else 0, 1)
    edges = np.histogram_bin_edges([0, top + 1], bins=min(int(top) + 1, 30))
    if len(after):
        ax.hist([before, after], bins=edges, color=["0.65", "C0"],
                label=[f"before filtering ({len(before)} classes)",
                       f"after filtering ({len(after)} classes)"])
        ax.axvline(np.mean(after), color="C3", linewidth=1.2, label=f"after: mean {np.mean(after):.1f}")
        ax.axvline(np.median(after), color="C1", linewidth=1.2, linestyle="--",
                   label=f"after: median {np.median(after):.1f}")
    else:
        ax.hist(before, bins=edges, color="0.65",
                label=f"before filtering ({len(before)} classes; none kept)")
    if thesis:
        ax.axvline(thesis["region_poses_mean"], color="C3", linewidth=0.8, linestyle=":",
                   label=f"thesis: mean {thesis['region_poses_mean']}, "
                         f"median {thesis['region_poses_median']}")
    ax.set_yscale("log")
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.set_xlabel("visibility region size (poses)")
    ax.set_ylabel("classes (log scale)")
    ax.set_title("Feature visibility regions by size", fontsize=11)
    ax.legend(frameon=False, fontsize=8)
    return fig


def stage_times(groups: Sequence[tuple[str, str, float]]) -> Figure:
    """Horizontal bars of the summed job seconds of each (stage, job group)."""
    if not groups:
        return message("no benchmark files")
    stages = list(dict.fromkeys(s for s, _, _ in groups))
    colour = {s: f"C{n % 10}" for n, s in enumerate(stages)}
    fig = new_figure(6.4, 0.8 + 0.28 * len(groups))
    ax = fig.add_subplot()
    y = np.arange(len(groups))[::-1]
    drawn = ax.barh(y, [t for _, _, t in groups], color=[colour[s] for s, _, _ in groups])
    ax.bar_label(drawn, labels=[f"{t:.1f} s" for _, _, t in groups], fontsize=8, padding=2)
    ax.set_yticks(y, [f"{s}: {j}" for s, j, _ in groups], fontsize=9)
    ax.set_xlabel("seconds (summed over the group's jobs)")
    ax.margins(x=0.15)
    return fig


def _viewing_directions(q: np.ndarray) -> np.ndarray:
    """Unit (x, y) floor directions of the optical axes of cam_from_world rotations (w-first)."""
    axis = to_matrix(q)[:, 2, :]  # third row of R_cw = camera z axis in the world frame
    xy = axis[:, :2]
    norm = np.linalg.norm(xy, axis=1, keepdims=True)
    return np.divide(xy, norm, out=np.zeros_like(xy), where=norm > 1e-6)


def pose_fit(nominal_xy: np.ndarray, methods: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
             spacing: float) -> Figure:
    """One panel per method: nominal positions (grey), fitted camera centres (dots), the error
    from nominal to fitted (thin line) and each image's heading (arrow along the optical axis).

    methods: name -> (centres (n, 3), cam_from_world quaternions (n, 4) w-first, registered (n,)),
    rows aligned with ``nominal_xy`` (one row per image).
    """
    if not methods:
        return message("no fitted poses")
    nominal_xy = np.asarray(nominal_xy, dtype=float)
    lo, hi = nominal_xy.min(axis=0) - spacing, nominal_xy.max(axis=0) + spacing
    aspect = (hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-9)
    cols = 2 if len(methods) > 1 else 1
    rows = -(-len(methods) // cols)
    width = 6.2 * cols
    fig = new_figure(width, rows * (width / cols * aspect + 0.6))
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=True).ravel()
    for ax, (name, (centres, quats, registered)) in zip(axes, methods.items()):
        reg = np.asarray(registered, bool)
        colour = METHOD_COLOURS.get(name, "C4")
        ax.scatter(nominal_xy[:, 0], nominal_xy[:, 1], s=14, marker="+", color="0.6", linewidths=0.8,
                   zorder=1)
        c = np.asarray(centres, dtype=float)[reg, :2]
        n = nominal_xy[reg]
        if len(c):
            ax.add_collection(LineCollection(np.stack([n, c], axis=1), colors=colour, linewidths=0.6,
                                             alpha=0.6, zorder=2))
            d = _viewing_directions(np.asarray(quats, dtype=float)[reg]) * 0.4 * spacing
            ax.quiver(c[:, 0], c[:, 1], d[:, 0], d[:, 1], angles="xy", scale_units="xy", scale=1,
                      color=colour, width=0.004, headwidth=3.5, headlength=4, zorder=3)
            ax.scatter(c[:, 0], c[:, 1], s=8, color=colour, zorder=4)
        err = np.linalg.norm(c - n, axis=1) if len(c) else np.zeros(0)
        label = METHOD_LABELS.get(name, name)
        ax.set_title(f"{label}: {reg.sum()}/{len(reg)} images registered"
                     + (f", median {np.median(err):.3f} m from nominal" if len(err) else ""), fontsize=10)
        ax.set_aspect("equal")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.label_outer()
    for ax in axes[len(methods):]:
        ax.set_axis_off()
    return fig
