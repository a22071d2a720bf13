"""Report folders: a report.md index over pictures and metric tables of a run."""

from .index import Figure, ReportIndex, write_report

__all__ = ["Figure", "ReportIndex", "write_report"]
