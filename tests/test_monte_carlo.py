"""Monte-Carlo robustness in `planner verify` (issue 16, item 3): random cases drawn from a seed,
success rates with their 95 % Wilson interval."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from test_cli_closed_loop import TINY

from planner import robots
from planner.cli import main
from planner.closed_loop.cases import MONTE_CARLO, monte_carlo, noise_seed, success_rates
from planner.problem import MonteCarloBody

pytestmark = pytest.mark.xdist_group("monte_carlo")


def test_draws_are_seeded_bounded_and_centred():
    """2000 draws at +-10 %: every mass and inertia factor lies in [0.9, 1.1], their mean is 1
    within 4 standard errors (sigma = 0.1 / sqrt 3), delays cover 0 ... 3 and nothing else, run i's
    noise seed is ``noise_seed(seed, i)``, all 2000 distinct and none shared with another seed's
    runs, the same seed gives the same cases and another seed other ones."""
    robot = robots.load("spong_acrobot")
    mc = MonteCarloBody(samples=2000, seed=7, params=10, delay=3, noise={"q": 0.01})
    cases = monte_carlo(robot, mc)
    factors = np.array([[s.mass, s.inertia] for c in cases for s in c.perturbations.bodies.values()]).ravel()
    assert len(cases) == 2000 and all(c.name.startswith(MONTE_CARLO) for c in cases)
    assert factors.min() >= 0.9 and factors.max() <= 1.1
    assert abs(factors.mean() - 1.0) < 4 * (0.1 / math.sqrt(3)) / math.sqrt(len(factors))
    assert {c.perturbations.delay for c in cases} == {0, 1, 2, 3}
    assert [c.seed for c in cases[:3]] == [noise_seed(7, i) for i in range(3)]
    assert len({c.seed for c in cases}) == 2000
    assert cases[5].perturbations.measurement_noise.q == 0.01
    again = monte_carlo(robot, mc.model_copy(update={"samples": 3}))
    assert [c.perturbations for c in again] == [c.perturbations for c in cases[:3]]
    other = monte_carlo(robot, mc.model_copy(update={"samples": 3, "seed": 8}))
    assert [c.perturbations for c in other] != [c.perturbations for c in again]
    # no shared noise stream between seeds (with seed + i, seed 8's run 1 was seed 7's run 2)
    assert not {c.seed for c in other} & {c.seed for c in cases}
    assert noise_seed(7, 1) != noise_seed(8, 0) and noise_seed(7, 0) == noise_seed(7, 0)


class _Run:
    def __init__(self, controller, case, converged):
        self.controller, self.case, self.converged = controller, case, converged


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval written out (an independent formula)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def test_success_rates_are_wilson_intervals_of_the_monte_carlo_runs_only():
    """47 of 50 Monte-Carlo runs: the interval equals the Wilson score formula (1e-12); the
    named cases (here a failing nominal) are not counted; a controller without Monte-Carlo runs
    has no entry. The damaged case: counting the nominal failure too would give 47/51."""
    runs = [_Run("tvlqr", f"{MONTE_CARLO} {i + 1}/50", i >= 3) for i in range(50)]
    runs += [_Run("tvlqr", "nominal", False), _Run("pd", "nominal", True)]
    rates = success_rates(runs)
    assert list(rates) == ["tvlqr"]
    k, n, lo, hi = rates["tvlqr"]
    assert (k, n) == (47, 50)
    assert (lo, hi) == pytest.approx(_wilson(47, 50), abs=1e-12)
    assert (lo, hi) != pytest.approx(_wilson(47, 51), abs=1e-6)


def _tiny_with_monte_carlo(tmp_path, mc: dict) -> tuple[dict, object]:
    """tests/test_cli_closed_loop.py's small problem, TVLQR in the nominal case and ``mc``'s
    Monte-Carlo cases: its data and its file."""
    data = json.loads(json.dumps(TINY))
    data["verify"]["controllers"] = ["tvlqr"]
    data["verify"]["cases"] = ["nominal", {"monte_carlo": mc}]
    path = tmp_path / "mc.yaml"
    path.write_text(yaml.safe_dump(data))
    return data, path


def test_verify_runs_monte_carlo_cases_and_reports_their_rate(tmp_path, capsys):
    """`planner verify` with `cases: [nominal, {monte_carlo: {samples: 6, ...}}]`: 7 runs of
    TVLQR, verify.json's monte_carlo entry counts the 6 random runs with their interval, and
    stdout has the rate line. A sample count of 0 and two Monte-Carlo entries (whose rates would be
    pooled) are refused (exit 2, one line naming the field)."""
    data, path = _tiny_with_monte_carlo(tmp_path, {"samples": 6, "seed": 3, "params": 10, "delay": 2})
    assert main(["verify", str(path), "--out", str(tmp_path / "v"), "--quiet"]) == 0
    out = capsys.readouterr().out
    record = json.loads((tmp_path / "v" / "verify.json").read_text())
    assert len(record["runs"]) == 7
    entry = record["monte_carlo"]["tvlqr"]
    assert entry["runs"] == 6 and 0 <= entry["successes"] <= 6
    lo, hi = entry["wilson_95"]
    assert (lo, hi) == pytest.approx(_wilson(entry["successes"], 6), abs=1e-12)
    assert f"tvlqr monte carlo: {entry['successes']}/6 succeeded" in out

    data["verify"]["cases"] = [{"monte_carlo": {"samples": 0}}]
    path.write_text(yaml.safe_dump(data))
    assert main(["verify", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "verify.cases" in err and "samples" in err
    two = [{"monte_carlo": {"samples": 2, "params": 10}}, {"monte_carlo": {"samples": 2, "params": 20}}]
    data["verify"]["cases"] = two  # two distributions: one rate per controller would pool them
    path.write_text(yaml.safe_dump(data))
    assert main(["verify", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "verify.cases" in err and "at most one monte_carlo entry" in err


def test_verify_s_runs_through_an_executor_are_the_serial_ones(tmp_path):
    """The study's runs as tasks of a two-process pool (each worker loads the problem's robot and
    builds its own controller: nothing but the problem, the reference's polynomials and the case
    travels) give the serial study's rows exactly: every final error, peak torque and success
    bit for bit, in the same order; the Monte-Carlo rate is the same."""
    from planner.executors import open_executor
    from planner.problem import Problem
    from planner.robustness import robustness

    _, path = _tiny_with_monte_carlo(tmp_path, {"samples": 3, "seed": 5, "params": 10, "delay": 1})
    problem = Problem.from_yaml(path)
    serial = robustness(problem)
    with open_executor("processes", workers=2) as executor:
        pooled = robustness(Problem.from_yaml(path), executor=executor)
    keys = ("controller", "case", "success", "final_error", "max_abs_u", "torque_cost")
    assert [[r[k] for k in keys] for r in pooled.table()] == [[r[k] for k in keys] for r in serial.table()]
    assert success_rates(pooled.runs) == success_rates(serial.runs)
    assert pooled.runs[0].result.trajectory.tau(np.array([0.5])).shape == (1, 2)  # its robot given back
