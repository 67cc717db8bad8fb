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
