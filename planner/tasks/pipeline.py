"""Deprecated (one release): moved to :mod:`planner.planning.pipeline`."""

import importlib
import warnings

DEPRECATED_SHIM = "planner.planning.pipeline"
warnings.warn("planner.tasks.pipeline moved to planner.planning.pipeline", DeprecationWarning, stacklevel=2)


def __getattr__(name: str):
    return getattr(importlib.import_module(DEPRECATED_SHIM), name)
