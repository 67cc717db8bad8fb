"""Piecewise polynomials (SciPy ``PPoly``), written once: cubic Hermite, linear and held."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # SciPy's interpolate module loads lazily (light commands start fast)
    from scipy.interpolate import PPoly


def hermite_pp(breaks: np.ndarray, y: np.ndarray, dy: np.ndarray) -> PPoly:
    """Cubic Hermite spline through values y and derivatives dy (rows = breaks)."""
    h = np.diff(breaks)[:, None]
    y0, y1, d0, d1 = y[:-1], y[1:], dy[:-1], dy[1:]
    c3 = (2 * (y0 - y1) + h * (d0 + d1)) / h**3
    c2 = (3 * (y1 - y0) - h * (2 * d0 + d1)) / h**2
    from scipy.interpolate import PPoly

    return PPoly(np.stack([c3, c2, d0, y0]), breaks)


def linear_pp(t: np.ndarray, y: np.ndarray) -> PPoly:
    """Piecewise linear through the samples (rows = t)."""
    h = np.diff(t)[:, None]
    from scipy.interpolate import PPoly

    return PPoly(np.stack([(y[1:] - y[:-1]) / h, y[:-1]]), t)


def piecewise_constant(breaks: np.ndarray, values: np.ndarray) -> PPoly:
    """u(t) = values[k] on [breaks[k], breaks[k+1]) (values: intervals x m; a sample table's last
    row may be passed too and is ignored)."""
    breaks = np.asarray(breaks, dtype=float)
    values = np.asarray(values, dtype=float)[: len(breaks) - 1]
    from scipy.interpolate import PPoly

    return PPoly(values[None], breaks)
