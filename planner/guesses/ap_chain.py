"""Seed 003's A/P chain as the initial guess of an OCP with brake phases.

The chain (:func:`planner.methods.ap_chain.search_chain`) is searched among the scene's
obstacles, keeping ``initial_guess.ap_chain.clearance`` x ``scene.margin`` (the planner's own
signed distances), within the path's position bounds and pi beyond the start's and the goal's
angles. Where ``task.modes`` gives the phases, the chain has exactly those segments; otherwise
the search chooses them and the provider returns them as ``task.modes``, so that the OCP is
solved with one phase per segment (each of free duration; :mod:`planner.tasks.brakes`).

The guess traverses each segment in its share of the horizon guess with a quintic time law
(every joint at rest where a segment starts and ends, where the brakes switch), at zero torque
and with the brakes held in A segments. The horizon guess: per segment, the rigid bang-bang time
2 sqrt(L M_11 / tau_max) of its joint-space length L (M_11 at the segment's start).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import PlanningError, ProblemError
from ..methods.ap_chain import Chain, search_chain
from ..ocp.guess import Guess
from ..tasks import TaskOCP
from ..tasks.obstacles import scene_of
from .base import GuessRequest, Provided
from .free_path import _Free


def _sequence(modes: dict[str, list[str]], braked: list[str]) -> list[str]:
    """task.modes as the chain's segment modes: ``A``, or the one passive joint released."""
    count = len(next(iter(modes.values())))
    out = []
    for k in range(count):
        released = [j for j in braked if modes.get(j, ["A"] * count)[k] == "P"]
        if len(released) > 1:
            raise ProblemError(
                f"initial_guess ap_chain: phase {k + 1} of task.modes releases {released}; an A/P chain "
                "releases one brake at a time"
            )
        out.append(released[0] if released else "A")
    return out


def chain_guess(task: TaskOCP, chain: Chain) -> Guess:
    """The chain as a guess (see the module docstring)."""
    robot, ocp = task.robot, task.ocp
    nq, nb = robot.nq, task.brakes.count
    u_max = float(np.min(np.abs(task.u_bounds[1]))) if np.all(np.isfinite(task.u_bounds[1])) else 1.0
    times = []
    for seg in chain.segments:
        m11 = float(robot.mass_matrix_numeric(seg.path[0])[0, 0])
        times.append(max(2.0 * math.sqrt(max(seg.length, 1e-6) * m11 / max(u_max, 1e-9)), 1e-2))
    T = float(ocp.T) if ocp.T is not None else float(np.clip(sum(times), *ocp.T_bounds))
    share = T / len(chain.segments)  # the phases start as equal runs of the mesh
    arcs = [np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(s.path, axis=0), axis=1))] for s in chain.segments]

    def state(t):
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, T)
        k = np.minimum((t / share).astype(int), len(chain.segments) - 1)
        out = np.zeros((len(t), 2 * nq))
        for i, (ti, ki) in enumerate(zip(t, k, strict=True)):
            seg, arc = chain.segments[ki], arcs[ki]
            s = min(max(ti / share - ki, 0.0), 1.0)
            sigma, dsigma = 10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / share
            a = sigma * arc[-1]
            out[i, :nq] = [np.interp(a, arc, w) for w in seg.path.T]
            j = int(np.clip(np.searchsorted(arc, a, side="right") - 1, 0, len(arc) - 2))
            direction = (seg.path[j + 1] - seg.path[j]) / max(arc[j + 1] - arc[j], 1e-12)
            out[i, nq:] = direction * arc[-1] * dsigma
        return out

    def control(t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.minimum((np.clip(t, 0.0, T) / share).astype(int), len(chain.segments) - 1)
        u = np.zeros((len(t), ocp.nu))
        held = np.array([chain.segments[ki].mode == "A" for ki in k])
        u[held, task.nu + nb : task.nu + 2 * nb] = 1.0  # the holds (clipped to 0 where not phased)
        return u

    return Guess(state, control, T, "ap_chain", {"segments": chain.modes, "events": chain.events})


def provide(request: GuessRequest) -> Provided:
    """The A/P chain's guess, and its modes where ``task.modes`` does not give them.

    Raises:
        ProblemError: no brakes, a passive joint without one, or a start or goal nearer the scene
            than the chain's clearance.
        PlanningError: no chain reaches the goal.
    """
    problem, task = request.problem, request.task
    robot = task.robot
    if task.brakes is None or sorted(task.brakes.joints) != sorted(robot.passive):
        raise ProblemError(
            f"initial_guess ap_chain: every passive joint needs a brake (robot.joints.<j>.brake_torque); "
            f"passive {robot.passive}, braked {[] if task.brakes is None else task.brakes.joints}"
        )
    spec = problem.initial_guess.ap_chain
    nq = robot.nq
    start, goal = task.x0_guess[:nq], task.xT_guess[:nq]
    lower = np.maximum(task.x_bounds[0][:nq], np.minimum(start, goal) - np.pi)
    upper = np.minimum(task.x_bounds[1][:nq], np.maximum(start, goal) + np.pi)
    scene = scene_of(problem, robot)
    if scene is None:

        def free(q):
            return np.ones(len(np.atleast_2d(q)), dtype=bool)

    else:
        test = _Free(request, scene)
        required = float(spec.clearance) * float(problem.scene.margin)

        def free(q):
            return test.clearance(np.atleast_2d(q)) >= required

        for label, gap in zip(("initial", "final"), test.clearance(np.vstack([start, goal])), strict=True):
            if gap < required:  # the boundary check asks for 1 x scene.margin, the chain for more
                raise ProblemError(
                    f"initial_guess ap_chain: the {label} configuration keeps {gap * 1e3:.1f} mm from the "
                    f"scene, less than the chain's clearance {float(spec.clearance):g} x scene.margin = "
                    f"{required * 1e3:.1f} mm; lower initial_guess.ap_chain.clearance (at least 1) or move "
                    f"the {label} state"
                )

    given = problem.task.modes
    sequence = _sequence(given, task.brakes.joints) if given else None
    request.log(
        f"A/P chain: searching, step {spec.step:g} deg{'' if sequence is None else f', modes {sequence}'} ..."
    )
    chain = search_chain(
        robot,
        task.brakes.joints,
        start,
        goal,
        free,
        step=math.radians(float(spec.step)),
        switch_cost=float(spec.switch_cost),
        lower=lower,
        upper=upper,
        sequence=sequence,
        max_expansions=int(spec.max_expansions),
    )
    if chain is None:
        raise PlanningError(
            "A/P chain: no chain of brake modes reaches the goal without collision "
            f"(step {spec.step:g} deg, clearance {spec.clearance:g} x scene.margin"
            f"{'' if sequence is None else f', modes {sequence}'})"
        )
    request.log(f"  segments {chain.modes}, {chain.events} brake events, {chain.expanded} states")
    record = {"ap_chain": {"segments": chain.modes, "events": chain.events, "expanded": chain.expanded}}
    modes = None if given else chain.task_modes(task.brakes.joints)
    return Provided([chain_guess(task, chain)], modes=modes, record=record)
