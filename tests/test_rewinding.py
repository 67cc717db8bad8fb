"""The rewinding guess (book 3.2's fall under artificial friction, reversed) on robots the book
does not have: its friction range from the robot (issue 11, item 3) and its settling set on arms of
any joint count (issue 14, item 5)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner import Problem
from planner.errors import ProblemError
from planner.guesses.rewinding import rewinding
from planner.problem import RewindingSpec
from planner.tasks import build_ocp, load_robot

ZOO = Path(__file__).parent / "zoo"
BOOK = {"mu_min": 0.0012, "mu_max": 0.003, "mu_step": 2e-5}  # book 3.2's grid (its file's)


def _task(name: str):
    p = Problem.from_yaml(ZOO / f"{name}.yaml")
    robot = load_robot(p)
    return robot, build_ocp(p, robot)


def test_the_friction_range_comes_from_the_robot_and_holds_the_books_mu():
    """Without mu_min/mu_max the grid spans 0.02-1 x mu_s = |E_top - E_bottom| / (2 pi omega n_a):
    on book 3.2's Acrobot 0.0002243-0.01122 N m s/rad, which holds the book's mu = 0.00182 (the
    shipped file keeps the book's own grid); the grid has 81 points (80 steps). Damaged: a range
    whose mu_min lies above the robot's default mu_max is refused, naming the field."""
    from planner import robots

    robot = robots.load("book_acrobot_3_2")
    top, bottom = np.zeros(4), np.array([np.pi, 0, 0, 0])
    quick = RewindingSpec(max_time=0.05)  # the grid is what is checked here, not the falls
    r = rewinding(robot, top, bottom, quick)
    assert r.mu_grid[0] == pytest.approx(0.0002243, rel=5e-4) and r.mu_grid[-1] == pytest.approx(
        0.01122, rel=5e-4
    )
    assert len(r.mu_grid) == 81 and r.mu_grid[0] < 0.00182 < r.mu_grid[-1]
    with pytest.raises(ProblemError, match=r"initial_guess.rewinding: mu_min 0.02 must be below mu_max"):
        rewinding(robot, top, bottom, RewindingSpec(mu_min=0.02, max_time=0.05))


@pytest.mark.slow
def test_on_a_tiny_pendubot_the_robots_range_settles_where_the_books_does_not():
    """The zoo's tiny Pendubot (0.2 m links): the fall from upright settles into book (3.78)'s set
    about hanging with the default range from the robot (t_d = 4.083 s at mu = 0.04416 N m s/rad);
    with book 3.2's range (here at a tenth of its grid points, falls of at most 10 s) no mu
    settles, so the guess is cut at the energy fallback."""
    robot, task = _task("pendubot_tiny")
    r = rewinding(robot, task.xT_guess, task.x0_guess, RewindingSpec())
    assert r.settled and r.definition == "first_entry"
    assert r.t_d == pytest.approx(4.083, abs=5e-4) and r.mu == pytest.approx(0.04416, rel=1e-3)
    book = rewinding(
        robot, task.xT_guess, task.x0_guess, RewindingSpec(**{**BOOK, "mu_step": 2e-4, "max_time": 10.0})
    )
    assert not book.settled and book.definition == "energy_fraction"


@pytest.mark.slow
def test_a_three_link_arm_falls_into_the_settling_set_of_every_joint():
    """The zoo's three-link arm (joint 1 passive, joints 2 and 3 with friction): the default
    settling set, book (3.78)'s two half-widths, gives its second to joint 3 (before, the default
    crashed with a shape error on any arm but two links); on a grid of 0.2-0.3 N m s/rad about the
    robot's best (the default range's search, 114 falls, finds 0.2352: 15 s) the fall settles
    (t_d = 5.053 s at mu = 0.2646), within every joint's half-width. Damaged: a list of two
    half-widths given in the file for this arm is refused, naming the field and the joints."""
    robot, task = _task("paa_three_link")
    r = rewinding(robot, task.xT_guess, task.x0_guess, RewindingSpec(mu_min=0.2, mu_max=0.3, mu_step=0.01))
    assert r.settled and r.definition == "first_entry", r.definition
    assert r.t_d == pytest.approx(5.053, abs=5e-4) and r.mu == pytest.approx(0.2646, rel=1e-3)
    end = r.trajectory.state(r.trajectory.t0)[0]  # the rewound start is the fall's end
    assert np.all(np.abs(np.angle(np.exp(1j * (end[:3] - task.x0_guess[:3])))) < [0.05 * np.pi, 0.05, 0.05])
    with pytest.raises(ProblemError, match=r"angle_tolerance: expected one value or 3 .*joint3"):
        rewinding(robot, task.xT_guess, task.x0_guess, RewindingSpec(angle_tolerance=[0.1, 0.05]))
