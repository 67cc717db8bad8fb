"""Book 3.3 and 3.4's vertical arms (issue 14, item 1): the UTGR and the four-link arm as built-in
robots, checked against the book's own constants and gains, and ``serial_chain``'s vertical
n-link arms with any one passive joint against an independent formulation."""

from __future__ import annotations

import numpy as np
import pytest

from planner import robots
from planner.control.lqr import linearization, lqr_gain
from planner.robot import Robot
from planner.robots import BUILTIN, Link, serial_chain

# Book (3.152)'s printed UTGR gain, with the sign typo of K[1, 3] mended (printed +87.6154; the
# digest's check): tau = -K x, x = [q1, q2, q3, q1', q2', q3'], Q = I6, R = I2.
UTGR_K = np.array(
    [
        [-436.6618, -169.9226, -51.5224, -111.4562, -50.6082, -17.0817],
        [-341.8794, -149.3111, -38.0969, -87.6154, -41.2934, -12.8450],
    ]
)
# Book (3.212)'s gains of section 3.4 (Q = I4, R = 0.5): case 1 (joint 1 passive, joints 3 and 4
# folded straight: a reduced Acrobot, x = [q1, q2, q1', q2']), case 2 (joint 3 passive, joints 2
# and 4 folded: a reduced Pendubot, x = [q1, q3, q1', q3']).
FOUR_LINK_K = {
    "book_four_link_passive1": (["joint3", "joint4"], [-631.179, -313.731, -183.149, -104.573]),
    "book_four_link_passive3": (["joint2", "joint4"], [-337.011, -337.034, -128.512, -82.206]),
}
# The composite links the book prints for the reduced models (m, L, Lc, I of composite links 1
# and 2): the gains above are not theirs.
COMPOSITE = {
    "book_four_link_passive1": ((1.250, 0.34, 0.17, 0.0121), (8.968, 1.33, 0.665, 1.3220), 1),
    "book_four_link_passive3": ((6.936, 0.63, 0.315, 0.2294), (3.282, 1.06, 0.530, 0.3073), 2),
}


def _gain(robot: Robot, R: float | np.ndarray) -> np.ndarray:
    A, B = (np.asarray(m) for m in linearization(robot)(np.zeros(robot.nx), np.zeros(robot.nu)))
    return lqr_gain(A, B, np.eye(robot.nx), np.atleast_2d(R) * np.eye(robot.nu))[0]


def _chain(links, passive, gravity: float, name: str = "arm") -> Robot:
    urdf = serial_chain(
        len(links),
        [k[0] for k in links],
        [k[1] for k in links],
        [k[2] for k in links],
        [k[3] for k in links],
        passive=passive,
        name=name,
    )
    return Robot.from_urdf(urdf, gravity=gravity)


def test_book_3_3_utgr_reproduces_its_energy_and_lqr_gain():
    """Table 3.3 at g = 9.8: E0 = 47.9783 J upright (ours 47.97835, printed 47.9783), and the LQR
    gain of Q = I6, R = I2 at upright matches the printed one (sign typo mended) within 0.06 %
    in every entry (ours differ by 0.01 % in row 1, 0.05 % in row 2: the book's rounding).
    Damaged: the gain as printed (+87.6154) is 200 % off in that entry, and link 2's mass 5 %
    heavier moves the gain by 2.6 %."""
    robot = robots.load("book_utgr")
    assert robot.actuated == ["joint2", "joint3"]
    assert robot.energy(np.zeros(3), np.zeros(3)) == pytest.approx(47.9783, abs=1e-4)
    K = _gain(robot, 1.0)
    np.testing.assert_allclose(K, UTGR_K, rtol=6e-4)
    printed = UTGR_K.copy()
    printed[1, 3] = -printed[1, 3]
    assert abs(K[1, 3] / printed[1, 3] - 1) > 1.9
    heavy = [
        Link(k.mass * (1.05 if i == 1 else 1), k.length, k.com, k.inertia)
        for i, k in enumerate(BUILTIN["book_utgr"].links)
    ]
    damaged = _gain(_chain([(k.mass, k.length, k.com, k.inertia) for k in heavy], [1], 9.8), 1.0)
    assert np.max(np.abs(damaged / UTGR_K - 1)) > 0.02


