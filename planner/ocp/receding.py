"""The receding-horizon OCP of the NMPC controllers: multiple shooting over N steps of one length
dt [s] from the measured state, built once as a parametric NLP and solved at every sample.

Variables are ordered stage by stage, w = (x_0, u_0, x_1, ..., x_{N-1}, u_{N-1}, x_N), and the
constraints as g = (gap_0, x_0 - x(t), gap_1, ..., gap_{N-1}) with gap_k = x_{k+1} - F(x_k, u_k):
the block layout that fatrop and HPIPM detect. :class:`ShootingLayout` says where everything sits
and shifts a solution by the elapsed samples (the warm start of the next solve);
:func:`shooting_constraints` is the skeleton every such NLP shares; :func:`shooting_nlp` adds the
tracking cost of :class:`~planner.control.NMPC`; :func:`qp_step_check` checks a real-time
iteration's step against the QP it came from (sqpmethod reports no QP status).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class ShootingLayout:
    """Where x_k, u_k sit in the decision vector w = (x_0, u_0, ..., x_{N-1}, u_{N-1}, x_N) and the
    multipliers in the constraint vector g = (gap_0, x_0 - x(t), gap_1, ..., gap_{N-1})."""

    nx: int
    nu: int
    N: int

    @property
    def nw(self) -> int:
        return self.N * (self.nx + self.nu) + self.nx

    @property
    def ng(self) -> int:
        return (self.N + 1) * self.nx

    @property
    def np(self) -> int:
        """Parameters of the tracking NLP: x(t), X_ref (N + 1 states), U_ref (N inputs)."""
        return self.nx + (self.N + 1) * self.nx + self.N * self.nu

    def split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(X, U) with rows x_0 .. x_N and u_0 .. u_{N-1}."""
        nx, N = self.nx, self.N
        Z = w[: N * (nx + self.nu)].reshape(N, nx + self.nu)
        return np.vstack([Z[:, :nx], w[None, -nx:]]), Z[:, nx:]

    def join(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        return np.concatenate([np.hstack([X[:-1], U]).ravel(), X[-1]])

    def u_slice(self, k: int) -> slice:
        start = k * (self.nx + self.nu) + self.nx
        return slice(start, start + self.nu)

    def shift_multipliers(
        self, lam_x: np.ndarray, lam_g: np.ndarray, n: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Multipliers moved n stages earlier, the last stage repeated at the end (the multiplier
        of the initial-state constraint x_0 - x(t) is kept as it was)."""
        X, U = self.split(lam_x)
        X, U = shift_rows(X, n), shift_rows(U, n)
        gaps = np.vstack([lam_g[None, : self.nx], lam_g[2 * self.nx :].reshape(self.N - 1, self.nx)])
        gaps = shift_rows(gaps, n)
        lam_g = np.concatenate([gaps[0], lam_g[self.nx : 2 * self.nx], gaps[1:].ravel()])
        return self.join(X, U), lam_g

    def shift(
        self, w: np.ndarray, lam_x: np.ndarray, lam_g: np.ndarray, n: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """A solution moved n stages earlier, the warm start n samples later: (X, U, lam_x, lam_g),
        states and inputs as rows (new arrays), the last stage repeated at the end."""
        X, U = (shift_rows(rows, n) for rows in self.split(w))
        lam_x, lam_g = self.shift_multipliers(lam_x, lam_g, n)
        return X, U, lam_x, lam_g


def shift_rows(A: np.ndarray, n: int) -> np.ndarray:
    """A's rows moved n earlier, the last row repeated into the n freed rows (a copy)."""
    if n <= 0:
        return A.copy()
    return np.vstack([A[n:], np.repeat(A[-1:], min(n, len(A)), axis=0)])[: len(A)]


def check_discretization(what: str, horizon, dt, substeps) -> None:
    """InputError unless N (``horizon``) and ``substeps`` are whole numbers >= 1 and dt [s] > 0."""
    if isinstance(horizon, bool) or int(horizon) != horizon or horizon < 1:
        raise InputError(f"{what} horizon: expected a whole number of steps >= 1, got {horizon}")
    if int(substeps) != substeps or substeps < 1:
        raise InputError(f"{what} substeps: expected a whole number >= 1, got {substeps}")
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"{what} dt: expected a finite step > 0 [s], got {dt}")


def shooting_constraints(
    layout: ShootingLayout, F: ca.Function, w: ca.MX, x_now: ca.MX
) -> tuple[ca.MX, ca.MX, ca.MX]:
    """(X, U, g) of the decision vector w: the states as columns x_0 .. x_N, the inputs u_0 ..
    u_{N-1}, and g = (gap_0, x_0 - x_now, gap_1, ..., gap_{N-1}) (all zero at a solution), the
    step F(x, u) -> x_next mapped over the stages."""
    nx, nu, N = layout.nx, layout.nu, layout.N
    Z = ca.reshape(w[: N * (nx + nu)], nx + nu, N)
    X = ca.horzcat(Z[:nx, :], w[N * (nx + nu) :])
    U = Z[nx:, :]
    gaps = X[:, 1:] - F.map(N, "serial")(X[:, :-1], U)
    return X, U, ca.vertcat(gaps[:, 0], X[:, 0] - x_now, ca.vec(gaps[:, 1:]))


def shooting_nlp(
    layout: ShootingLayout, F: ca.Function, Q: np.ndarray, R: np.ndarray, P: np.ndarray, dt: float
) -> tuple[dict[str, ca.MX], ca.Function]:
    """The parametric tracking NLP {x: w, p: (x(t), X_ref, U_ref), f, g} (MX, F mapped over the
    stages) with f = sum_k dt (|x_k - x_ref,k|_Q^2 + |u_k - u_ref,k|_R^2) + |x_N - x_ref,N|_P^2,
    and its Gauss-Newton Hessian 2 blockdiag(Q dt, R dt, ..., P), a constant."""
    nx, nu, N = layout.nx, layout.nu, layout.N
    w, p = ca.MX.sym("w", layout.nw), ca.MX.sym("p", layout.np)
    X, U, g = shooting_constraints(layout, F, w, p[:nx])
    X_ref = ca.reshape(p[nx : nx + (N + 1) * nx], nx, N + 1)
    U_ref = ca.reshape(p[nx + (N + 1) * nx :], nu, N)
    E, D = X - X_ref, U - U_ref
    Qd, Rd, Pd = ca.DM(Q), ca.DM(R), ca.DM(P)
    f = dt * ca.sum1(ca.sum2(E[:, :N] * ca.mtimes(Qd, E[:, :N]))) + dt * ca.sum1(
        ca.sum2(D * ca.mtimes(Rd, D))
    )
    f = f + ca.bilin(Pd, E[:, N], E[:, N])
    H = _tracking_hessian(layout, Q, R, P, dt)
    H = ca.DM(ca.sparsify(ca.DM(2.0 * (H + H.T) / 2)))
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", layout.ng)
    hessian = ca.Function(
        "gauss_newton_hessian",
        [w, p, lam_f, lam_g],
        [lam_f * H],
        ["x", "p", "lam_f", "lam_g"],
        ["hess_gamma_x_x"],
    )
    return {"x": w, "p": p, "f": f, "g": g}, hessian


def qp_step_check(nlp: dict[str, ca.MX], hessian: ca.Function | None) -> ca.Function:
    """The KKT residuals of one full SQP step, checked against the QP that sqpmethod solves at
    the start point w0: min 1/2 dw' B dw + grad f(w0)' dw s.t. lbg <= g(w0) + J(w0) dw <= ubg,
    lbw <= w0 + dw <= ubw, whose multipliers are the step's lam_x, lam_g (a full step without
    line search, as in the real-time iteration).

    ``check(w0, p, dw, lam_x, lam_g, lbw, ubw, lbg, ubg) -> (stationarity, primal,
    complementarity)``, each an infinity norm relative to the QP's data [-]:
    |B dw + grad f + J' lam_g + lam_x| / (1 + the largest of its terms); the bound and
    linearized-constraint violations / (1 + |g(w0)|, |J dw|); and |lam| times the distance to
    the bound its sign names (capped at 1), / the stationarity's scale. B is ``hessian`` (the
    Gauss-Newton Hessian, a constant); without it (the exact Hessian, which sqpmethod may
    regularize) stationarity is not checked and reported as 0.
    """
    w, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
    nw, ng = w.numel(), g.numel()
    dw, lam_x, lam_g = ca.MX.sym("dw", nw), ca.MX.sym("lam_x", nw), ca.MX.sym("lam_g", ng)
    lbw, ubw = ca.MX.sym("lbw", nw), ca.MX.sym("ubw", nw)
    lbg, ubg = ca.MX.sym("lbg", ng), ca.MX.sym("ubg", ng)
    J = ca.jacobian(g, w)
    gf = ca.gradient(f, w)
    Jt_lam = ca.mtimes(J.T, lam_g)
    parts = [gf, Jt_lam, lam_x]
    if hessian is not None:
        Bdw = ca.mtimes(hessian(w, p, 1.0, ca.DM.zeros(ng)), dw)
        parts.append(Bdw)
    scale_d = 1.0 + ca.mmax(ca.vertcat(*[ca.norm_inf(v) for v in parts]))
    stationarity = ca.norm_inf(sum(parts[1:], parts[0])) / scale_d if hessian is not None else ca.MX(0)
    lin, w1, Jdw = g + ca.mtimes(J, dw), w + dw, ca.mtimes(J, dw)
    violation = ca.vertcat(
        ca.fmax(lbg - lin, 0), ca.fmax(lin - ubg, 0), ca.fmax(lbw - w1, 0), ca.fmax(w1 - ubw, 0)
    )
    primal = ca.norm_inf(violation) / (1.0 + ca.fmax(ca.norm_inf(g), ca.norm_inf(Jdw)))
    lam, z, lo, hi = ca.vertcat(lam_x, lam_g), ca.vertcat(w1, lin), ca.vertcat(lbw, lbg), ca.vertcat(ubw, ubg)
    gap = ca.fmax(lam, 0) * ca.fmin(ca.fabs(hi - z), 1.0) + ca.fmax(-lam, 0) * ca.fmin(ca.fabs(z - lo), 1.0)
    complementarity = ca.norm_inf(gap) / scale_d
    return ca.Function(
        "qp_step_check",
        [w, p, dw, lam_x, lam_g, lbw, ubw, lbg, ubg],
        [stationarity, primal, complementarity],
        ["w0", "p", "dw", "lam_x", "lam_g", "lbw", "ubw", "lbg", "ubg"],
        ["stationarity", "primal", "complementarity"],
    )


def _tracking_hessian(layout: ShootingLayout, Q, R, P, dt: float) -> np.ndarray:
    """blockdiag(Q dt, R dt, ..., Q dt, R dt, P): half the cost's Hessian (Q, R, P symmetric)."""
    nx, nu, N = layout.nx, layout.nu, layout.N
    H = np.zeros((layout.nw, layout.nw))
    stage = nx + nu
    for k in range(N):
        o = k * stage
        H[o : o + nx, o : o + nx] = dt * Q
        H[o + nx : o + stage, o + nx : o + stage] = dt * R
    H[N * stage :, N * stage :] = P
    return H


__all__ = [
    "ShootingLayout",
    "check_discretization",
    "qp_step_check",
    "shift_rows",
    "shooting_constraints",
    "shooting_nlp",
]
