"""Seed 003's mode P (issue 13, item 3): the first-order integral curves of the braked arm and
how far the exact dynamics depart from them.

Claims:
- moving q2 from 0 to 30, 45, 60, 90 and 120 deg moves q1 by -18.15, -27.88, -38.49, -64.20 and
  -101.11 deg along the first-order curve (digest, seed 003, as printed: 2 decimals), from the
  planner's Pinocchio mass matrix and, independently, from the digest's closed form by quadrature;
- the exact passive-joint dynamics of the gravity-free arm do not approach the curve as the motion
  slows: for a quintic 90 deg move of q2 from rest to rest, q1 ends at -56.33 deg whatever the
  duration (0.25 to 16 s agree to 1e-6 deg), 7.87 deg short of the curve's -64.20, and still
  moving (its speed times the duration is the same, 0.343 rad).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from planner.errors import InputError
from planner.methods.brakes import exact_response, first_order_curve, quintic
from planner.robots import load

PRINTED = {30: -18.15, 45: -27.88, 60: -38.49, 90: -64.20, 120: -101.11}
M2, L1, LC2, I2 = 0.932, 0.262, 0.237, 0.0322
"""seed 003, Table 1 (link 2's mass, link 1's length, link 2's COM distance and inertia)."""


def test_first_order_curve_reproduces_the_printed_angles():
    """Claim: the printed q1 displacements, to their 2 decimals, from Pinocchio's M(q) and from the
    closed form (quadrature of -(m2 lc2^2 + I2) / (m2 lc2^2 + m2 l1 lc2 cos q2 + I2)); a damaged
    arm (I2 10 % larger in the closed form) misses them by more than 0.01 deg."""
    arm = load("seed003_arm")
    q2 = np.radians(list(PRINTED))
    curve = first_order_curve(arm, "joint2", [0.0, 0.0], q2)
    np.testing.assert_allclose(curve[:, 1], q2, atol=1e-12)
    ours = np.degrees(curve[:, 0])

    def closed_form(end, inertia=I2):
        return -np.degrees(
            quad(
                lambda q: (M2 * LC2**2 + inertia) / (M2 * LC2**2 + M2 * L1 * LC2 * np.cos(q) + inertia),
                0,
                end,
            )[0]
        )

    for (degrees, printed), value, end in zip(PRINTED.items(), ours, q2, strict=True):
        assert round(value, 2) == pytest.approx(printed, abs=1e-9), degrees
        assert round(closed_form(end), 2) == pytest.approx(printed, abs=1e-9), degrees
        assert value == pytest.approx(closed_form(end), abs=1e-8)
    damaged = [closed_form(end, 1.1 * I2) for end in q2]
    assert max(abs(d - p) for d, p in zip(damaged, PRINTED.values(), strict=True)) > 0.01


def test_exact_dynamics_depart_from_the_curve_at_every_speed():
    """Claim: under the full passive row (rnea), a quintic 90 deg move of q2 ends with q1 at
    -56.33 deg for every duration from 0.25 to 16 s (to 1e-6 deg), 7.87 deg from the first-order
    curve, with q1' x duration = 0.343 rad at the end (not at rest); a cosine profile ends
    elsewhere (-57.77 deg): the departure depends on the profile's shape, not on its speed."""
    arm = load("seed003_arm")
    ends = []
    for duration in (0.25, 1.0, 4.0, 16.0):
        q, v = exact_response(arm, "joint2", [0.0, 0.0], quintic(np.pi / 2, duration), duration)
        assert q[1] == pytest.approx(np.pi / 2, abs=1e-12) and v[1] == pytest.approx(0.0, abs=1e-12)
        ends.append(np.degrees(q[0]))
        assert v[0] * duration == pytest.approx(0.3427, abs=5e-4)
    assert max(ends) - min(ends) < 1e-6
    assert ends[0] == pytest.approx(-56.33, abs=5e-3)
    curve = np.degrees(first_order_curve(arm, "joint2", [0.0, 0.0], [np.pi / 2])[0, 0])
    assert curve - ends[0] == pytest.approx(-7.87, abs=5e-3)

    def cosine(t, T=1.0):
        s = min(max(t / T, 0.0), 1.0)
        a = np.pi / 2
        return (
            a * (1 - np.cos(np.pi * s)) / 2,
            a * np.pi * np.sin(np.pi * s) / (2 * T),
            a * np.pi**2 * np.cos(np.pi * s) / (2 * T**2),
        )

    q, _ = exact_response(arm, "joint2", [0.0, 0.0], cosine, 1.0)
    assert np.degrees(q[0]) == pytest.approx(-57.77, abs=5e-3)


def test_an_active_joint_is_refused():
    with pytest.raises(InputError, match="joint 'joint1' is not a passive joint"):
        first_order_curve(load("seed003_arm"), "joint1", [0.0, 0.0], [1.0])
