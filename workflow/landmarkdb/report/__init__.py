"""The HTML report of a dataset run: figures (matplotlib Agg) and a self-contained page.

Pure functions on tables and dicts already read by ``workflow/scripts/report.py``:
:class:`ReportData` holds a dataset's stage outputs, :func:`build_report` turns them into the page
and its named figures. ``sections`` holds one function per page section, ``figures`` the charts,
``maps`` the pose-grid maps, ``html`` the HTML building blocks.
"""

from .data import ReportData
from .page import Report, build_report

__all__ = ["Report", "ReportData", "build_report"]
