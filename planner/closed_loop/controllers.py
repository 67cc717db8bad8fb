"""The controllers of a closed-loop study by name, configured from the problem's verify section."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .. import control
from ..control.base import Controller
from ..errors import ProblemError
from ..problem import VerifySpec
from ..robot import Robot
from ..trajectory import Trajectory

Factory = Callable[[Robot, Trajectory | None, VerifySpec], Controller]


def _energy(robot: Robot, reference, spec: VerifySpec) -> Controller:
    e = spec.energy
    return control.EnergySwingUp(
        robot,
        alpha1=e.alpha1,
        alpha2=e.alpha2,
        eta=e.eta,
        gamma0=e.gamma0,
        eps=e.eps,
        E0=e.E0,
        F=None if e.F is None else np.atleast_2d(e.F),
        eps_q=tuple(e.eps_q),
        eps_E=e.eps_E,
    )


def _ftsm(robot: Robot, reference, spec: VerifySpec) -> Controller:
    f = spec.ftsm
    return control.SlidingModeTracker(robot, reference, f.alpha, f.beta, f.p, f.k1, f.k2, f.r)


def _nmpc(robot: Robot, reference, spec: VerifySpec) -> Controller:
    return control.NMPC(robot, reference, spec.nmpc.options())


FACTORIES: dict[str, Factory] = {
    "tvlqr": lambda robot, ref, spec: control.TVLQR(
        robot, ref, Q=spec.tvlqr.state_weights(robot.nq), R=spec.tvlqr.R
    ),
    "pd": lambda robot, ref, spec: control.PDFeedforward(ref, robot.actuated_v, spec.pd.kp, spec.pd.kd),
    "feedforward": lambda robot, ref, spec: control.FeedforwardReplay(ref),
    "collocated_pfl": lambda robot, ref, spec: control.CollocatedPFL(robot, ref, spec.pfl.kp, spec.pfl.kd),
    "noncollocated_pfl": lambda robot, ref, spec: control.NonCollocatedPFL(
        robot, ref, spec.pfl.kp, spec.pfl.kd
    ),
    "ftsm": _ftsm,
    "pole_placement": lambda robot, ref, spec: control.PolePlacement(
        robot, ref, poles=spec.pole_placement.poles
    ),
    "energy": _energy,
    "nmpc": _nmpc,
}
"""Controller name -> factory (reference-tracking and swing-up controllers)."""


def _nmpc_ftsm(robot: Robot, spec: VerifySpec, target) -> Controller:
    f = spec.ftsm
    gains = {"alpha": f.alpha, "beta": f.beta, "p": f.p, "k1": f.k1, "k2": f.k2, "r": f.r}
    return control.NMPCSlidingMode(robot, target[1], spec.nmpc_ftsm.options(target[0], gains))


def make_controller(
    name: str, robot: Robot, reference: Trajectory | None, spec: VerifySpec, target=None
) -> Controller:
    """A controller of the study by name, configured from the problem's verify section (``target``:
    (frame, (x, y) [m]) of an end-effector task, for ``nmpc_ftsm``)."""
    if name == "nmpc_ftsm":
        if target is None:
            raise ProblemError(
                "verify.controllers: nmpc_ftsm needs task.final.end_effector with fixed x, y [m]"
            )
        return _nmpc_ftsm(robot, spec, target)
    if name not in FACTORIES:
        raise ProblemError(f"verify.controllers: unknown controller {name!r}")
    return FACTORIES[name](robot, reference, spec)
