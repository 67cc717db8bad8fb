"""The NLP derivatives assembled from one interval's (planner.ocp.derivatives) against CasADi
differentiating the whole NLP: an independent formulation of the same numbers."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from planner.ocp import SolverSettings, make_transcription
from planner.ocp.nlp import Solver
from planner.ocp.problem import Constraint
from planner.problem import Problem
from planner.tasks import build_ocp, load_robot

FUNCTIONS = ["nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l"]


def _ocp(name: str, *, fixed_T: float | None = None, path: bool = False):
    problem = Problem.from_yaml(f"problems/{name}.yaml")
    ocp = build_ocp(problem, load_robot(problem)).ocp
    if fixed_T is not None:
        ocp = dataclasses.replace(ocp, T=fixed_T, weights={**ocp.weights, "time": 0.0})
    if path:  # a nonlinear path constraint in x and u: q1 sin(q2) + u v1 within [-5, 5]
        x, u = ca.SX.sym("x", ocp.nx), ca.SX.sym("u", ocp.nu)
        g = ca.vertcat(x[0] * ca.sin(x[1]) + u[0] * x[ocp.nx // 2], ca.cos(x[0]) * u[0] ** 2)
        ocp = dataclasses.replace(ocp, path=[Constraint(ca.Function("g", [x, u], [g]), -5.0, 5.0)])
    return ocp


def _values(solver: Solver, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray) -> dict[str, list[ca.DM]]:
    out = {}
    for name in FUNCTIONS:
        F = solver.nlpsol.get_function(name)
        args = [x, p, 1.7, lam_g] if name == "nlp_hess_l" else [x, p]
        res = F(*args)
        out[name] = [ca.DM(r) for r in (res if isinstance(res, tuple | list) else [res])]
    return out


CASES = [
    ("spong_acrobot_min_time", "radau", 3, {}, {}),
    ("spong_acrobot_min_time", "radau", 5, {"path": True}, {}),
    ("spong_acrobot_min_time", "legendre", 3, {}, {}),
    ("spong_acrobot_min_time", "hermite_simpson", 3, {"path": True}, {}),
    ("spong_acrobot_min_time", "multiple_shooting", 3, {"path": True}, {}),
    ("spong_acrobot_min_time", "radau", 3, {"fixed_T": 3.0}, {}),
    ("spong_acrobot_min_time", "radau", 3, {}, {"optimize_lengths": True}),
    ("spong_acrobot_min_time", "radau", 3, {"fixed_T": 3.0}, {"optimize_lengths": True}),
    (
        "spong_acrobot_min_time",
        "radau",
        3,
        {},
        {"optimize_lengths": True, "absolute_length_bounds": (0.0, 1.0)},
    ),
    ("book_4_3_planar_paa", "radau", 5, {}, {}),  # an end-effector target at T
    ("seed002_reorientation", "radau", 3, {"path": True}, {}),  # fixed T, three joints, box targets
]


@pytest.mark.parametrize("name,method,degree,ocp_options,build_options", CASES)
def test_assembled_derivatives_equal_casadis(name, method, degree, ocp_options, build_options):
    """f, g, grad f, the constraint Jacobian and the Hessian of the Lagrangian (upper triangle)
    of the assembled NLP equal CasADi's own at a random point, with random multipliers: the same
    sparsity, values to 1e-12 relative to each matrix's largest entry. N = 9 intervals of
    unequal length, so the interval scales are not all alike."""
    ocp = _ocp(name, **ocp_options)
    fractions = np.random.default_rng(3).uniform(0.5, 1.5, 9)
    disc = make_transcription(method, degree, 3).build(ocp, fractions, **build_options)
    rng = np.random.default_rng(7)
    x = rng.uniform(-1, 1, disc.w.numel())
    if "T" in disc.index:
        x[disc.index["T"]] = 2.5
    if "H" in disc.index:
        x[disc.index["H"]] = rng.uniform(0.1, 0.4, disc.N)
    p = rng.uniform(0.5, 2.0, disc.p.numel())
    lam_g = rng.standard_normal(disc.g.numel())
    ours = _values(Solver(disc, SolverSettings(assembled=True)), x, p, lam_g)
    reference = _values(Solver(disc, SolverSettings(assembled=False)), x, p, lam_g)
    for name_f in FUNCTIONS:
        for a, b in zip(ours[name_f], reference[name_f], strict=True):
            assert a.sparsity() == b.sparsity(), name_f
            scale = max(float(ca.norm_inf(b)), 1.0)
            assert float(ca.norm_inf(a - b)) <= 1e-12 * scale, name_f


def test_a_damaged_block_is_caught():
    """The comparison can fail: the assembly with one interval's variables shifted by one
    (a wrong index) gives a different Jacobian, and a block that does not describe the
    constraints is refused."""
    ocp = _ocp("spong_acrobot_min_time")
    disc = make_transcription("radau", 3, 3).build(ocp, np.full(6, 1 / 6))
    rng = np.random.default_rng(0)
    x, p = rng.uniform(-1, 1, disc.w.numel()), np.ones(disc.p.numel())
    good = Solver(disc, SolverSettings()).nlpsol.get_function("nlp_jac_g")(x, p)[1]
    index = disc.block.index.copy()
    index[0, 2] += 1
    damaged = dataclasses.replace(disc, block=dataclasses.replace(disc.block, index=index))
    bad = Solver(damaged, SolverSettings()).nlpsol.get_function("nlp_jac_g")(x, p)[1]
    assert float(ca.norm_inf(ca.densify(bad) - ca.densify(good))) > 1e-3
    extra = ca.vertcat(disc.block.rest, disc.w[0])  # one constraint more than g has
    longer = dataclasses.replace(disc, block=dataclasses.replace(disc.block, rest=extra))
    with pytest.raises(ValueError, match="does not describe"):
        Solver(longer, SolverSettings())


def test_the_assembled_build_does_not_grow_with_the_mesh():
    """What the assembly is for: building the IPOPT solver of the Spong swing-up at 2000 Radau-3
    intervals costs little more CPU than at 100 (CasADi's own symbolic derivatives: 21.6 s at 2000
    on this machine). Asserted as a ratio of CPU times measured in one process, < 5 (measured
    ~ 2.5: the index arithmetic and sparsity are linear in N, the symbolic work is not)."""
    import time

    ocp = _ocp("spong_acrobot_min_time")
    method = make_transcription("radau", 3, 3)
    cpu = {}
    for N in (100, 2000):
        disc = method.build(ocp, np.full(N, 1 / N))
        t0 = time.process_time()
        Solver(disc, SolverSettings())
        cpu[N] = time.process_time() - t0
    assert cpu[2000] < 5 * cpu[100] + 1.0, cpu


SCALED_CASES = [
    ("radau", 3, {}, {}),
    ("hermite_simpson", 3, {"path": True}, {}),
    ("radau", 3, {}, {"optimize_lengths": True}),
    ("multiple_shooting", 3, {"fixed_T": 3.0}, {}),
]


def _scaled(ocp):
    """The OCP with unequal variable scales: q 1 and 2 rad, v 6 and 9 rad/s, u 3 N m, T 4 s."""
    return dataclasses.replace(ocp, x_scale=[1.0, 2.0, 6.0, 9.0], u_scale=3.0, T_scale=4.0)


@pytest.mark.parametrize("method,degree,ocp_options,build_options", SCALED_CASES)
def test_scaled_derivatives_are_the_unscaled_ones_in_scaled_variables(
    method, degree, ocp_options, build_options
):
    """With x_scale, u_scale and T_scale the solver works in w~ = w / d (planner.ocp.derivatives
    .scaled_nlp). Its five functions at w~ equal CasADi's own derivatives of the unscaled NLP at
    w = d w~, transformed: f and g the same, grad f~ = D grad f, J~ = J D, H~ = D H D (D =
    diag(d)), to 1e-12 relative; the same holds for CasADi differentiating the scaled NLP
    itself (assembled=False). The comparison has power: J~ differs from J by more than 1."""
    ocp = _scaled(_ocp("spong_acrobot_min_time", **ocp_options))
    fractions = np.random.default_rng(3).uniform(0.5, 1.5, 7)
    disc = make_transcription(method, degree, 3).build(ocp, fractions, **build_options)
    d = disc.variable_scale()
    assert sorted(set(np.round(d, 12))) != [1.0]
    rng = np.random.default_rng(11)
    x = rng.uniform(-1, 1, disc.w.numel())
    if "T" in disc.index:
        x[disc.index["T"]] = 2.5 / 4.0
    if "H" in disc.index:
        x[disc.index["H"]] = rng.uniform(0.1, 0.4, disc.N) / d[disc.index["H"].ravel()]
    p = rng.uniform(0.5, 2.0, disc.p.numel())
    lam_g = rng.standard_normal(disc.g.numel())
    unscaled = dataclasses.replace(
        disc, ocp=dataclasses.replace(ocp, x_scale=None, u_scale=None, T_scale=None)
    )
    ref = _values(Solver(unscaled, SolverSettings(assembled=False)), d * x, p, lam_g)
    D = ca.DM(d)
    expected = {
        "nlp_f": ref["nlp_f"],
        "nlp_g": ref["nlp_g"],
        "nlp_grad_f": [ref["nlp_grad_f"][0], D * ref["nlp_grad_f"][1]],
        "nlp_jac_g": [ref["nlp_jac_g"][0], ca.mtimes(ref["nlp_jac_g"][1], ca.diag(D))],
        "nlp_hess_l": [ca.mtimes(ca.diag(D), ca.mtimes(ref["nlp_hess_l"][0], ca.diag(D)))],
    }
    for assembled in (True, False):
        ours = _values(Solver(disc, SolverSettings(assembled=assembled)), x, p, lam_g)
        for name_f in FUNCTIONS:
            for a, b in zip(ours[name_f], expected[name_f], strict=True):
                scale = max(float(ca.norm_inf(b)), 1.0)
                assert float(ca.norm_inf(ca.densify(a) - ca.densify(b))) <= 1e-12 * scale, (assembled, name_f)
    J_scaled, J = ca.densify(expected["nlp_jac_g"][1]), ca.densify(ref["nlp_jac_g"][1])
    assert float(ca.norm_inf(J_scaled - J)) > 1.0


def test_a_scaled_solver_stays_at_the_unscaled_optimum():
    """The scaled solver's bounds, start and solution are mapped consistently: started at the
    unscaled solver's converged solution of the Spong swing-up (Radau-3, N = 30, T free), it
    converges in at most 10 iterations (warm IPOPT settings) to the same point (T to 1e-7 s,
    every variable to 1e-5 of its scale) and cost (1e-9 relative). The comparison has power: the solver's own (scaled)
    variables, not multiplied back, differ from that point by more than 1."""
    from planner.ocp.solve import OCPSolver, Schedule, uniform_fractions

    problem = Problem.from_yaml("problems/spong_acrobot_min_time.yaml")
    task = build_ocp(problem, load_robot(problem))
    method = make_transcription("radau", 3, 3)
    fractions = uniform_fractions(30)
    settings = SolverSettings(max_iterations=3000, tolerance=1e-10)
    plain = OCPSolver(task.ocp, method, settings)
    from planner.guesses import linear_guess

    reference = plain.solve(linear_guess(task), fractions, Schedule.single())
    assert reference.success
    scaled_ocp = dataclasses.replace(task.ocp, x_scale=[1.0, 1.0, 7.0, 7.0], u_scale=4.0, T_scale=3.0)
    scaled = OCPSolver(scaled_ocp, method, settings)
    disc, solver, _ = scaled.solver(fractions, warm=True)  # mu_init 1e-6, no bound push
    again = solver.solve(reference.result.w, scaled_ocp.weight_vector())
    assert again.success and again.iterations <= 10  # measured 7; a cold start takes 25
    d = disc.variable_scale()
    assert np.max(np.abs(again.w - reference.result.w) / d) < 1e-5
    assert abs(disc.unpack(again.w)["T"] - reference.T) < 1e-7
    assert again.cost == pytest.approx(reference.cost, rel=1e-9)
    assert np.max(np.abs(again.w / d - reference.result.w)) > 1.0


def test_robot_scaling_from_the_problem_file():
    """`transcription.scaling: robot` sets the OCP's scales from the robot: positions 1 rad,
    velocities 2 omega_min (omega_min^2 the smallest small-oscillation eigenvalue about the
    hanging start; the zoo's 1 m Acrobot: 5.360 rad/s, its 2.344 s period), the torque its 2.943 N m
    effort limit; without gravity (book 4.2's planar arm) velocities stay 1; the default is none."""
    import math

    problem = Problem.from_yaml("tests/zoo/acrobot_unit.yaml")
    assert problem.transcription.scaling == "none"
    assert not build_ocp(problem, load_robot(problem)).ocp.scaled
    problem.transcription.scaling = "robot"
    robot = load_robot(problem)
    ocp = build_ocp(problem, robot).ocp
    w2 = robot.small_oscillation_eigenvalues(np.array([math.pi, 0.0]))
    omega = math.sqrt(min(w2[w2 > 0]))
    np.testing.assert_allclose(ocp.x_scale, [1.0, 1.0, 2 * omega, 2 * omega], rtol=1e-12)
    assert 2 * omega == pytest.approx(5.360, abs=1e-3) and 2 * math.pi / omega == pytest.approx(
        2.344, abs=1e-3
    )
    np.testing.assert_allclose(ocp.u_scale, [2.943], rtol=1e-12)
    planar = Problem.from_yaml("problems/book_4_2_planar_acrobot.yaml")
    planar.transcription.scaling = "robot"
    ocp = build_ocp(planar, load_robot(planar)).ocp
    np.testing.assert_allclose(ocp.x_scale, 1.0)
    np.testing.assert_allclose(ocp.u_scale, [2.595])
    with pytest.raises(ValueError, match="finite and positive"):
        dataclasses.replace(ocp, x_scale=[1.0, 1.0, 0.0, 1.0])
