"""The NLP's derivatives assembled from one interval's, so that building a solver costs the same
at 100 intervals as at 5000.

CasADi's default (``nlpsol`` with ``expand``) differentiates the whole NLP symbolically: at 2000
Radau-3 intervals of the Acrobot that is 21.6 s of CPU (3.8 s for the constraint Jacobian, 11.4 s
for the Hessian of the Lagrangian), paid again for every mesh of a refinement. Every interval of
a :class:`~planner.ocp.transcription.Discretization` is the same SX function of its own
variables, so its Jacobian and its Hessian of the Lagrangian are derived once, symbolically, on
one interval; the NLP's are the mapped blocks (``Function.map``) scattered into the global
sparsity by a constant 0/1 matrix (which also sums the blocks that share a variable: the nodes
between intervals and the horizon T). The few constraints outside the intervals (boundary
conditions, the final node's path constraints, length bounds) are differentiated by CasADi as
usual; they do not grow with N, except linearly.

:func:`assembled_nlp` returns the NLP (f and g as mapped calls of the interval's cost and
constraints alone, for ``nlpsol`` without ``expand``) and the three derivative functions in the
signatures of CasADi's own (``nlp_grad_f``, ``nlp_jac_g``, ``nlp_hess_l``), for the ``grad_f``,
``jac_g`` and ``hess_lag`` options of ``nlpsol``. All five equal CasADi's to rounding, with the
same sparsity (tests/test_derivatives.py compares them at random points for every
transcription, free and fixed time, optimized lengths, path and end-effector constraints). The
evaluations cost what the expanded SX functions cost (within ~10 %); at N = 2000 the build takes
0.44 s instead of 21.6 s.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass
class IntervalBlock:
    """How the NLP is made of one interval function: ``function(v, s, p) -> (eq, path, cost)``
    with v = w[index[:, k]] the interval's variables and s = scale[k] the constant that makes its
    length (h = s v[-1] when the length depends on a variable, else h = s); the intervals' (eq;
    path) rows come first in g, interval-major; ``rest`` is the remaining constraints, an MX of
    (w, p); ``horizon`` is dT/dw. The objective is p[0] T + p[1:] . (sum of the costs), with
    T = horizon . w + fixed_horizon."""

    function: ca.Function
    index: np.ndarray  # (n_v, N) int
    scale: np.ndarray  # (N,)
    rest: ca.MX
    horizon: np.ndarray  # (n_w,) dT/dw
    fixed_horizon: float = 0.0  # T when it is not a variable


def _scatter(rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]) -> tuple[ca.Sparsity, ca.DM]:
    """The sparsity of the triplets (rows, cols) and the constant matrix that sums the triplets'
    values into its nonzeros (duplicates added)."""
    key = cols.astype(np.int64) * shape[0] + rows.astype(np.int64)  # column-major: CasADi's order
    unique, position = np.unique(key, return_inverse=True)
    sparsity = ca.Sparsity.triplet(
        shape[0], shape[1], (unique % shape[0]).tolist(), (unique // shape[0]).tolist()
    )
    n = len(key)
    assemble = ca.DM(ca.Sparsity.triplet(len(unique), n, position.tolist(), list(range(n))), 1.0)
    return sparsity, assemble


def _nonzeros(expr: ca.SX) -> tuple[ca.SX, np.ndarray, np.ndarray]:
    rows, cols = expr.sparsity().get_triplet()
    return ca.vec(expr.nz[:]), np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)


def assembled_nlp(w: ca.MX, p: ca.MX, g: ca.MX, block: IntervalBlock) -> tuple[dict, dict[str, ca.Function]]:
    """(the NLP ``{"x", "p", "f", "g"}``, ``{"grad_f", "jac_g", "hess_lag"}``) for ``nlpsol``
    without ``expand``: f and g are mapped calls of the interval's cost and constraints alone,
    the three functions those of its derivatives."""
    G = block.function
    v, s, q = (ca.SX.sym("v", G.size1_in(0)), ca.SX.sym("s"), ca.SX.sym("p", G.size1_in(2)))
    eq, path, cost = G(v, s, q)
    gs = ca.vertcat(eq, path)
    n_s, n_v = gs.numel(), v.numel()
    n_w, n_g = w.numel(), g.numel()
    index = np.asarray(block.index, dtype=np.int64)
    N = index.shape[1]
    n_rest = n_g - N * n_s
    if n_rest < 0 or block.rest.numel() != n_rest:
        raise ValueError("the interval block does not describe this NLP's constraints")

    V = ca.reshape(w[index.ravel(order="F").tolist()], n_v, N)
    S = ca.DM(np.asarray(block.scale, dtype=float)).T
    P = ca.repmat(p, 1, N)
    k_of = np.arange(N, dtype=np.int64)

    # rest: the constraints that are not interval blocks, differentiated by CasADi (small)
    rest_fn = ca.Function("rest", [w, p], [block.rest]).expand()
    ws, ps = rest_fn.sx_in()
    gr = rest_fn(ws, ps)

    # --- constraints and their Jacobian, from one mapped call (shared subexpressions)
    Jb, jr, jc = _nonzeros(ca.jacobian(gs, v))
    jac_block = ca.Function("interval_jac", [v, s, q], [gs, Jb]).map(N)
    Jr, rr, rc = _nonzeros(ca.jacobian(gr, ws))
    rest_jac = ca.Function("rest_jac", [ws, ps], [gr, Jr])
    rows = np.concatenate([(k_of[:, None] * n_s + jr[None, :]).ravel(), N * n_s + rr])
    cols = np.concatenate([index[jc, :].T.ravel(), rc])
    sp_j, A_j = _scatter(rows, cols, (n_g, n_w))
    g_blocks, J_blocks = jac_block(V, S, P)
    g_rest, J_rest = rest_jac(w, p)
    values = ca.vertcat(ca.vec(J_blocks), J_rest)
    jac_g = ca.Function(
        "nlp_jac_g",
        [w, p],
        [ca.vertcat(ca.vec(g_blocks), g_rest), ca.MX(sp_j, ca.mtimes(A_j, values))],
        ["x", "p"],
        ["g", "jac_g_x"],
    )

    # --- objective and gradient: f = p[0] T + p[1:] . sum_k cost_k
    n_c = cost.numel()
    horizon = ca.DM(np.asarray(block.horizon, dtype=float))
    T = ca.dot(horizon, w) + block.fixed_horizon
    if n_c:
        weights = q[1 : 1 + n_c]
        gc = ca.mtimes(ca.jacobian(cost, v).T, weights)
        grad_block = ca.Function("interval_grad", [v, s, q], [ca.dot(weights, cost), ca.densify(gc)]).map(N)
        n_t = n_v * N  # column (i, k) of the mapped gradients, k-major, adds into w[index[i, k]]
        A_f = ca.DM(ca.Sparsity.triplet(n_w, n_t, index.T.ravel().tolist(), list(range(n_t))), 1.0)
        costs, grads = grad_block(V, S, P)
        f_value = p[0] * T + ca.sum2(costs)
        grad = ca.mtimes(A_f, ca.vec(grads)) + p[0] * horizon
    else:
        f_value, grad = p[0] * T, p[0] * horizon
    grad_f = ca.Function("nlp_grad_f", [w, p], [f_value, grad], ["x", "p"], ["f", "grad_f_x"])

    # --- the objective and the constraints alone (what IPOPT evaluates in its line search)
    cost_only = ca.Function("interval_cost", [v, s, q], [ca.dot(q[1 : 1 + n_c], cost) if n_c else 0]).map(N)
    constraints_only = ca.Function("interval_g", [v, s, q], [gs]).map(N)
    problem = {
        "x": w,
        "p": p,
        "f": p[0] * T + ca.sum2(cost_only(V, S, P)),
        "g": ca.vertcat(ca.vec(constraints_only(V, S, P)), block.rest),
    }

    # --- Hessian of the Lagrangian (upper triangle): lam_f f + lam_g . g
    mu, sigma = ca.SX.sym("mu", n_s), ca.SX.sym("sigma")
    lagrangian = ca.dot(mu, gs) + (sigma * ca.dot(q[1 : 1 + n_c], cost) if n_c else 0)
    Hb_full = ca.hessian(lagrangian, v)[0]
    Hb, hr, hc = _nonzeros(ca.triu(Hb_full))
    hess_block = ca.Function("interval_hess", [v, s, q, mu, sigma], [Hb]).map(N)
    lam_g = ca.MX.sym("lam_g", n_g)
    lam_f = ca.MX.sym("lam_f")
    lam_rest = ca.SX.sym("lam_rest", n_rest)
    Hr, qr, qc = _nonzeros(ca.triu(ca.hessian(ca.dot(lam_rest, gr), ws)[0]) if n_rest else ca.SX(n_w, n_w))
    hess_rest = ca.Function("rest_hess", [ws, ps, lam_rest], [Hr])
    gi, gj = index[hr, :].T.ravel(), index[hc, :].T.ravel()
    rows = np.concatenate([np.minimum(gi, gj), qr])
    cols = np.concatenate([np.maximum(gi, gj), qc])
    sp_h, A_h = _scatter(rows, cols, (n_w, n_w))
    M = ca.reshape(lam_g[: N * n_s], n_s, N)
    values = ca.vertcat(
        ca.vec(hess_block(V, S, P, M, ca.repmat(lam_f, 1, N))),
        hess_rest(w, p, lam_g[N * n_s :]),
    )
    hess_lag = ca.Function(
        "nlp_hess_l",
        [w, p, lam_f, lam_g],
        [ca.MX(sp_h, ca.mtimes(A_h, values))],
        ["x", "p", "lam_f", "lam_g"],
        ["triu_hess_gamma_x_x"],
    )
    return problem, {"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess_lag}


def scaled_nlp(
    problem: dict, derivatives: dict[str, ca.Function], scale: np.ndarray
) -> tuple[dict, dict[str, ca.Function]]:
    """The NLP (and its derivative functions, when given) in the variables w~ = w / scale:
    f~(w~) = f(D w~), g~(w~) = g(D w~), grad f~ = D grad f, jac g~ = J D, hess~ = D H D, with
    D = diag(scale). The constraints keep their units (IPOPT's gradient-based scaling acts on
    them); the solver divides its bounds and start by ``scale`` and multiplies the solution."""
    w, p = problem["x"], problem["p"]
    d = np.asarray(scale, dtype=float).ravel()
    wt = ca.MX.sym("w_scaled", w.numel())
    W = ca.DM(d) * wt
    fg = ca.Function("nlp_fg", [w, p], [problem["f"], problem["g"]])
    f, g = fg(W, p)
    out = {"x": wt, "p": p, "f": f, "g": g}
    if not derivatives:
        return out, {}

    def column_scaled(matrix: ca.MX, rows_too: bool) -> ca.MX:
        rows, cols = matrix.sparsity().get_triplet()
        factor = d[np.asarray(cols, dtype=np.int64)]
        if rows_too:
            factor = factor * d[np.asarray(rows, dtype=np.int64)]
        return ca.MX(matrix.sparsity(), matrix.nz[:] * ca.DM(factor))

    f_value, grad = derivatives["grad_f"](W, p)
    grad_f = ca.Function("nlp_grad_f", [wt, p], [f_value, ca.DM(d) * grad], ["x", "p"], ["f", "grad_f_x"])
    g_value, J = derivatives["jac_g"](W, p)
    jac_g = ca.Function(
        "nlp_jac_g", [wt, p], [g_value, column_scaled(J, False)], ["x", "p"], ["g", "jac_g_x"]
    )
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
    H = derivatives["hess_lag"](W, p, lam_f, lam_g)
    hess_lag = ca.Function(
        "nlp_hess_l",
        [wt, p, lam_f, lam_g],
        [column_scaled(H, True)],
        ["x", "p", "lam_f", "lam_g"],
        ["triu_hess_gamma_x_x"],
    )
    return out, {"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess_lag}
