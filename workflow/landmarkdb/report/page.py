"""The dataset report: every section in pipeline order on one self-contained HTML page."""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from ..artifacts import atomic_path, write_text
from . import html as h
from . import sections
from .data import ReportData
from .localization import localization_section
from .times import times_section
from .tracking import tracking_section

SECTIONS = (sections.dataset_section, sections.classes_section, sections.poses_section,
            sections.filtering_section, sections.regions_section, sections.landmarks_section,
            localization_section, tracking_section, times_section, sections.raw_metrics_section)


@dataclass(frozen=True)
class Report:
    """The page and its figures by name (the PNGs embedded in it, for writing out separately)."""

    html: str
    figures: dict[str, bytes]

    def write(self, html_path: str | os.PathLike, figure_paths: Iterable[str | os.PathLike]) -> None:
        """Write the page and each named figure (file stem = figure name), every file atomically."""
        write_text(html_path, self.html)
        for path in figure_paths:
            with atomic_path(path) as tmp:
                tmp.write_bytes(self.figures[Path(path).stem])


def build_report(data: ReportData) -> Report:
    """Render every section of ``data`` into one page."""
    parts, figures = [], {}
    for make in SECTIONS:
        section, figs = make(data)
        parts.append(section)
        figures.update(figs)
    kind = "rendered preset with ground truth" if data.has_truth() else "dataset without ground truth"
    subtitle = (f"{kind}: {data.poses.num_rows} images, "
                f"{len(set(data.poses.column('pose').to_pylist()))} poses — landmarkdb pipeline report")
    return Report(h.page(f"landmarkdb report: {data.dataset}", subtitle, parts), figures)
