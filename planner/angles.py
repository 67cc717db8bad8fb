"""Angles modulo 2 pi, written once."""

from __future__ import annotations

import numpy as np


def wrap(a):
    """a wrapped into [-pi, pi) [rad] (scalars or arrays)."""
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def wrap_angles(e: np.ndarray, nq: int, angular: np.ndarray | None = None) -> np.ndarray:
    """e with its first nq entries (angles; or those flagged in ``angular``) wrapped into [-pi, pi);
    of a 2-D e, those entries of every row (a run's states at once)."""
    e = np.array(e, dtype=float)
    idx = np.arange(nq) if angular is None else np.flatnonzero(angular)
    e[..., idx] = wrap(e[..., idx])
    return e
