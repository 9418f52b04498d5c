"""Drawing a simulated world like the thesis's Figures 8.1 and 3.1 (matplotlib, Agg, no pyplot)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from ..world import Decomposition, World
from .generate import WorldGeometry


def _cells(ax, geometry: WorldGeometry, groups: Sequence[np.ndarray], alpha: float) -> None:
    """Fill the grid cells of each pose group in its own colour; a cell in several groups gets the mean."""
    ij = geometry.grid_ij
    lo = ij.min(axis=0)
    shape = tuple(ij.max(axis=0) - lo + 1)
    rgb, count = np.zeros(shape + (3,)), np.zeros(shape)
    for n, poses in enumerate(groups):
        cell = ij[poses] - lo
        rgb[cell[:, 0], cell[:, 1]] += to_rgba(f"C{n % 10}")[:3]
        count[cell[:, 0], cell[:, 1]] += 1
    image = np.zeros(shape + (4,))
    image[..., :3] = rgb / np.maximum(count, 1)[..., None]
    image[..., 3] = np.where(count > 0, alpha, 0.0)
    s = geometry.spacing_m
    ax.imshow(image.transpose(1, 0, 2), origin="lower", interpolation="nearest", zorder=1,
              extent=(lo[0] * s, (lo[0] + shape[0]) * s, lo[1] * s, (lo[1] + shape[1]) * s))


def plot_world(
    world: World,
    geometry: WorldGeometry,
    decomposition: Decomposition | None = None,
    highlight_features: Sequence[int] = (),
    show_poses: bool = True,
    size_in: float = 8.0,
    title: str | None = None,
) -> Figure:
    """The perimeter (green), obstacles (blue), features (small red circles) and poses (grey dots).

    decomposition: each region's poses drawn as cells in its own colour (overlaps blend);
    highlight_features: the visibility areas of these features drawn as coloured cells, as in Fig. 8.1.
    """
    lo, hi = geometry.perimeter.min(axis=0), geometry.perimeter.max(axis=0)
    aspect = (hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-9)
    fig = Figure(figsize=(size_in, max(2.0, size_in * aspect)))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    xy = world.positions if world.positions is not None else (geometry.grid_ij + 0.5) * geometry.spacing_m
    if decomposition is not None:
        _cells(ax, geometry, [np.asarray(r) for r in decomposition.regions], alpha=0.55)
    if len(highlight_features):
        vis = world.visibility.tocsc()
        _cells(ax, geometry, [vis.indices[vis.indptr[f]:vis.indptr[f + 1]] for f in highlight_features],
               alpha=0.6)
    if show_poses:
        ax.scatter(xy[:, 0], xy[:, 1], s=0.5, color="0.45", linewidths=0, zorder=2)
    ax.add_patch(Polygon(geometry.perimeter, closed=True, fill=False, edgecolor="green", linewidth=1.5, zorder=3))
    for obstacle in geometry.obstacles:
        ax.add_patch(Polygon(obstacle, closed=True, facecolor="lightsteelblue", edgecolor="blue",
                             linewidth=1.0, zorder=3))
    ax.scatter(geometry.feature_xy[:, 0], geometry.feature_xy[:, 1], s=6, facecolors="none",
               edgecolors="red", linewidths=0.5, zorder=4)
    if len(highlight_features):
        sel = np.asarray(highlight_features)
        ax.quiver(geometry.feature_xy[sel, 0], geometry.feature_xy[sel, 1], geometry.feature_axis[sel, 0],
                  geometry.feature_axis[sel, 1], color="red", scale=25, width=0.004, zorder=5)
    ax.set_aspect("equal")
    ax.set_xlim(lo[0] - 1, hi[0] + 1)
    ax.set_ylim(lo[1] - 1, hi[1] + 1)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig
