"""Closed-loop robustness studies: a controller tracks a planned (or rewound) trajectory on the
numeric plant under named sets of cases, and every run is scored.

Case sets (``verify.cases``):
- ``nominal``;
- ``book_3_2``: the book's 3.2 test: m1, J1 +10 %, m2, J2 -10 %, uniform measurement noise of
  peak 0.1 rad on q and 0.3 rad/s on v, extra viscous friction 0.0002 and 0.002 N m s/rad;
- ``book_3_2_parts``: the same effects one group at a time (parameters; parameters and
  friction; noise alone);
- ``params_10`` / ``params_20``: every body's mass and every body's inertia scaled by +-10 % /
  +-20 % one at a time, and all of them together;
- ``delays``: control delays of 1 to 5 samples;
- ``impulse``: a torque pulse on a (passive) joint in the middle of the reference;
- ``book_4_6`` (three-link arms): masses and inertias off by 10 % in mixed directions and
  uniform torque noise of peak 0.5 N m on the last joint from 2 s to 8 s.

``nmpc_ftsm`` (book 4.6) plans online toward ``task.final.end_effector``: it needs no reference,
and its runs are scored by the end-point error [m] (``final_error``).
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .errors import ProblemError
from .metrics import Scores, scores_of
from .problem import Problem, VerifySpec
from .robot import Robot
from .sim import (
    BodyScaling,
    Impulse,
    MeasurementNoise,
    Perturbations,
    SimulationResult,
    TorqueNoise,
    simulate,
)
from .trajectory import Trajectory


@dataclass
class Case:
    name: str
    perturbations: Perturbations = field(default_factory=Perturbations)


def cases_for(robot: Robot, spec: VerifySpec, reference: Trajectory | None) -> list[Case]:
    """The named case sets of a study, expanded."""
    bodies = robot.joint_names
    out: list[Case] = []
    for name in spec.cases:
        if name == "nominal":
            out.append(Case("nominal"))
        elif name == "book_3_2":
            if len(bodies) != 2:
                raise ProblemError("verify.cases: book_3_2 is defined for two-link robots")
            out.append(
                Case(
                    "book 3.2 (m1, J1 +10 %, m2, J2 -10 %, noise, friction)",
                    Perturbations(
                        bodies={
                            bodies[0]: BodyScaling(mass=1.1, inertia=1.1),
                            bodies[1]: BodyScaling(mass=0.9, inertia=0.9),
                        },
                        measurement_noise=MeasurementNoise("uniform", q=0.1, v=0.3),
                        extra_damping={bodies[0]: 0.0002, bodies[1]: 0.002},
                    ),
                )
            )
        elif name == "book_3_2_parts":
            if len(bodies) != 2:
                raise ProblemError("verify.cases: book_3_2_parts is defined for two-link robots")
            scaled = {
                bodies[0]: BodyScaling(mass=1.1, inertia=1.1),
                bodies[1]: BodyScaling(mass=0.9, inertia=0.9),
            }
            out.append(Case("book 3.2 parameters only", Perturbations(bodies=scaled)))
            out.append(
                Case(
                    "book 3.2 parameters and friction",
                    Perturbations(bodies=scaled, extra_damping={bodies[0]: 0.0002, bodies[1]: 0.002}),
                )
            )
            out.append(
                Case(
                    "book 3.2 noise only",
                    Perturbations(measurement_noise=MeasurementNoise("uniform", q=0.1, v=0.3)),
                )
            )
        elif name in ("params_10", "params_20"):
            pct = 10 if name == "params_10" else 20
            for sign in (+1, -1):
                s = 1 + sign * pct / 100
                for body in bodies:
                    out.append(
                        Case(
                            f"{body} mass {sign * pct:+d} %",
                            Perturbations(bodies={body: BodyScaling(mass=s)}),
                        )
                    )
                    out.append(
                        Case(
                            f"{body} inertia {sign * pct:+d} %",
                            Perturbations(bodies={body: BodyScaling(inertia=s)}),
                        )
                    )
                out.append(
                    Case(f"all masses and inertias {sign * pct:+d} %", Perturbations.scale_all(s, s, bodies))
                )
        elif name == "delays":
            for d in range(1, 6):
                out.append(
                    Case(
                        f"delay {d} sample{'s' if d > 1 else ''} ({d * spec.control_dt * 1e3:g} ms)",
                        Perturbations(delay=d),
                    )
                )
        elif name == "book_4_6":
            if len(bodies) != 3:
                raise ProblemError("verify.cases: book_4_6 is defined for three-link robots")
            out.append(
                Case(
                    "book 4.6 (m1, J1 +10 %, m2, J2 -10 %, m3 +10 %, J3 -10 %, "
                    "torque noise 0.5 N m on joint 3, 2-8 s)",
                    Perturbations(
                        bodies={
                            bodies[0]: BodyScaling(mass=1.1, inertia=1.1),
                            bodies[1]: BodyScaling(mass=0.9, inertia=0.9),
                            bodies[2]: BodyScaling(mass=1.1, inertia=0.9),
                        },
                        torque_noise=(TorqueNoise(2.0, 8.0, 0.5, (bodies[2],)),),
                    ),
                )
            )
        elif name == "impulse":
            if reference is None:
                raise ProblemError(
                    "verify.cases: impulse is timed by the reference; online planners have none"
                )
            imp = spec.impulse
            joint = imp.joint or (robot.passive[0] if robot.passive else robot.joint_names[0])
            if joint not in robot.joint_names:
                raise ProblemError(
                    f"verify.impulse.joint: unknown joint '{joint}'; joints are {robot.joint_names}"
                )
            torque = np.zeros(robot.nv)
            torque[robot.v_index(joint)] = imp.torque
            t = reference.t0 + imp.at * reference.duration
            out.append(
                Case(
                    f"impulse {imp.torque:g} N m x {imp.duration * 1e3:g} ms on {joint} at {t:.2f} s",
                    Perturbations(impulses=(Impulse(t, tuple(torque), imp.duration),)),
                )
            )
    return out


def make_controller(name: str, robot: Robot, reference: Trajectory | None, spec: VerifySpec, target=None):
    """A controller of the study by name, configured from the problem's verify section (``target``:
    (frame, (x, y) [m]) of an end-effector task, for ``nmpc_ftsm``)."""
    from . import control

    if name == "tvlqr":
        return control.TVLQR(robot, reference, Q=spec.tvlqr.Q, R=spec.tvlqr.R)
    if name == "pd":
        return control.PDFeedforward(reference, robot.actuated_v, spec.pd.kp, spec.pd.kd)
    if name == "feedforward":
        return control.FeedforwardReplay(reference)
    if name == "collocated_pfl":
        return control.CollocatedPFL(robot, reference, spec.pfl.kp, spec.pfl.kd)
    if name == "noncollocated_pfl":
        return control.NonCollocatedPFL(robot, reference, spec.pfl.kp, spec.pfl.kd)
    if name == "ftsm":
        f = spec.ftsm
        return control.SlidingModeTracker(robot, reference, f.alpha, f.beta, f.p, f.k1, f.k2, f.r)
    if name == "pole_placement":
        from .control.pole_placement import PolePlacement

        return PolePlacement(robot, reference, poles=spec.pole_placement.poles)
    if name == "energy":
        e = spec.energy
        F = None if e.F is None else np.atleast_2d(e.F)
        return control.EnergySwingUp(
            robot,
            alpha1=e.alpha1,
            alpha2=e.alpha2,
            eta=e.eta,
            gamma0=e.gamma0,
            eps=e.eps,
            E0=e.E0,
            F=F,
            eps_q=tuple(e.eps_q),
            eps_E=e.eps_E,
        )
    if name == "nmpc":
        n = spec.nmpc
        return control.NMPC(
            robot,
            reference,
            horizon=n.horizon,
            dt=n.dt,
            substeps=n.substeps,
            Q=n.Q,
            R=n.R,
            solver=n.solver,
            qpsol=n.qpsol,
            rti=n.rti,
            max_iterations=n.max_iterations,
            codegen=n.codegen,
            time_budget=n.time_budget,
        )
    if name == "nmpc_ftsm":
        if target is None:
            raise ProblemError(
                "verify.controllers: nmpc_ftsm needs task.final.end_effector with fixed x, y [m]"
            )
        n, f = spec.nmpc_ftsm, spec.ftsm
        return control.NMPCSlidingMode(
            robot,
            target[1],
            frame=target[0],
            horizon=n.horizon,
            dt=n.dt,
            replan=n.replan,
            end_weight=n.end_weight,
            stage_weight=n.stage_weight,
            velocity_weight=n.velocity_weight,
            R=n.R,
            u_max=n.u_max,
            ftsm={"alpha": f.alpha, "beta": f.beta, "p": f.p, "k1": f.k1, "k2": f.k2, "r": f.r},
        )
    raise ProblemError(f"verify.controllers: unknown controller {name!r}")


@dataclass
class Run:
    controller: str
    case: str
    result: SimulationResult
    scores: Scores
    converged: bool
    """Success (RealAIGym) and a final state error below the tolerance."""
    wall_time: float = math.nan
    """Wall-clock time of the closed-loop simulation [s]."""

    def row(self) -> dict:
        s = self.scores
        return {
            "controller": self.controller,
            "case": self.case,
            "status": self.result.status,
            "success": self.converged,
            "swingup_time": s.swingup_time,
            "final_error": s.final_error,
            "max_abs_u": s.max_abs_u,
            "torque_cost": s.torque_cost,
            "torque_smoothness": s.torque_smoothness,
            "energy": s.energy,
            "realai_score": s.realai_score,
        }


@dataclass
class Study:
    problem: Problem
    robot: Robot
    reference: Trajectory
    runs: list[Run]
    plan: object | None = None

    def table(self) -> list[dict]:
        return [r.row() for r in self.runs]

    def successes(self, controller: str | None = None) -> tuple[int, int]:
        runs = [r for r in self.runs if controller is None or r.controller == controller]
        return sum(r.converged for r in runs), len(runs)


def plan_for_study(problem: Problem):
    """Plan the problem's reference, within ``verify.plan_torque_fraction`` of the limits."""
    from .tasks import plan

    fraction = problem.verify.plan_torque_fraction
    planning = problem
    if fraction < 1.0:
        planning = copy.deepcopy(problem)
        planning._path = problem._path
        for joint in planning.robot.joints.values():
            if joint.effort_limit is not None:
                joint.effort_limit *= fraction
        if planning.robot.all_joints is not None and planning.robot.all_joints.effort_limit is not None:
            planning.robot.all_joints.effort_limit *= fraction
        rw = planning.initial_guess.rewinding
        if rw.max_torque is not None:
            rw.max_torque *= fraction
    return plan(planning)


