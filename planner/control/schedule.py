"""Controllers that are a schedule of linear feedback, sampled on a control grid.

On its samples t_k such a controller is u_k = u_ff[k] - K[k] e_k with e_k = x_k - x_ref[k] (the
angle errors wrapped into [-pi, pi) where ``wrap[k]``): the arrays are all the compiled closed
loop (:mod:`planner.sim.compiled`) needs to step it without calling Python.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

LogRows = Callable[[np.ndarray, np.ndarray, np.ndarray], list[dict]]
"""(t [s] (n), measured states (n x nx), commands (n x nu)) -> the controller's log rows."""


def plain_rows(t: np.ndarray, measured: np.ndarray, u: np.ndarray) -> list[dict]:
    """The rows ``{"t": t, "u": u}`` of a controller that logs its output only."""
    return [{"t": ti, "u": ui} for ti, ui in zip(t.tolist(), u.tolist(), strict=True)]


@dataclass(frozen=True)
class LinearSchedule:
    """u_k = u_ff[k] - K[k] e_k, e_k = x_k - x_ref[k], at the control samples t[k] [s].

    Attributes:
        u_ff: feedforward [N m] (n x nu).
        x_ref: reference states (n x nx).
        K: gains (n x nu x nx).
        wrap: per sample, whether the angle errors (the robot's revolute joints, its
            ``angular_states``) are wrapped into [-pi, pi) [rad].
        log_rows: the controller's log rows of a run from its samples (what its calls append).
    """

    t: np.ndarray
    u_ff: np.ndarray
    x_ref: np.ndarray
    K: np.ndarray
    wrap: np.ndarray
    log_rows: LogRows | None = plain_rows

    @classmethod
    def constant(
        cls,
        t: np.ndarray,
        u_ff: np.ndarray,
        x_ref: np.ndarray,
        K: np.ndarray,
        wrap: bool,
        log_rows=plain_rows,
    ) -> LinearSchedule:
        """One gain, reference and feedforward at every sample."""
        n = len(t)
        u_ff, x_ref, K = (np.asarray(a, dtype=float) for a in (u_ff, x_ref, K))
        return cls(
            t=np.asarray(t, dtype=float),
            u_ff=np.tile(u_ff, (n, 1)),
            x_ref=np.tile(x_ref, (n, 1)),
            K=np.tile(K, (n, 1, 1)),
            wrap=np.full(n, bool(wrap)),
            log_rows=log_rows,
        )
