"""An independent check of any trajectory file against a problem: ``planner check``.

    report = planner.check("results/spong_acrobot_min_time/trajectory.csv", problem)
    report.ok, report.failures, print(report.table())

See :func:`planner.checking.check.check` for what is checked and why the tolerances are what
they are.
"""

from __future__ import annotations

from .check import DEFAULT_TOLERANCES, CheckItem, CheckReport, Tolerances, check
from .samples import FileSamples, parse_column_map, read_samples

__all__ = [
    "DEFAULT_TOLERANCES",
    "CheckItem",
    "CheckReport",
    "FileSamples",
    "Tolerances",
    "check",
    "parse_column_map",
    "read_samples",
]
