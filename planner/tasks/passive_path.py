"""Deprecated (one release): moved to :mod:`planner.guesses.passive_path`."""

import importlib
import warnings

DEPRECATED_SHIM = "planner.guesses.passive_path"
warnings.warn(
    "planner.tasks.passive_path moved to planner.guesses.passive_path", DeprecationWarning, stacklevel=2
)


def __getattr__(name: str):
    return getattr(importlib.import_module(DEPRECATED_SHIM), name)
