"""Deprecated (one release): moved to :mod:`planner.methods.target_angles`."""

import importlib
import warnings

DEPRECATED_SHIM = "planner.methods.target_angles"
warnings.warn(
    "planner.tasks.target_angles moved to planner.methods.target_angles", DeprecationWarning, stacklevel=2
)


def __getattr__(name: str):
    return getattr(importlib.import_module(DEPRECATED_SHIM), name)
