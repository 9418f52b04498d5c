"""The HTML reports: figures (matplotlib Agg) and self-contained pages.

Pure functions on tables and dicts read by ``workflow/scripts/report.py`` (and ``report_sim.py``
with the readers of ``inputs``): :class:`ReportData` holds a dataset's stage outputs and
:func:`build_report` turns them into the page and its named figures; ``sim.build_sim_report``
does the same for the simulator's metrics. ``sections`` holds one function per page section,
``figures`` the charts, ``maps`` the pose-grid maps, ``html`` the HTML building blocks.
"""

from .data import ReportData
from .page import Report, build_report

__all__ = ["Report", "ReportData", "build_report"]
