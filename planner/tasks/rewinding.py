"""Deprecated (one release): moved to :mod:`planner.guesses.rewinding`."""

import importlib
import warnings

DEPRECATED_SHIM = "planner.guesses.rewinding"
warnings.warn("planner.tasks.rewinding moved to planner.guesses.rewinding", DeprecationWarning, stacklevel=2)


def __getattr__(name: str):
    return getattr(importlib.import_module(DEPRECATED_SHIM), name)
