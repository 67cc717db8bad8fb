"""Deprecated (one release): moved to :mod:`planner.methods.flatness`."""

import importlib
import warnings

DEPRECATED_SHIM = "planner.methods.flatness"
warnings.warn("planner.tasks.flatness moved to planner.methods.flatness", DeprecationWarning, stacklevel=2)


def __getattr__(name: str):
    return getattr(importlib.import_module(DEPRECATED_SHIM), name)
