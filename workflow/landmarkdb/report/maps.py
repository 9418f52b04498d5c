"""Maps on the pose grid: feature visibility regions (like thesis Fig. 8.6) and region
decompositions (like Figs. 8.8-8.15).

A grid cell is one pose, drawn at (grid_i, grid_j); a capture without grid indices is drawn as a
scatter of its poses, each one cell of a fine raster of the positions (:meth:`PoseGrid.from_positions`). Decomposition regions may overlap, so a map
draws every region twice: as a translucent fill with an outline (each region's outline inset by
a different amount, so coinciding borders stay apart) on one overview, and alone on a small
panel of its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator
from scipy import ndimage
from scipy.spatial import cKDTree

from ..pose_graph import snap_to_grid

from .figures import message

_NO_POSE = (1.0, 1.0, 1.0, 1.0)
_POSE = to_rgba("0.93")
_COVERABLE = to_rgba("0.80")
_BEFORE = to_rgba("#9ecae1")
_AFTER = to_rgba("#08519c")
_UPSAMPLE = 10  # pixels per grid cell for the outlines


def region_colours(n: int) -> list[tuple[float, float, float, float]]:
    """n qualitative colours: tab20 without its greys (which vanish on the grey pose background),
    dark shades first, repeating after 18."""
    tab = colormaps["tab20"]
    order = [c for c in list(range(0, 20, 2)) + list(range(1, 20, 2)) if c not in (14, 15)]
    return [tab(order[i % len(order)]) for i in range(n)]


@dataclass(frozen=True)
class PoseGrid:
    """The poses of a dataset on their floor grid (one entry per pose, sorted by pose id)."""

    pose: np.ndarray
    grid_i: np.ndarray
    grid_j: np.ndarray

    @classmethod
    def from_arrays(cls, pose: np.ndarray, grid_i: np.ndarray, grid_j: np.ndarray) -> PoseGrid:
        order = np.argsort(pose, kind="stable")
        gi, gj = np.asarray(grid_i)[order], np.asarray(grid_j)[order]
        return cls(np.asarray(pose)[order], gi - gi.min(), gj - gj.min())

    @classmethod
    def from_positions(cls, pose: np.ndarray, xy: np.ndarray, max_cells: int = 300) -> PoseGrid:
        """Poses without grid indices as single cells of a square raster of their positions, fine
        enough to give nearly every pose its own cell (at most ``max_cells`` along a side)."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        extent = float(np.ptp(xy, axis=0).max()) if len(xy) else 0.0
        nearest = cKDTree(xy).query(xy, k=2)[0][:, 1].min() if len(xy) > 1 else 0.0
        spacing = max(nearest / 1.5, extent / max_cells, 1e-9)
        cells = snap_to_grid(xy, spacing)
        return cls.from_arrays(pose, cells[:, 0], cells[:, 1])

    @property
    def shape(self) -> tuple[int, int]:
        """(cells along i, cells along j)."""
        return int(self.grid_i.max()) + 1, int(self.grid_j.max()) + 1

    def index(self, pose_ids: np.ndarray) -> np.ndarray:
        """Positions of ``pose_ids`` in :attr:`pose`; ids not in the grid are dropped."""
        ids = np.asarray(pose_ids)
        at = np.clip(np.searchsorted(self.pose, ids), 0, len(self.pose) - 1)
        return at[self.pose[at] == ids]

    def mask(self, pose_ids: np.ndarray) -> np.ndarray:
        """Boolean (ni, nj) image of the cells of ``pose_ids``."""
        out = np.zeros(self.shape, bool)
        at = self.index(pose_ids)
        out[self.grid_i[at], self.grid_j[at]] = True
        return out

    def background(self, coverable: np.ndarray | None = None) -> np.ndarray:
        """RGBA (ni, nj, 4): white where there is no pose, light grey at poses, darker grey at the
        poses flagged in ``coverable`` (one bool per pose)."""
        img = np.empty(self.shape + (4,))
        img[:] = _NO_POSE
        img[self.grid_i, self.grid_j] = _POSE
        if coverable is not None:
            c = np.asarray(coverable, bool)
            img[self.grid_i[c], self.grid_j[c]] = _COVERABLE
        return img


