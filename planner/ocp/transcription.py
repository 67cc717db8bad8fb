"""Transcriptions of an :class:`~planner.ocp.problem.OCP` into an NLP.

Three methods, one shape: the horizon is split into N intervals of lengths h_k = T s_k (uniform
fractions s_k, or lengths h_k optimized as variables with sum T); the control is constant on each
interval (so torque bounds hold everywhere, not only at nodes); every interval contributes one
SX function, mapped over all intervals with ``Function.map``:

- :class:`Collocation`: Legendre-Gauss-Radau (default) or Legendre points of degree d; the state
  is the degree-d polynomial through the interval start and the d collocation states.
- :class:`HermiteSimpson`: separated Hermite-Simpson; the state is the Hermite cubic.
- :class:`MultipleShooting`: RK4 with M sub-steps per interval; the state is the cubic Hermite
  spline through the sub-step states and their derivatives.

Decision variables are ordered stage by stage (x_k, interval variables, u_k, ...) and every
interval's constraints are contiguous, the layout structure-exploiting solvers expect.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..splines import hermite_pp
from .derivatives import IntervalBlock
from .integrators import rk4
from .problem import OCP

if TYPE_CHECKING:  # SciPy's interpolate module loads lazily (light commands start fast)
    from scipy.interpolate import PPoly


Guess = Callable[[np.ndarray], np.ndarray]  # times -> rows of values


# ------------------------------------------------------------------------- polynomial helpers
def lagrange_matrices(nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For Lagrange polynomials l_r on ``nodes`` in [0, 1]: C[r, j] = l_r'(nodes[j]),
    D[r] = l_r(1), Q[r] = int_0^1 l_r, and the inverse Vandermonde matrix (power coefficients)."""
    n = len(nodes)
    V = np.vander(nodes, n, increasing=True)  # V[r, i] = nodes[r]^i
    Vinv = np.linalg.inv(V)  # column r: power coefficients of l_r
    powers = np.arange(n)
    C = np.zeros((n, n))
    for j, tj in enumerate(nodes):
        dbasis = np.concatenate([[0.0], powers[1:] * tj ** (powers[1:] - 1)])
        C[:, j] = dbasis @ Vinv
    D = np.ones(n) @ Vinv
    Q = (1.0 / (powers + 1)) @ Vinv
    return C, D, Q, Vinv


def _pp_from_nodes(breaks: np.ndarray, nodes: np.ndarray, values: np.ndarray) -> PPoly:
    """Piecewise polynomial through values[k] (n_nodes x m) at t_k + nodes h_k on each interval."""
    _, _, _, Vinv = lagrange_matrices(nodes)
    h = np.diff(breaks)
    n = len(nodes)
    # coefficients in sigma = s / h (power basis, ascending): Vinv^T-weighted values
    coeff_sigma = np.einsum("ir,krm->kim", Vinv, values)  # (K, n, m): coefficient of sigma^i
    scale = h[:, None, None] ** -np.arange(n)[None, :, None]
    c = (coeff_sigma * scale).transpose(1, 0, 2)[::-1]  # (n, K, m), highest power first
    from scipy.interpolate import PPoly

    return PPoly(c, breaks)


def phase_groups(N: int, phases: int) -> np.ndarray:
    """Per interval of a mesh of N, its phase: ``phases`` runs of (nearly) equal length."""
    if N < phases:
        raise ValueError(f"{phases} phases need at least as many intervals, got {N}")
    return np.repeat(np.arange(phases), np.diff(np.round(np.linspace(0, N, phases + 1)).astype(int)))


def _phase_bounds(ocp: OCP, index: dict, groups: np.ndarray, lbw: np.ndarray, ubw: np.ndarray) -> None:
    """Intersect the bounds of w with each interval's phase bounds (its controls) and with each
    phase's start bounds (the first node of its run); release the final node's bounds on the
    states the last phase holds (:attr:`PhaseBounds.held`)."""
    groups = np.asarray(groups, dtype=int)
    for k, p in enumerate(groups):
        phase = ocp.phases[p]
        idx = index["U"][:, k]
        lbw[idx] = np.maximum(lbw[idx], phase.u_lower)
        ubw[idx] = np.minimum(ubw[idx], phase.u_upper)
        if k == 0 or groups[k - 1] != p:
            idx = index["X"][:, k]
            lbw[idx] = np.maximum(lbw[idx], phase.x0_lower)
            ubw[idx] = np.minimum(ubw[idx], phase.x0_upper)
    held = ocp.phases[groups[-1]].held
    if held is not None and len(held):
        held = np.asarray(held, dtype=int)
        idx = index["X"][held, -1]
        implied = (lbw[idx] <= 0.0) & (ubw[idx] >= 0.0)  # the final bounds allow what the hold gives
        lbw[idx[implied]] = ocp.x_lower[held][implied]
        ubw[idx[implied]] = ocp.x_upper[held][implied]