def run_study(
    problem: Problem,
    *,
    controllers: list[str] | None = None,
    case_sets: list[str] | None = None,
    reference: Trajectory | None = None,
    progress: bool = False,
) -> Study:
    """Plan (unless a reference is given), then simulate every controller in every case."""
    from .tasks import load_robot

    spec = problem.verify
    if case_sets is not None:
        spec = spec.model_copy(update={"cases": case_sets})
    robot = load_robot(problem)
    names = controllers or spec.controllers
    if any(n in ONLINE_CONTROLLERS for n in names):
        if not all(n in ONLINE_CONTROLLERS for n in names):
            raise ProblemError(
                f"verify.controllers: {ONLINE_CONTROLLERS} plan online; study them apart ({names})"
            )
        return _run_online_study(problem, robot, spec, names)
    planned = None
    if reference is None:
        planned = plan_for_study(problem)
        if not planned.solved:
            raise ProblemError(f"verify: the reference could not be planned ({planned.reason})")
        if spec.reference == "rewinding":
            if planned.rewinding is None:
                raise ProblemError("verify.reference: rewinding needs initial_guess type rewinding")
            reference = planned.rewinding.trajectory
        else:
            reference = planned.trajectory
    cases = cases_for(robot, spec, reference)
    duration = spec.duration or reference.duration + 5.0
    x0 = (
        reference.state(reference.t0)[0]
        if spec.reference == "rewinding"
        else _initial_state(problem, robot, reference)
    )
    x_goal = _goal(problem, robot, reference)
    runs: list[Run] = []
    total = len(names) * len(cases)
    bar = _progress(progress, total)
    for name in names:
        controller = make_controller(name, robot, reference, spec)
        for case in cases:
            result, wall = _simulate_case(robot, controller, x0, duration, spec, case)
            s = scores_of(result, robot, x_goal)
            converged = (
                result.ok and s.final_error < spec.success_tolerance and (s.success or s.swingup_time is None)
            )
            runs.append(Run(name, case.name, result, s, bool(converged), wall))
            if bar is not None:
                bar.advance(bar.task_ids[0])
    if bar is not None:
        bar.stop()
    return Study(problem, robot, reference, runs, planned)


