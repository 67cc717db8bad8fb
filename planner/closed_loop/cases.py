"""The named case sets of a closed-loop study (``verify.cases``), each a list of perturbations.

- ``nominal``;
- ``book_3_2``: the book's 3.2 test: m1, J1 +10 %, m2, J2 -10 %, uniform measurement noise of
  peak 0.1 rad on q and 0.3 rad/s on v, extra viscous friction 0.0002 and 0.002 N m s/rad;
- ``book_3_2_parts``: the same effects one group at a time (parameters; parameters and
  friction; noise alone);
- ``params_10`` / ``params_20``: every body's mass and every body's inertia, every spring's
  stiffness and every rotor's inertia (armature) scaled by +-10 % / +-20 % one at a time (those
  that are not zero), and all of them together;
- ``delays``: control delays of 1 to 5 samples;
- ``impulse``: a torque pulse on a (passive) joint in the middle of the reference;
- ``book_4_6`` (three-link arms): masses and inertias off by 10 % in mixed directions and
  uniform torque noise of peak 0.5 N m on the last joint from 2 s to 8 s;
- ``{monte_carlo: {samples, seed, params, noise, delay}}``: random cases (:func:`monte_carlo`),
  their success rate reported with its 95 % Wilson interval (:func:`success_rates`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ProblemError
from ..problem import MonteCarloBody, MonteCarloSpec, VerifySpec
from ..robot import Robot
from ..sim import BodyScaling, Impulse, JointScaling, MeasurementNoise, Perturbations, TorqueNoise
from ..trajectory import Trajectory


@dataclass
class Case:
    name: str
    perturbations: Perturbations = field(default_factory=Perturbations)
    seed: int | None = None
    """the seed of this run's noise (None: the study's ``verify.seed``)"""


MONTE_CARLO = "monte carlo"
"""The name prefix of the Monte-Carlo cases."""


def _links(robot: Robot, n: int, name: str) -> list[str]:
    bodies = robot.joint_names
    if len(bodies) != n:
        raise ProblemError(f"verify.cases: {name} is defined for {'two' if n == 2 else 'three'}-link robots")
    return bodies


def _book_3_2_scaling(bodies: list[str]) -> dict[str, BodyScaling]:
    return {bodies[0]: BodyScaling(mass=1.1, inertia=1.1), bodies[1]: BodyScaling(mass=0.9, inertia=0.9)}


_BOOK_3_2_NOISE = MeasurementNoise("uniform", q=0.1, v=0.3)


def _book_3_2_friction(bodies: list[str]) -> dict[str, float]:
    return {bodies[0]: 0.0002, bodies[1]: 0.002}


def _nominal(robot, spec, reference) -> list[Case]:
    return [Case("nominal")]


def _book_3_2(robot, spec, reference) -> list[Case]:
    bodies = _links(robot, 2, "book_3_2")
    perturbations = Perturbations(
        bodies=_book_3_2_scaling(bodies),
        measurement_noise=_BOOK_3_2_NOISE,
        extra_damping=_book_3_2_friction(bodies),
    )
    return [Case("book 3.2 (m1, J1 +10 %, m2, J2 -10 %, noise, friction)", perturbations)]


def _book_3_2_parts(robot, spec, reference) -> list[Case]:
    bodies = _links(robot, 2, "book_3_2_parts")
    scaled = _book_3_2_scaling(bodies)
    return [
        Case("book 3.2 parameters only", Perturbations(bodies=scaled)),
        Case(
            "book 3.2 parameters and friction",
            Perturbations(bodies=scaled, extra_damping=_book_3_2_friction(bodies)),
        ),
        Case("book 3.2 noise only", Perturbations(measurement_noise=_BOOK_3_2_NOISE)),
    ]


def _params(pct: int) -> Callable[..., list[Case]]:
    def cases(robot, spec, reference) -> list[Case]:
        """Each body's mass and inertia, each spring's stiffness and each rotor's inertia alone
        (where they are not zero: scaling a massless body or a missing spring changes nothing),
        then all of them at once."""
        bodies, out = robot.joint_names, []
        model, p = robot.model, robot.passive_parameters()
        inertias = {b: model.inertias[model.getJointId(b)] for b in bodies}
        sprung = [j for j, k in zip(bodies, p["stiffness"], strict=True) if k > 0]
        rotors = [j for j, a in zip(bodies, p["armature"], strict=True) if a > 0]
        for sign in (+1, -1):
            s = 1 + sign * pct / 100
            for body in bodies:
                if inertias[body].mass > 0:
                    out.append(
                        Case(
                            f"{body} mass {sign * pct:+d} %",
                            Perturbations(bodies={body: BodyScaling(mass=s)}),
                        )
                    )
                if np.any(inertias[body].inertia != 0):
                    out.append(
                        Case(
                            f"{body} inertia {sign * pct:+d} %",
                            Perturbations(bodies={body: BodyScaling(inertia=s)}),
                        )
                    )
            for joint in sprung:
                out.append(
                    Case(
                        f"{joint} stiffness {sign * pct:+d} %",
                        Perturbations(joints={joint: JointScaling(stiffness=s)}),
                    )
                )
            for joint in rotors:
                out.append(
                    Case(
                        f"{joint} rotor inertia {sign * pct:+d} %",
                        Perturbations(joints={joint: JointScaling(armature=s)}),
                    )
                )
            every = Perturbations(
                bodies={b: BodyScaling(mass=s, inertia=s) for b in bodies},
                joints={
                    j: JointScaling(stiffness=s if j in sprung else 1.0, armature=s if j in rotors else 1.0)
                    for j in bodies
                    if j in sprung or j in rotors
                },
            )
            what = "masses and inertias" + (", springs and rotors" if sprung or rotors else "")
            out.append(Case(f"all {what} {sign * pct:+d} %", every))
        return out

    return cases


def _delays(robot, spec, reference) -> list[Case]:
    return [
        Case(
            f"delay {d} sample{'s' if d > 1 else ''} ({d * spec.control_dt * 1e3:g} ms)",
            Perturbations(delay=d),
        )
        for d in range(1, 6)
    ]


def _book_4_6(robot, spec, reference) -> list[Case]:
    bodies = _links(robot, 3, "book_4_6")
    perturbations = Perturbations(
        bodies={
            bodies[0]: BodyScaling(mass=1.1, inertia=1.1),
            bodies[1]: BodyScaling(mass=0.9, inertia=0.9),
            bodies[2]: BodyScaling(mass=1.1, inertia=0.9),
        },
        torque_noise=(TorqueNoise(2.0, 8.0, 0.5, (bodies[2],)),),
    )
    name = "book 4.6 (m1, J1 +10 %, m2, J2 -10 %, m3 +10 %, J3 -10 %, torque noise 0.5 N m on joint 3, 2-8 s)"
    return [Case(name, perturbations)]


def _impulse(robot, spec, reference) -> list[Case]:
    if reference is None:
        raise ProblemError("verify.cases: impulse is timed by the reference; online planners have none")
    imp = spec.impulse
    joint = imp.joint or (robot.passive[0] if robot.passive else robot.joint_names[0])
    if joint not in robot.joint_names:
        raise ProblemError(f"verify.impulse.joint: unknown joint '{joint}'; joints are {robot.joint_names}")
    torque = np.zeros(robot.nv)
    torque[robot.v_index(joint)] = imp.torque
    t = reference.t0 + imp.at * reference.duration
    return [
        Case(
            f"impulse {imp.torque:g} N m x {imp.duration * 1e3:g} ms on {joint} at {t:.2f} s",
            Perturbations(impulses=(Impulse(t, tuple(torque), imp.duration),)),
        )
    ]


CASE_SETS: dict[str, Callable[[Robot, VerifySpec, Trajectory | None], list[Case]]] = {
    "nominal": _nominal,
    "book_3_2": _book_3_2,
    "book_3_2_parts": _book_3_2_parts,
    "params_10": _params(10),
    "params_20": _params(20),
    "delays": _delays,
    "book_4_6": _book_4_6,
    "impulse": _impulse,
}
"""Case-set name -> its cases (a new set is one function and one line here)."""


def noise_seed(seed: int, i: int) -> int:
    """The noise seed of Monte-Carlo run ``i`` of ``seed``: numpy's ``SeedSequence((seed, i))``
    hashed to 32 bits, so the runs of two seeds draw other noise (``seed + i`` made seed 1's run
    2 seed 2's run 1)."""
    return int(np.random.SeedSequence((seed, i)).generate_state(1)[0])


def monte_carlo(robot: Robot, mc: MonteCarloBody) -> list[Case]:
    """``mc.samples`` random cases, drawn from ``numpy.random.default_rng(mc.seed)``: every body
    with mass gets a mass and an inertia factor, every spring a stiffness factor and every rotor an
    armature factor, each uniform in [1 - p, 1 + p] (p = ``mc.params`` %, independently); a delay
    uniform in 0 ... ``mc.delay``; uniform measurement noise of peaks ``mc.noise`` with the seed
    :func:`noise_seed` ``(mc.seed, i)`` for run i. The same seed gives the same cases."""
    rng = np.random.default_rng(mc.seed)
    model, p = robot.model, robot.passive_parameters()
    bodies = [b for b in robot.joint_names if model.inertias[model.getJointId(b)].mass > 0]
    sprung = [j for j, k in zip(robot.joint_names, p["stiffness"], strict=True) if k > 0]
    rotors = [j for j, a in zip(robot.joint_names, p["armature"], strict=True) if a > 0]
    half = float(mc.params) / 100
    noise = None
    if mc.noise.q > 0 or mc.noise.v > 0:
        noise = MeasurementNoise("uniform", q=float(mc.noise.q), v=float(mc.noise.v))
    out = []
    for i in range(mc.samples):
        draw = lambda: float(1 + rng.uniform(-half, half))  # noqa: E731
        scaled = {b: BodyScaling(mass=draw(), inertia=draw()) for b in bodies}
        joints = {
            j: JointScaling(stiffness=draw() if j in sprung else 1.0, armature=draw() if j in rotors else 1.0)
            for j in robot.joint_names
            if j in sprung or j in rotors
        }
        delay = int(rng.integers(0, mc.delay + 1))
        perturbations = Perturbations(bodies=scaled, joints=joints, measurement_noise=noise, delay=delay)
        name = f"{MONTE_CARLO} {i + 1}/{mc.samples} (seed {mc.seed}, +-{mc.params:g} %, delay {delay})"
        out.append(Case(name, perturbations, seed=noise_seed(mc.seed, i)))
    return out


def success_rates(runs, level: float = 0.95) -> dict[str, tuple[int, int, float, float]]:
    """Per controller, of its Monte-Carlo runs: (successes, runs, and the ``level`` Wilson score
    interval of the success rate), from ``scipy.stats.binomtest``."""
    from scipy.stats import binomtest

    out = {}
    for name in dict.fromkeys(r.controller for r in runs):
        mine = [r for r in runs if r.controller == name and r.case.startswith(MONTE_CARLO)]
        if not mine:
            continue
        k, n = sum(bool(r.converged) for r in mine), len(mine)
        ci = binomtest(k, n).proportion_ci(confidence_level=level, method="wilson")
        out[name] = (k, n, float(ci.low), float(ci.high))
    return out


def cases_for(robot: Robot, spec: VerifySpec, reference: Trajectory | None) -> list[Case]:
    """The named case sets of a study, expanded."""
    out: list[Case] = []
    for name in spec.cases:
        if isinstance(name, MonteCarloSpec):
            out += monte_carlo(robot, name.monte_carlo)
            continue
        if name not in CASE_SETS:
            raise ProblemError(f"verify.cases: unknown case set {name!r}; expected one of {list(CASE_SETS)}")
        out += CASE_SETS[name](robot, spec, reference)
    return out
