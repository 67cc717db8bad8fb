"""Seed 003's mode P: moving a braked passive joint through the dynamic coupling, and the
first-order curves that the seed plans on.

With the brake released, the passive joints' rows of the equations of motion (no actuation on
them) are a second-order nonholonomic constraint, M_pp q_p'' + M_pa q_a'' + c_p(q, v) = 0 (c_p
the velocity terms, with gravity, springs and damping where the robot has them). Dropping the
velocity terms' effect on the passive generalized momentum (the seed's small-sensitivity
argument) leaves the first-order relation M_pp q_p' + M_pa q_a' = 0: for a given passive motion,
the active joints move along an integral curve that depends on the configuration alone
(:func:`first_order_curve`). :func:`exact_response` integrates the full constraint instead, for
a prescribed passive profile from rest, so that the two can be compared.

For the seed's gravity-free arm (joint 1 active, joint 2 passive), the first-order relation is
q1' = -(m2 lc2^2 + I2) / (m2 lc2^2 + m2 l1 lc2 cos q2 + I2) q2'. The exact constraint of a
gravity-free, undamped arm is invariant under a change of time scale (every term is quadratic in
1/duration), so its departure from the first-order curve does not shrink with speed: it depends
on the profile's shape alone (tests/test_brakes.py has the figures).

One passive joint is released at a time; the other joints follow its row alone, so a robot
with further passive joints must have them braked (``robot.locked(...)``) or they are moved as
if actuated. Where several joints share the motion, their velocities are the least-norm ones
(``numpy.linalg.lstsq``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import InputError
from ..robot import Robot


def _split(robot: Robot, passive: str) -> tuple[int, np.ndarray]:
    if passive not in robot.passive:
        raise InputError(
            f"joint '{passive}' is not a passive joint of '{robot.name}' (passive: {robot.passive})"
        )
    p = robot.v_index(passive)
    return p, np.array([i for i in range(robot.nv) if i != p])


def first_order_curve(robot: Robot, passive: str, q_start, passive_values) -> np.ndarray:
    """The configurations (len(passive_values), nq) [rad] reached along the first-order curve
    from ``q_start`` as the passive joint moves to each of ``passive_values`` [rad] in turn
    (DOP853, rtol 1e-12): the other joints follow M_pp dq_p + M_po dq_o = 0 (least-norm)."""
    p, others = _split(robot, passive)
    q_start = np.asarray(q_start, dtype=float)

    def rate(qp, y):
        q = np.empty(robot.nq)
        q[p], q[others] = qp, y
        M = robot.mass_matrix_numeric(q)
        return -np.linalg.lstsq(M[[p]][:, others], M[[p], p], rcond=None)[0]

    values = np.atleast_1d(np.asarray(passive_values, dtype=float))
    grid = np.concatenate([[q_start[p]], values])
    out, y = [], q_start[others]
    for a, b in zip(grid[:-1], grid[1:], strict=True):
        if b != a:
            y = solve_ivp(rate, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
        q = np.empty(robot.nq)
        q[p], q[others] = b, y
        out.append(q)
    return np.array(out)


def quintic(distance: float, duration: float) -> Callable[[float], tuple[float, float, float]]:
    """A rest-to-rest profile over ``distance`` [rad] in ``duration`` [s]: t -> (q, v, a)."""

    def profile(t: float) -> tuple[float, float, float]:
        s = min(max(t / duration, 0.0), 1.0)
        return (
            distance * (10 * s**3 - 15 * s**4 + 6 * s**5),
            distance * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration,
            distance * (60 * s - 180 * s**2 + 120 * s**3) / duration**2,
        )

    return profile


def exact_response(
    robot: Robot,
    passive: str,
    q_start,
    profile: Callable[[float], tuple[float, float, float]],
    duration: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The other joints' motion when the passive joint follows ``profile`` (t -> offset from
    its start, its velocity and acceleration) from rest at ``q_start``, under the full passive
    row of the dynamics (``pin.rnea`` for the velocity, gravity and passive-force terms):
    (q, v) at t = duration [rad, rad/s]."""
    p, others = _split(robot, passive)
    q_start = np.asarray(q_start, dtype=float)

    def f(t, y):
        dq, dv, da = profile(t)
        q, v = np.empty(robot.nq), np.empty(robot.nv)
        q[p], q[others] = q_start[p] + dq, y[: len(others)]
        v[p], v[others] = dv, y[len(others) :]
        M = robot.mass_matrix_numeric(q)
        bias = robot.inverse_dynamics_numeric(q, v, np.zeros(robot.nv)) - robot.passive_torque_numeric(q, v)
        a_others = np.linalg.lstsq(M[[p]][:, others], -(M[p, p] * da + bias[[p]]), rcond=None)[0]
        return np.concatenate([v[others], a_others])

    y0 = np.concatenate([q_start[others], np.zeros(len(others))])
    y = solve_ivp(f, (0.0, duration), y0, method="DOP853", rtol=1e-11, atol=1e-12).y[:, -1]
    dq, dv, _ = profile(duration)
    q, v = np.empty(robot.nq), np.empty(robot.nv)
    q[p], q[others] = q_start[p] + dq, y[: len(others)]
    v[p], v[others] = dv, y[len(others) :]
    return q, v
