"""Reports of run and sweep folders (`desim report DIR`): thesis tables, figures, report.md/html.

Data flow: discover (which runs) -> collect (per-run tables, reduced) -> aggregate (spread over
repetitions) -> sections (tables, figures) -> document (report.md, self-contained report.html).
"""

from analysis.report.build import write_report

__all__ = ["write_report"]