def _show(ax, rgba: np.ndarray) -> None:
    """Draw an (ni, nj, 4) cell image with cell (i, j) centred at (i, j), thin white lines between
    cells (on grids small enough for them to stay visible) and integer ticks."""
    ni, nj = rgba.shape[:2]
    ax.imshow(rgba.transpose(1, 0, 2), origin="lower", interpolation="nearest",
              extent=(-0.5, ni - 0.5, -0.5, nj - 0.5))
    if max(ni, nj) <= 80:
        ax.vlines(np.arange(ni + 1) - 0.5, -0.5, nj - 0.5, colors="white", linewidths=0.4)
        ax.hlines(np.arange(nj + 1) - 0.5, -0.5, ni - 0.5, colors="white", linewidths=0.4)
    ax.set_xlim(-0.5, ni - 0.5)
    ax.set_ylim(-0.5, nj - 0.5)
    ax.set_aspect("equal")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))


def _paint(rgba: np.ndarray, mask: np.ndarray, colour: tuple, alpha: float = 1.0) -> None:
    """Blend ``colour`` over the masked cells."""
    c = np.asarray(colour[:3])
    rgba[mask, :3] = (1 - alpha) * rgba[mask, :3] + alpha * c
    rgba[mask, 3] = 1.0


def _bare(ax) -> None:
    ax.set_xticks([])
    ax.set_yticks([])


def _outline(ax, mask: np.ndarray, colour: tuple, inset_px: int, linewidth: float) -> None:
    """The border of a cell set, drawn ``inset_px`` / _UPSAMPLE cells inside it."""
    big = np.kron(mask, np.ones((_UPSAMPLE, _UPSAMPLE), bool))
    big = np.pad(big, inset_px + 1)
    if inset_px:
        big = ndimage.binary_erosion(big, iterations=inset_px)
    if not big.any():
        return
    pad = inset_px + 1
    at_i = (np.arange(big.shape[0]) - pad + 0.5) / _UPSAMPLE - 0.5  # pixel centres in cell units
    at_j = (np.arange(big.shape[1]) - pad + 0.5) / _UPSAMPLE - 0.5
    ax.contour(at_i, at_j, big.T.astype(float), levels=[0.5], colors=[colour], linewidths=linewidth)


def _label_cell(mask: np.ndarray) -> tuple[int, int]:
    """The cell deepest inside a cell set (largest distance to its border), for a label."""
    depth = ndimage.distance_transform_edt(np.pad(mask, 1))[1:-1, 1:-1]
    i, j = np.unravel_index(np.argmax(depth), depth.shape)
    return int(i), int(j)


def _plain_figure(width_in: float, height_in: float) -> Figure:
    """A figure without a layout engine: panels are placed in inches by :func:`_place`, which
    stays fast with dozens of panels (constrained layout does not)."""
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


def _place(fig: Figure, left: float, top: float, width: float, height: float):
    """Axes at ``left``, ``top`` (inches from the figure's top-left corner), ``width`` x ``height``."""
    w, h = fig.get_size_inches()
    return fig.add_axes((left / w, 1 - (top + height) / h, width / w, height / h))


