"""Deprecated (one release): moved to :mod:`planner.planning.smooth`."""

import importlib
import warnings

DEPRECATED_SHIM = "planner.planning.smooth"
warnings.warn("planner.tasks.smooth moved to planner.planning.smooth", DeprecationWarning, stacklevel=2)


def __getattr__(name: str):
    return getattr(importlib.import_module(DEPRECATED_SHIM), name)