# ------------------------------------------------------------------------- discretized NLP
@dataclass
class Discretization:
    """An NLP built from an OCP: the CasADi problem plus everything needed to fill it and to
    read a solution back as piecewise polynomials."""

    method: Transcription
    ocp: OCP
    fractions: np.ndarray
    optimize_lengths: bool
    w: ca.MX
    p: ca.MX
    f: ca.MX
    g: ca.MX
    lbw: np.ndarray
    ubw: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    index: dict[str, np.ndarray]
    cost_terms: ca.MX
    block: IntervalBlock | None = None
    """The NLP as one interval function over the mesh (:mod:`planner.ocp.derivatives`)."""
    groups: np.ndarray | None = None
    """Per interval, its phase (``Transcription.build``'s ``length_groups``), or None."""

    @property
    def N(self) -> int:
        return len(self.fractions)

    # -- packing -----------------------------------------------------------------------
    def unpack(self, w: np.ndarray) -> dict[str, np.ndarray]:
        """Decision vector -> {"X": nx x (N+1), "inner": n_inner x N, "U": nu x N, "h": N, "T"}."""
        w = np.asarray(w, dtype=float).ravel()
        out = {name: w[idx] for name, idx in self.index.items()}
        if self.optimize_lengths:
            out["h"] = out.pop("H").ravel()
            out["T"] = float(np.sum(out["h"]))
        else:
            T = float(out.pop("T")[0]) if "T" in out else float(self.ocp.T)
            out["T"] = T
            out["h"] = T * self.fractions
        return out

    def pack(self, values: dict[str, np.ndarray]) -> np.ndarray:
        w = np.zeros(self.w.numel())
        for name, idx in self.index.items():
            if name == "T":
                w[idx] = values["T"]
            elif name == "H":
                w[idx] = np.asarray(values["h"]).reshape(idx.shape)
            else:
                w[idx] = np.asarray(values[name]).reshape(idx.shape)
        return w

    def breaks(self, values: dict[str, np.ndarray]) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum(values["h"])])

    def variable_scale(self) -> np.ndarray:
        """The typical magnitude of every decision variable (the OCP's ``x_scale``, ``u_scale``,
        ``T_scale``; 1 where it gives none): the solver works in w / scale."""
        ocp, scale = self.ocp, np.ones(self.w.numel())
        xs = np.ones(ocp.nx) if ocp.x_scale is None else ocp.x_scale
        us = np.ones(ocp.nu) if ocp.u_scale is None else ocp.u_scale
        for name, idx in self.index.items():
            if name in ("X", "inner"):
                scale[idx] = np.resize(xs, idx.shape[0])[:, None]
            elif name == "U":
                scale[idx] = us[:, None]
            elif name == "T" and ocp.T_scale is not None:
                scale[idx] = ocp.T_scale
            elif name == "H" and ocp.T_scale is not None:
                scale[idx] = ocp.T_scale / self.N
        return scale

    def guess(self, state: Guess, control: Guess, T: float) -> np.ndarray:
        """Decision vector sampling x(t) and u(t) (functions of a time array) on a horizon T."""
        h = T * self.fractions
        breaks = np.concatenate([[0.0], np.cumsum(h)])
        X = np.atleast_2d(state(breaks)).T
        U = np.atleast_2d(control(breaks[:-1] + 0.5 * h)).T.reshape(self.ocp.nu, self.N)
        inner = self.method.guess_inner(self.ocp, state, breaks, U)
        return self.pack({"X": X, "inner": inner, "U": U, "h": h, "T": T})

    # -- solution as piecewise polynomials ---------------------------------------------
    def state_pp(self, values: dict[str, np.ndarray]) -> tuple[PPoly, np.ndarray]:
        """(state piecewise polynomial, knots = interval boundaries)."""
        breaks = self.breaks(values)
        return self.method.state_pp(self.ocp, values, breaks), breaks

    def control_values(self, values: dict[str, np.ndarray]) -> np.ndarray:
        return values["U"].T  # N x nu


