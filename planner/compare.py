"""Deprecated (one release): moved to :mod:`planner.closed_loop.staged_vs_optimal`."""

import importlib
import warnings

DEPRECATED_SHIM = "planner.closed_loop.staged_vs_optimal"
warnings.warn(
    "planner.compare moved to planner.closed_loop.staged_vs_optimal", DeprecationWarning, stacklevel=2
)


def __getattr__(name: str):
    return getattr(importlib.import_module(DEPRECATED_SHIM), name)