@pytest.mark.parametrize("name", sorted(FOUR_LINK_K))
def test_book_3_4_gains_are_the_locked_four_link_arms(name):
    """Table 3.4 at g = 9.81: the printed LQR gain of each case (Q = I4, R = 0.5) is that of the
    full four-link model with the folded joints locked straight (``Robot.locked``), within
    0.07 % (ours: 0.04-0.07 % in case 1, 0.01 % in case 2), and not that of the composite links
    the book prints (96-176 % off in case 1, 12-15 % in case 2). E0 upright is 63.6158 J (printed
    63.63 J, 0.02 % above: not the book's rounding of Table 3.4)."""
    robot = robots.load(name)
    assert robot.energy(np.zeros(4), np.zeros(4)) == pytest.approx(63.6158, abs=1e-4)
    folded, printed = FOUR_LINK_K[name]
    reduced = robot.locked(folded)
    assert reduced.nq == 2 and len(reduced.passive_v) == 1
    np.testing.assert_allclose(_gain(reduced, 0.5), [printed], rtol=7e-4)
    link1, link2, passive = COMPOSITE[name]
    composite = _gain(_chain([link1, link2], [passive], 9.81), 0.5)
    assert np.min(np.abs(composite / np.array([printed]) - 1)) > 0.1


def _independent_mass_and_potential(links, q: np.ndarray, g: float) -> tuple[np.ndarray, float]:
    """M(q) and P(q) of a vertical serial chain written out by hand: absolute angles
    theta_i = q1 + .. + qi from the upward vertical, link i's COM at p_i + Lc_i (sin, cos)(theta_i)
    in the (x, z) plane, M = sum_i m_i Jc_i^T Jc_i + J_i a_i a_i^T with a_i = dtheta_i/dq."""
    n = len(links)
    theta = np.cumsum(q)
    M, P = np.zeros((n, n)), 0.0
    for i, (m, _L, Lc, J) in enumerate(links):
        # d(com_i)/dq_k for k <= i: the links k..i-1 whole, link i to its COM
        Jc = np.zeros((2, n))
        for k in range(i + 1):
            for j in range(k, i):
                Jc[:, k] += links[j][1] * np.array([np.cos(theta[j]), -np.sin(theta[j])])
            Jc[:, k] += Lc * np.array([np.cos(theta[i]), -np.sin(theta[i])])
        a = (np.arange(n) <= i).astype(float)
        M += m * Jc.T @ Jc + J * np.outer(a, a)
        z = sum(links[j][1] * np.cos(theta[j]) for j in range(i)) + Lc * np.cos(theta[i])
        P += m * g * z
    return M, P


@pytest.mark.parametrize("passive", [1, 2, 3, 4, 5])
def test_serial_chain_makes_any_vertical_n_link_arm_with_any_one_passive_joint(passive):
    """A five-link vertical arm (unequal links) with joint ``passive`` unactuated: the actuated
    joints are the other four, and the mass matrix and potential match the hand-written
    formulation above at 20 random configurations (1e-12 relative). Damaged: the same formulas
    with link 3's COM moved 1 mm disagree with the robot by more than 1e-5."""
    links = [
        (1.0, 0.4, 0.2, 0.02),
        (2.5, 0.3, 0.1, 0.03),
        (0.7, 0.6, 0.35, 0.025),
        (1.4, 0.5, 0.2, 0.04),
        (0.3, 0.2, 0.1, 0.001),
    ]
    robot = _chain(links, [passive], 9.81)
    assert robot.actuated == [f"joint{k}" for k in range(1, 6) if k != passive]
    assert robot.passive_v.tolist() == [passive - 1]
    moved = [*links[:2], (0.7, 0.6, 0.351, 0.025), *links[3:]]
    rng = np.random.default_rng(passive)
    for q in rng.uniform(-np.pi, np.pi, (20, 5)):
        M, P = _independent_mass_and_potential(links, q, 9.81)
        np.testing.assert_allclose(robot.mass_matrix_numeric(q), M, rtol=1e-12, atol=1e-12)
        assert robot.energy(q, np.zeros(5)) == pytest.approx(P, rel=1e-12, abs=1e-12)
        M_moved, P_moved = _independent_mass_and_potential(moved, q, 9.81)
        assert np.max(np.abs(robot.mass_matrix_numeric(q) - M_moved)) > 1e-5
        assert abs(robot.energy(q, np.zeros(5)) - P_moved) > 1e-5