class Transcription(ABC):
    """A way to discretize an OCP on a mesh; see the module docstring."""

    name: str = "transcription"

    @abstractmethod
    def inner_states(self) -> np.ndarray:
        """Normalized times in (0, 1] of the interval's interior state variables."""

    @abstractmethod
    def interval_function(self, ocp: OCP) -> ca.Function:
        """SX function (xk, xnext, Z, u, h, p) -> (equalities, path values, cost terms), where Z
        (nx x len(inner_states)) holds the interior states."""

    @abstractmethod
    def state_pp(self, ocp: OCP, values: dict[str, np.ndarray], breaks: np.ndarray) -> PPoly:
        """The state of a solution, exactly as this transcription represents it."""

    def guess_inner(self, ocp: OCP, state: Guess, breaks: np.ndarray, U: np.ndarray) -> np.ndarray:
        taus = self.inner_states()
        if len(taus) == 0:
            return np.zeros((0, len(breaks) - 1))
        times = (breaks[:-1, None] + np.outer(np.diff(breaks), taus)).ravel()  # interval-major
        Z = np.atleast_2d(state(times))  # (N*m) x nx, interval-major
        N, m = len(breaks) - 1, len(taus)
        return Z.reshape(N, m * ocp.nx).T  # column k: the interval's interior states stacked

    # Longer than 80 lines: the NLP's variable layout, constraints and bounds are built in one pass
    # so that their index arithmetic stays side by side; split it only with a bit-for-bit check.
    def build(
        self,
        ocp: OCP,
        fractions: np.ndarray,
        optimize_lengths: bool = False,
        length_bounds: tuple[float, float] = (0.2, 5.0),
        absolute_length_bounds: tuple[float, float] | None = None,
        length_groups: np.ndarray | None = None,
    ) -> Discretization:
        """The NLP on a mesh of interval fractions (summing to 1).

        With ``optimize_lengths`` the interval lengths h_k are variables, bounded relative to
        the mean length (``length_bounds`` times T s_k) or absolutely
        (``absolute_length_bounds`` [s]); otherwise h_k = T s_k.

        ``length_groups`` (one integer per interval; implies ``optimize_lengths``): the mesh is
        made of phases, runs of intervals with the same group number, each with a free duration
        and its intervals in their given proportions (h_k s_k+1 = h_k+1 s_k within a run, linear
        and sparse): the phase boundaries move to where the solution switches. No
        relative bounds (their rows hold every h through T); h_k >= 1e-6 s.
        """
        fractions = np.asarray(fractions, dtype=float)
        fractions = fractions / fractions.sum()
        if ocp.phases and length_groups is None:
            length_groups = phase_groups(len(fractions), len(ocp.phases))
        if ocp.phases and int(np.max(length_groups)) + 1 != len(ocp.phases):
            raise ValueError(
                f"length_groups name {int(np.max(length_groups)) + 1} phases; the OCP has {len(ocp.phases)}"
            )
        if length_groups is not None:
            length_groups = np.asarray(length_groups, dtype=np.int64)
            if length_groups.shape != fractions.shape:
                raise ValueError(
                    f"length_groups has {length_groups.size} entries for {fractions.size} intervals"
                )
            optimize_lengths = True
            absolute_length_bounds = absolute_length_bounds or (1e-6, np.inf)  # > IPOPT's bound relaxation
        N, nx, nu = len(fractions), ocp.nx, ocp.nu
        m = len(self.inner_states())
        n_inner = nx * m
        stage = nx + n_inner + nu + (1 if optimize_lengths else 0)
        n_w = N * stage + nx + (1 if (ocp.free_time and not optimize_lengths) else 0)

        offsets = np.arange(N) * stage
        index = {
            "X": np.concatenate(
                [offsets[None, :] + np.arange(nx)[:, None], N * stage + np.arange(nx)[:, None]], axis=1
            ),
            "inner": offsets[None, :] + nx + np.arange(n_inner)[:, None],
            "U": offsets[None, :] + nx + n_inner + np.arange(nu)[:, None],
        }
        if optimize_lengths:
            index["H"] = (offsets + nx + n_inner + nu)[None, :]
        elif ocp.free_time:
            index["T"] = np.array([N * stage + nx])

        w = ca.MX.sym("w", n_w)
        n_weights = 1 + len(ocp.cost_names)
        p = ca.MX.sym("p", n_weights)

        def take(idx: np.ndarray) -> ca.MX:
            return ca.reshape(w[idx.ravel(order="F").tolist()], idx.shape[0], idx.shape[1])

        X, Z, U = take(index["X"]), take(index["inner"]), take(index["U"])
        if optimize_lengths:
            H = take(index["H"])
            T = ca.sum2(H)
        else:
            T = w[int(index["T"][0])] if ocp.free_time else ca.MX(float(ocp.T))
            H = T * ca.DM(fractions).T

        interval = self.interval_function(ocp)
        eq, path, cost = interval.map(N)(X[:, :N], X[:, 1:], Z, U, H, ca.repmat(p, 1, N))
        n_eq, n_path = eq.size1(), path.size1()
        g_stage = ca.vertcat(eq, path)
        path_fn, path_lo, path_hi = ocp.path_function()
        n_path_nodes = n_path // max(len(path_lo), 1) if len(path_lo) else 0
        lbg_stage = np.concatenate([np.zeros(n_eq), np.tile(path_lo, n_path_nodes)])
        ubg_stage = np.concatenate([np.zeros(n_eq), np.tile(path_hi, n_path_nodes)])
        g = [ca.vec(g_stage)]
        lbg = [np.tile(lbg_stage, N)]
        ubg = [np.tile(ubg_stage, N)]
        if path_fn is not None:  # the final node, with the last interval's control
            g.append(path_fn(X[:, N], U[:, N - 1]))
            lbg.append(path_lo)
            ubg.append(path_hi)
        for constraints, x in ((ocp.initial, X[:, 0]), (ocp.final, X[:, N])):
            for c in constraints:
                g.append(c.function(x))
                lbg.append(c.lower)
                ubg.append(c.upper)
        if optimize_lengths and absolute_length_bounds is None:
            # relative bounds: lo s_k T <= h_k <= hi s_k T (linear in h)
            lo, hi = length_bounds
            g.append(ca.vec(H) - T * ca.DM(fractions) * lo)
            lbg.append(np.zeros(N))
            ubg.append(np.full(N, np.inf))
            g.append(ca.vec(H) - T * ca.DM(fractions) * hi)
            lbg.append(np.full(N, -np.inf))
            ubg.append(np.zeros(N))
        if length_groups is not None:  # proportional lengths within each phase
            same = np.flatnonzero(length_groups[1:] == length_groups[:-1])
            if len(same):
                Hv = ca.vec(H)
                g.append(
                    Hv[same.tolist()] * ca.DM(fractions[same + 1])
                    - Hv[(same + 1).tolist()] * ca.DM(fractions[same])
                )
                lbg.append(np.zeros(len(same)))
                ubg.append(np.zeros(len(same)))
        if optimize_lengths and ocp.free_time:
            g.append(T)
            lbg.append([ocp.T_bounds[0]])
            ubg.append([ocp.T_bounds[1]])
        elif optimize_lengths:
            g.append(T - ocp.T)
            lbg.append([0.0])
            ubg.append([0.0])

        cost_terms = ca.sum2(cost)
        f = p[0] * T + (ca.dot(p[1:], cost_terms) if cost.size1() else 0)
        block = self._block(ocp, interval, index, fractions, optimize_lengths, n_w, g[1:])

        lbw, ubw = np.full(n_w, -np.inf), np.full(n_w, np.inf)
        lbw[index["X"]] = np.tile(ocp.x_lower[:, None], (1, N + 1))
        ubw[index["X"]] = np.tile(ocp.x_upper[:, None], (1, N + 1))
        lbw[index["X"][:, 0]] = np.maximum(ocp.x_lower, ocp.x0_lower)
        ubw[index["X"][:, 0]] = np.minimum(ocp.x_upper, ocp.x0_upper)
        lbw[index["X"][:, N]] = np.maximum(ocp.x_lower, ocp.xT_lower)
        ubw[index["X"][:, N]] = np.minimum(ocp.x_upper, ocp.xT_upper)
        if m:
            lbw[index["inner"]] = np.tile(np.tile(ocp.x_lower, m)[:, None], (1, N))
            ubw[index["inner"]] = np.tile(np.tile(ocp.x_upper, m)[:, None], (1, N))
        lbw[index["U"]] = np.tile(ocp.u_lower[:, None], (1, N))
        ubw[index["U"]] = np.tile(ocp.u_upper[:, None], (1, N))
        if optimize_lengths:
            lo, hi = absolute_length_bounds or (0.0, np.inf)
            lbw[index["H"]], ubw[index["H"]] = lo, hi
        elif ocp.free_time:
            lbw[index["T"]], ubw[index["T"]] = ocp.T_bounds
        if ocp.phases:
            _phase_bounds(ocp, index, length_groups, lbw, ubw)

        return Discretization(
            method=self,
            ocp=ocp,
            fractions=fractions,
            optimize_lengths=optimize_lengths,
            w=w,
            p=p,
            f=f,
            g=ca.vertcat(*g),
            lbw=lbw,
            ubw=ubw,
            lbg=np.concatenate([np.asarray(v, dtype=float).ravel() for v in lbg]),
            ubg=np.concatenate([np.asarray(v, dtype=float).ravel() for v in ubg]),
            index=index,
            cost_terms=cost_terms,
            block=block,
            groups=None if length_groups is None else np.asarray(length_groups, dtype=np.int64),
        )

    @staticmethod
    def _block(
        ocp: OCP, interval: ca.Function, index, fractions, optimize_lengths, n_w, rest
    ) -> IntervalBlock:
        """The interval function of the local variables v = (x_k, x_k+1, interior states, u_k[,
        T or h_k]) and a constant s (h = s T, s h_k, or s itself when T is fixed)."""
        N, nx = len(fractions), ocp.nx
        parts = [index["X"][:, :N], index["X"][:, 1:], index["inner"], index["U"]]
        horizon = np.zeros(n_w)
        if optimize_lengths:
            parts.append(index["H"])
            scale = np.ones(N)
            horizon[index["H"].ravel()] = 1.0
        elif "T" in index:
            parts.append(np.repeat(index["T"][None, :], N, axis=1))
            scale = fractions.copy()
            horizon[index["T"]] = 1.0
        else:
            scale = float(ocp.T) * fractions
        local = np.concatenate([np.asarray(a, dtype=np.int64).reshape(-1, N) for a in parts], axis=0)
        n_inner, nu = index["inner"].shape[0], index["U"].shape[0]
        v, s = ca.SX.sym("v", local.shape[0]), ca.SX.sym("s")
        q = ca.SX.sym("p", interval.size1_in(5))
        cuts = np.cumsum([0, nx, nx, n_inner, nu])
        h = s * v[-1] if len(parts) == 5 else s
        outputs = interval(*(v[int(a) : int(b)] for a, b in zip(cuts[:-1], cuts[1:])), h, q)
        function = ca.Function("interval", [v, s, q], outputs)
        fixed = 0.0 if (optimize_lengths or "T" in index) else float(ocp.T)
        rest = ca.vertcat(*rest) if rest else ca.MX(0, 1)
        return IntervalBlock(function, local, scale, rest, horizon, fixed)

    # shared by the interval functions
    @staticmethod
    def _symbols(ocp: OCP, m: int):
        nx, nu = ocp.nx, ocp.nu
        return (
            ca.SX.sym("xk", nx),
            ca.SX.sym("xnext", nx),
            ca.SX.sym("z", nx * m),
            ca.SX.sym("u", nu),
            ca.SX.sym("h"),
            ca.SX.sym("p", 1 + len(ocp.cost_names)),
        )

    @staticmethod
    def _costs(ocp: OCP, x, u) -> ca.SX:
        return (
            ca.vertcat(*[L(x, u) for L in ocp.running_costs.values()]) if ocp.running_costs else ca.SX(0, 1)
        )


