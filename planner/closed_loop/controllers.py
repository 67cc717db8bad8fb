"""The controllers of a closed-loop study by name, configured from the problem's verify section."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .. import control
from ..control.base import Controller
from ..errors import InputError, ProblemError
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


def _geometric_phase(robot: Robot, spec: VerifySpec, goal: np.ndarray) -> Controller:
    g = spec.geometric_phase
    common = {"switching": g.switching, "tolerance": g.tolerance, "period": spec.control_dt}
    if robot.nq == 3:
        return control.GeometricPhasePPR(
            robot, goal[:3], gain=1.0 if g.gain is None else g.gain, side=g.side, **common
        )
    if robot.nq == 5:  # the icebot: (psi1, psi2, theta) of the goal
        return control.GeometricPhaseIcebot(
            robot,
            (goal[3], goal[4], goal[2]),
            gain=5.0 if g.gain is None else g.gain,
            side_limit=g.side_limit,
            **common,
        )
    raise ProblemError(
        f"verify.controllers: geometric_phase controls seed 001's PPR arm (3 joints) or icebot (5), "
        f"got robot '{robot.name}' with {robot.nq}"
    )


def _partition(robot: Robot, spec: VerifySpec, goal: np.ndarray) -> Controller:
    p = spec.partition
    return control.PartitionSwingUp(
        robot, k1=p.k1, k2=p.k2, k3=p.k3, lambda1=p.lambda1, lambda2=p.lambda2, eps=tuple(p.eps), wrap=p.wrap
    )


def _two_stage(robot: Robot, spec: VerifySpec, goal: np.ndarray) -> Controller:
    t = spec.two_stage
    if t is None:  # a VerifySpec built without validation
        raise ProblemError(
            "verify.two_stage: the two_stage controller needs its gains (gammas, mu1, mu2, ...)"
        )
    try:
        return control.TwoStageSwingUp(
            robot,
            gammas=dict(t.gammas),
            mu1=t.mu1,
            mu2=t.mu2,
            gamma_c=t.gamma_c,
            eta=t.eta,
            break_joint=t.break_joint,
            E0=t.E0,
            K=t.K,
            Q=t.Q,
            R=t.R,
            rho_fold=tuple(t.rho_fold),
            rho_q=tuple(t.rho_q),
            rho_e=t.rho_e,
        )
    except InputError as exc:  # the gains do not fit the file's robot
        raise ProblemError(f"verify.two_stage: {exc}") from exc


GOAL_FACTORIES: dict[str, Callable[[Robot, VerifySpec, np.ndarray], Controller]] = {
    "geometric_phase": _geometric_phase,
    "partition": _partition,
    "two_stage": _two_stage,
}
"""Controllers that steer to the task's final state by their own law (no reference is planned):
name -> factory(robot, spec, goal state)."""


def make_controller(
    name: str,
    robot: Robot,
    reference: Trajectory | None,
    spec: VerifySpec,
    target=None,
    goal: np.ndarray | None = None,
) -> Controller:
    """A controller of the study by name, configured from the problem's verify section (``target``:
    (frame, (x, y) [m]) of an end-effector task, for ``nmpc_ftsm``; ``goal``: the task's final
    state, for the controllers of :data:`GOAL_FACTORIES`)."""
    if name in GOAL_FACTORIES:
        if goal is None:
            raise ProblemError(f"verify.controllers: {name} steers to the task's final state: study it apart")
        return GOAL_FACTORIES[name](robot, spec, np.asarray(goal, dtype=float))
    if name == "nmpc_ftsm":
        if target is None:
            raise ProblemError(
                "verify.controllers: nmpc_ftsm needs task.final.end_effector with fixed x, y [m]"
            )
        return _nmpc_ftsm(robot, spec, target)
    if name not in FACTORIES:
        raise ProblemError(f"verify.controllers: unknown controller {name!r}")
    return FACTORIES[name](robot, reference, spec)