def _simulate_case(robot: Robot, controller, x0, duration: float, spec: VerifySpec, case: Case):
    """One closed-loop run of a study and its wall-clock time [s]."""
    started = time.perf_counter()
    result = simulate(
        robot,
        controller,
        x0,
        duration,
        plant_dt=spec.plant_dt,
        control_dt=spec.control_dt,
        perturbations=case.perturbations,
        seed=spec.seed,
    )
    return result, time.perf_counter() - started


ONLINE_CONTROLLERS = ("nmpc_ftsm",)
"""Controllers that plan online toward the task's end point: no reference is planned first."""


def _run_online_study(problem: Problem, robot: Robot, spec: VerifySpec, names: list[str]) -> Study:
    """Every online controller in every case from task.initial; final_error is the end-point
    distance [m] at the end, success that it is below ``verify.success_tolerance``."""
    import dataclasses

    from .tasks import build_ocp

    task = build_ocp(problem, robot)
    if task.end_effector is None:
        raise ProblemError(f"verify.controllers: {names} need task.final.end_effector with fixed x and y [m]")
    x0 = task.x0_guess.copy()
    duration = spec.duration or 15.0
    runs: list[Run] = []
    for name in names:
        controller = make_controller(name, robot, None, spec, target=task.end_effector)
        for case in cases_for(robot, spec, None):
            result, wall = _simulate_case(robot, controller, x0, duration, spec, case)
            end = robot.frame_placement_numeric(result.x[-1][: robot.nq], task.end_effector[0])[0][:2]
            error = float(np.linalg.norm(end - task.end_effector[1]))
            s = dataclasses.replace(scores_of(result, robot, None), final_error=error)
            converged = bool(result.ok and error < spec.success_tolerance)
            runs.append(Run(name, case.name, result, s, converged, wall))
    return Study(problem, robot, None, runs, None)


def _initial_state(problem: Problem, robot: Robot, reference: Trajectory) -> np.ndarray:
    from .tasks import build_ocp

    task = build_ocp(problem, robot)
    x0 = task.x0_guess.copy()
    fixed = [e.value is not None for e in task.initial]
    return np.where(fixed, x0, reference.state(reference.t0)[0])


def _goal(problem: Problem, robot: Robot, reference: Trajectory) -> np.ndarray:
    x = reference.state(reference.tf)[0].copy()
    x[: robot.nq] = (x[: robot.nq] + math.pi) % (2 * math.pi) - math.pi
    if problem.verify.reference == "rewinding":
        x[: robot.nq] = np.round(x[: robot.nq], 1)  # the rewound trajectory ends epsilon from the equilibrium
        x[robot.nq :] = 0.0
    return x


def _progress(enabled: bool, total: int):
    import sys

    if not enabled or not sys.stderr.isatty():
        return None
    from rich.progress import Progress

    bar = Progress(transient=True)
    bar.add_task("closed-loop runs", total=total)
    bar.start()
    return bar