class Collocation(Transcription):
    """Direct collocation on Legendre-Gauss-Radau (``"radau"``) or Legendre points of degree d."""

    def __init__(self, degree: int = 3, scheme: str = "radau") -> None:
        if scheme not in ("radau", "legendre"):
            raise ValueError(f"collocation scheme must be 'radau' or 'legendre', got {scheme!r}")
        if not 1 <= degree <= 9:
            raise ValueError(f"collocation degree must be within 1..9, got {degree}")
        self.degree = degree
        self.scheme = scheme
        self.name = f"{scheme}{degree}"
        self.tau = np.array(ca.collocation_points(degree, scheme))
        self.nodes = np.concatenate([[0.0], self.tau])
        self.C, self.D, self.Q, _ = lagrange_matrices(self.nodes)

    def inner_states(self) -> np.ndarray:
        return self.tau

    def interval_function(self, ocp: OCP) -> ca.Function:
        d = self.degree
        xk, xnext, z, u, h, p = self._symbols(ocp, d)
        Z = ca.horzcat(xk, ca.reshape(z, ocp.nx, d))
        eq, path, cost = [], [], 0
        path_fn, _, _ = ocp.path_function()
        if path_fn is not None:
            path.append(path_fn(xk, u))
        for j in range(1, d + 1):
            xj = Z[:, j]
            eq.append(h * ocp.dynamics(xj, u) - ca.mtimes(Z, ca.DM(self.C[:, j])))
            if path_fn is not None:
                path.append(path_fn(xj, u))
            cost = cost + h * float(self.Q[j]) * self._costs(ocp, xj, u)
        # Q[0] is zero for Radau; for Legendre it weights the start point as well
        if abs(self.Q[0]) > 1e-14:
            cost = cost + h * float(self.Q[0]) * self._costs(ocp, xk, u)
        eq.append(xnext - ca.mtimes(Z, ca.DM(self.D)))
        out = [
            ca.vertcat(*eq),
            ca.vertcat(*path) if path else ca.SX(0, 1),
            cost if ocp.running_costs else ca.SX(0, 1),
        ]
        return ca.Function("collocation_interval", [xk, xnext, z, u, h, p], out).expand()

    def state_pp(self, ocp: OCP, values: dict[str, np.ndarray], breaks: np.ndarray) -> PPoly:
        N, d, nx = len(breaks) - 1, self.degree, ocp.nx
        Z = values["inner"].reshape(nx, d, N, order="F")  # (nx, d, N)
        nodes_values = np.concatenate([values["X"][:, None, :N], Z], axis=1).transpose(
            2, 1, 0
        )  # (N, d+1, nx)
        return _pp_from_nodes(breaks, self.nodes, nodes_values)