def _panel_grid(fig: Figure, n: int, columns: int, left: float, top: float, width: float, height: float,
                title_band: float = 0.3, gap: float = 0.15) -> list:
    """n panel axes in rows of ``columns``, each ``width`` x ``height`` inches under a title band."""
    return [_place(fig, left + (k % columns) * (width + gap),
                   top + (k // columns) * (height + title_band) + title_band, width, height)
            for k in range(n)]


def _panel_size(ni: int, nj: int, width: float, max_height: float) -> tuple[float, float]:
    """(width, height) in inches of a grid map ``width`` wide, shrunk to at most ``max_height`` tall."""
    height = width * nj / ni
    return (width, height) if height <= max_height else (max_height * ni / nj, max_height)


def visibility_thumbnails(grid: PoseGrid, areas: Sequence[tuple[str, np.ndarray, np.ndarray]],
                          columns: int = 4) -> Figure:
    """Small maps of feature visibility regions: (title, poses before filtering, poses after)."""
    if not areas:
        return message("no feature classes to show")
    ni, nj = grid.shape
    columns = min(columns, len(areas))
    rows = -(-len(areas) // columns)
    pw, ph = _panel_size(ni, nj, 2.8, 3.0)
    band, gap, margin, legend = 0.5, 0.2, 0.15, 0.4
    panels_w = columns * pw + (columns - 1) * gap
    width = max(2 * margin + panels_w, 6.0)  # room for the legend under a single panel
    fig = _plain_figure(width, rows * (ph + band) + legend + margin)
    axes = _panel_grid(fig, len(areas), columns, (width - panels_w) / 2, margin, pw, ph, band, gap)
    for ax, (title, before, after) in zip(axes, areas):
        img = grid.background()
        _paint(img, grid.mask(before), _BEFORE)
        _paint(img, grid.mask(after), _AFTER)
        _show(ax, img)
        _bare(ax)
        ax.set_title(title, fontsize=8.5)
    handles = [_swatch(_BEFORE), _swatch(_AFTER), _swatch(_POSE)]
    fig.legend(handles, ["visible before filtering only", "visible after filtering", "other poses"],
               loc="lower center", ncols=3, frameon=False, fontsize=8.5)
    return fig


def _swatch(colour: tuple) -> Patch:
    return Patch(facecolor=colour, edgecolor="0.5", linewidth=0.5)


def decomposition_map(grid: PoseGrid, regions: Sequence[np.ndarray], coverable: np.ndarray, title: str,
                      max_panels: int = 48, columns: int = 6) -> Figure:
    """Overview of all regions on the pose grid (fills, inset outlines, numbers) with the
    k-coverable poses shaded and k-coverable poses outside every region marked, then, when there
    are several regions, one small panel per region (up to ``max_panels``, largest first)."""
    ni, nj = grid.shape
    coverable = np.asarray(coverable, bool)
    masks = [grid.mask(r) for r in regions]
    colours = region_colours(len(masks))
    covered = np.zeros(grid.shape, bool)
    for m in masks:
        covered |= m
    cov_mask = np.zeros(grid.shape, bool)
    cov_mask[grid.grid_i[coverable], grid.grid_j[coverable]] = True
    missed = cov_mask & ~covered

    shown = sorted(range(len(masks)), key=lambda r: (-int(masks[r].sum()), r))[:max_panels]
    if len(shown) < 2:
        shown = []
    columns = max(1, min(columns, len(shown)))
    rows = -(-len(shown) // columns)
    ow, oh = _panel_size(ni, nj, min(10.0, max(5.0, 0.4 * ni)), 7.0)
    pw, ph = _panel_size(ni, nj, 1.9, 2.5)
    left, right, head, foot, gap, band = 0.65, 0.25, 0.45, 0.75, 0.15, 0.28
    panels_w = columns * pw + (columns - 1) * gap
    note = 0.3 if len(masks) > len(shown) and shown else 0.0
    width = left + max(ow, panels_w) + right
    fig = _plain_figure(width, head + oh + foot + note + rows * (ph + band) + (0.15 if rows else 0))

    ax = _place(fig, left + (max(ow, panels_w) - ow) / 2, head, ow, oh)
    img = grid.background(coverable)
    fill = float(np.clip(2.5 / max(len(masks), 1), 0.12, 0.3))  # many overlapping fills turn to mud
    for m, c in zip(masks, colours):
        _paint(img, m, c, alpha=fill)
    _show(ax, img)
    for n, (m, c) in enumerate(zip(masks, colours)):
        _outline(ax, m, c, inset_px=1 + (n % 3), linewidth=1.6)
        i, j = _label_cell(m)
        ax.text(i, j, str(n + 1), ha="center", va="center", fontsize=7, fontweight="bold", color=c,
                bbox=dict(boxstyle="round,pad=0.12", facecolor="white", edgecolor="none", alpha=0.8))
    handles = [_swatch(_COVERABLE), _swatch(_POSE)]
    labels = ["k-coverable pose", "pose seeing fewer than k features"]
    if missed.any():
        mi, mj = np.nonzero(missed)
        handles.append(ax.scatter(mi, mj, marker="x", s=14, color="C3", linewidths=0.9))
        labels.append("k-coverable, in no region")
    ax.legend(handles, labels, loc="upper right", bbox_to_anchor=(1.0, -0.6 / oh), ncols=len(handles),
              fontsize=8, frameon=False, borderaxespad=0)
    ax.set_xlabel("grid i", labelpad=1)
    ax.set_ylabel("grid j")
    ax.set_title(title, fontsize=10.5)

    top = head + oh + foot + note
    if note:
        fig.text(0.5, 1 - (top - 0.12) / fig.get_size_inches()[1], f"the {len(shown)} largest of "
                 f"{len(masks)} regions", ha="center", fontsize=9)
    axes = _panel_grid(fig, len(shown), columns, left + (max(ow, panels_w) - panels_w) / 2, top, pw, ph,
                       band, gap)
    for ax, r in zip(axes, shown):
        img = grid.background(coverable)
        _paint(img, masks[r], colours[r])
        _show(ax, img)
        _bare(ax)
        ax.set_title(f"region {r + 1}: {int(masks[r].sum())} poses", fontsize=8)
    return fig
