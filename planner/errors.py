"""The exceptions of planner.

Every failure caused by what a user wrote (a URDF, a problem file, an argument) raises an
:class:`InputError` whose message names the offending file, field or joint and says what was
expected. The CLI turns these into exit code 2 and one line on stderr. A method that ran on valid
input and found no solution raises :class:`PlanningError` (exit code 1).
"""

from __future__ import annotations


class PlannerError(Exception):
    """Base class of every exception raised on purpose by planner."""


class InputError(PlannerError, ValueError):
    """Bad input: the message names the file, field or joint and what was expected."""


class RobotError(InputError):
    """A robot description or robot option is invalid (URDF, joint names, joint options)."""


class ProblemError(InputError):
    """A planning problem (YAML file or its Python model) is invalid."""


class PlanningError(PlannerError):
    """A method ran on valid input and found no solution (the CLI exits 1, not 2)."""


class BridgeError(PlannerError):
    """The compiled Pinocchio-CasADi bridge is missing or does not match the installed wheels."""


class SolveError(PlannerError):
    """A solver could not be set up or run (not raised for a solve that merely fails to converge)."""


class SimulationError(PlannerError):
    """A simulation could not be run as configured."""