class HermiteSimpson(Transcription):
    """Separated Hermite-Simpson collocation (midpoint states are variables)."""

    name = "hermite_simpson"

    def inner_states(self) -> np.ndarray:
        return np.array([0.5])

    def interval_function(self, ocp: OCP) -> ca.Function:
        xk, xnext, xm, u, h, p = self._symbols(ocp, 1)
        f = ocp.dynamics
        fk, fn, fm = f(xk, u), f(xnext, u), f(xm, u)
        eq = ca.vertcat(
            xm - (0.5 * (xk + xnext) + h / 8 * (fk - fn)),
            xnext - xk - h / 6 * (fk + 4 * fm + fn),
        )
        path_fn, _, _ = ocp.path_function()
        path = ca.vertcat(path_fn(xk, u), path_fn(xm, u)) if path_fn is not None else ca.SX(0, 1)
        cost = (
            h / 6 * (self._costs(ocp, xk, u) + 4 * self._costs(ocp, xm, u) + self._costs(ocp, xnext, u))
            if ocp.running_costs
            else ca.SX(0, 1)
        )
        return ca.Function("hermite_simpson_interval", [xk, xnext, xm, u, h, p], [eq, path, cost]).expand()

    def state_pp(self, ocp: OCP, values: dict[str, np.ndarray], breaks: np.ndarray) -> PPoly:
        X, U = values["X"], values["U"]
        N = len(breaks) - 1
        # piecewise: each interval's cubic uses the derivatives with that interval's control
        c = np.zeros((4, N, ocp.nx))
        for k in range(N):
            f0 = np.asarray(ocp.dynamics(X[:, k], U[:, k])).ravel()
            f1 = np.asarray(ocp.dynamics(X[:, k + 1], U[:, k])).ravel()
            piece = hermite_pp(breaks[k : k + 2], np.vstack([X[:, k], X[:, k + 1]]), np.vstack([f0, f1]))
            c[:, k, :] = piece.c[:, 0, :]
        from scipy.interpolate import PPoly

        return PPoly(c, breaks)


