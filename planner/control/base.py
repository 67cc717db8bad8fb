"""The controller interface: ``reset(t0, x0)``, ``__call__(t, x) -> u``, and a log."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..angles import wrap_angles  # noqa: F401  (controllers and tests import it from here)


class ControllerLog:
    """Per-call records of a controller (time plus named values), as arrays on demand."""

    def __init__(self) -> None:
        self._rows: list[dict] = []

    def append(self, t: float, **values) -> None:
        self._rows.append({"t": float(t), **values})

    def __len__(self) -> int:
        return len(self._rows)

    def column(self, name: str) -> np.ndarray:
        return np.array([row.get(name, np.nan) for row in self._rows])

    def columns(self) -> list[str]:
        names: list[str] = []
        for row in self._rows:
            for key in row:
                if key not in names:
                    names.append(key)
        return names

    def rows(self) -> list[dict]:
        return list(self._rows)

    @classmethod
    def of_rows(cls, rows: list[dict]) -> ControllerLog:
        """A log holding ``rows`` (each with its time ``t`` [s])."""
        log = cls()
        log._rows = list(rows)
        return log


class Controller(ABC):
    """A feedback law u = controller(t, x) for a robot's actuated joints [N m].

    ``x`` is the state the controller sees ([q; v], possibly noisy); the simulator calls
    :meth:`reset` once, then the controller at its own rate and holds u in between.
    """

    name: str = "controller"

    def __init__(self) -> None:
        self.log = ControllerLog()

    def reset(self, t0: float, x0: np.ndarray) -> None:
        """Start a new run at time t0 [s] from state x0."""
        self.log = ControllerLog()

    @abstractmethod
    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """Actuator torques [N m] at time t [s] for the (measured) state x."""