class MultipleShooting(Transcription):
    """Direct multiple shooting with M RK4 sub-steps per interval."""

    def __init__(self, rk4_steps: int = 4) -> None:
        if rk4_steps < 1:
            raise ValueError(f"rk4_steps must be >= 1, got {rk4_steps}")
        self.rk4_steps = rk4_steps
        self.name = f"multiple_shooting_rk4x{rk4_steps}"

    def inner_states(self) -> np.ndarray:
        return np.zeros(0)

    def interval_integrator(self, ocp: OCP) -> ca.Function:
        """SX function (x, u, h) -> (x at every sub-step (nx x M+1), integrated cost terms): M
        :func:`~planner.ocp.integrators.rk4` steps of h / M [s] on the state augmented by the
        running costs, so that the costs are integrated by the same formula."""
        x0, u, h = ca.SX.sym("x", ocp.nx), ca.SX.sym("u", ocp.nu), ca.SX.sym("h")
        nx, n_c = ocp.nx, len(ocp.running_costs)
        f = ocp.dynamics
        if n_c:
            xa = ca.SX.sym("x", nx + n_c)
            rhs = ca.vertcat(f(xa[:nx], u), self._costs(ocp, xa[:nx], u))
            f = ca.Function("dynamics_and_costs", [xa, u], [rhs])
        dt = h / self.rk4_steps
        z, xs = ca.vertcat(x0, ca.SX.zeros(n_c)), [x0]
        for _ in range(self.rk4_steps):
            z = rk4(f, z, u, dt)
            xs.append(z[:nx])
        return ca.Function("rk4_substeps", [x0, u, h], [ca.horzcat(*xs), z[nx:]])

    def interval_function(self, ocp: OCP) -> ca.Function:
        xk, xnext, z, u, h, p = self._symbols(ocp, 0)
        xs, q = self.interval_integrator(ocp)(xk, u, h)
        path_fn, _, _ = ocp.path_function()
        path = path_fn(xk, u) if path_fn is not None else ca.SX(0, 1)
        cost = q if ocp.running_costs else ca.SX(0, 1)
        return ca.Function(
            "shooting_interval", [xk, xnext, z, u, h, p], [xnext - xs[:, -1], path, cost]
        ).expand()

    def state_pp(self, ocp: OCP, values: dict[str, np.ndarray], breaks: np.ndarray) -> PPoly:
        integrate = self.interval_integrator(ocp)
        X, U, M = values["X"], values["U"], self.rk4_steps
        times, states, derivs = [], [], []
        tiny = 1e-9 * max(breaks[-1] - breaks[0], 1e-9)
        for k in range(len(breaks) - 1):
            if breaks[k + 1] - breaks[k] <= tiny and times:
                continue  # a vanished arc (switching-time search): nothing to represent
            xs = np.asarray(integrate(X[:, k], U[:, k], breaks[k + 1] - breaks[k])[0])
            ts = np.linspace(breaks[k], breaks[k + 1], M + 1)
            for i in range(M + 1):
                if i == 0 and times:
                    continue  # the shared node: keep the previous interval's end for C0 ...
                times.append(ts[i])
                states.append(xs[:, i])
                derivs.append(np.asarray(ocp.dynamics(xs[:, i], U[:, k])).ravel())
        # ... which differs from X[:, k+1] only by the NLP's constraint tolerance
        times, states, derivs = np.array(times), np.array(states), np.array(derivs)
        keep = np.concatenate([[True], np.diff(times) > tiny])  # drop sub-steps of vanishing arcs
        return hermite_pp(times[keep], states[keep], derivs[keep])


def make_transcription(method: str, degree: int = 3, rk4_steps: int = 4) -> Transcription:
    """A transcription by name: ``radau``, ``legendre``, ``hermite_simpson``, ``multiple_shooting``."""
    if method in ("radau", "legendre"):
        return Collocation(degree, method)
    if method == "hermite_simpson":
        return HermiteSimpson()
    if method == "multiple_shooting":
        return MultipleShooting(rk4_steps)
    raise ValueError(
        f"unknown transcription {method!r}; expected radau, legendre, hermite_simpson, multiple_shooting"
    )
