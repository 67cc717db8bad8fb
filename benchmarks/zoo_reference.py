"""Brute-force reference optima of the robot zoo (issue 11, item 8): an independent multistart.

    nice -n 10 .venv/bin/python benchmarks/zoo_reference.py [--robots a,b] [--starts 100] [--seed 0]
    .venv/bin/python benchmarks/zoo_reference.py --problem FILE.yaml --out OUT.json [--starts 200]

Writes ``benchmarks/zoo_reference.json`` (atomically, after every robot) with the seed, the
settings and, per robot, the reference minimum T*, its cost, the mesh it converged on, the
number of starts, how many reached the best basin, the wall time and an independent check.

Independence. Nothing of planner's transcription, guesses, scaling or planning code is used:
only the robot model (``planner.tasks.load_robot(problem)``: its CasADi ``dynamics`` (x, u) ->
xdot, its numeric ``forward_dynamics_numeric`` (pin.aba), its ``effort_limit``) and the
problem file's boundary states, objective weights and horizon bounds. The transcription is a
plain Hermite-Simpson direct collocation written below (separated form: knot states, midpoint
states, controls at knots and midpoints, u piecewise quadratic), free final time, uniform mesh,
solved with IPOPT (exact Hessian, MUMPS) through ``casadi.nlpsol``:

    x_{k+1} - x_k = h/6 (f_k + 4 f_m + f_{k+1}),  x_m = (x_k + x_{k+1})/2 + h/8 (f_k - f_{k+1}),
    cost = w_time T + w_effort sum_k h/6 (|u_k|^2 + 4 |u_m|^2 + |u_{k+1}|^2),  h = T/N,
    |u| <= effort_limit at all knots and midpoints, T in [horizon.min, horizon.max],
    |v| <= the robot's velocity limits where it has any, c(q) >= lower at every knot and midpoint
    where the case has a path constraint (the zoo's have none). No joint position limits (the zoo's
    +-pi URDF limits are read as "no limit", see tests/zoo/README.md).

Scales taken from the robot (no tuning per robot): the hanging period
P = 2 pi sqrt(M11(q0) / (d g1/d q1)(q0)) (the arm swinging rigidly about joint 1; where nothing
restores the arm, a horizontal one, the rigid bang-bang time 2 sqrt(M11 max|qT - q0| / min u_max)
instead, as ``benchmarks/obstacles_reference.py`` uses it), the static
holding torque tau_hold_j = max_q |g_j(q)| on a grid, and the torque ratio
r = min_j effort_limit_j / tau_hold_j.

Random starts (``numpy.random.default_rng([seed, robot index])``, one stream per robot):
- T0 log-uniform in [0.3 P, P (2 + 1 / r)] (clipped to the horizon bounds): weak motors need
  more pumping swings;
- knot and midpoint angles q(s) = q0 + (qT - q0) s + sum_{j=1..4} a_j sin(j pi s) + e, with
  s = t / T0, a_j ~ Normal(0, (1.5 rad / j)^2) per joint and mode (zero at both ends), and
  e ~ Normal(0, (0.1 rad)^2) independent per point and joint (except the fixed ends);
  velocities the time derivative of the smooth part;
- controls uniform in [-effort_limit, effort_limit], independent at every knot and midpoint.
Each start is solved at a coarse N = max(40, ceil(12 Tmax0 / P)) (Tmax0 the top of the T0
range) with an iteration limit. The starts are clustered into basins (same cost to 1e-4 and
same T to 1e-3, relative); the best distinct basins (up to 3, those within 5 % of the best
cost) are re-solved, warm-started, on meshes of 2N, 4N, ... intervals until T changes by less
than 0.05 % between two meshes (IPOPT mu_init 1e-4 there, so that a warm start stays in its
basin; a basin whose T moves by more than 2 % on the first finer mesh is flagged ``jumped``). The reference is the best refined basin. A start "reached the
best basin" when its coarse cost is within 0.5 % of that basin's coarse cost; fewer than 3 such
starts -> ``reliable: false``.

Independent validation of the reference solution: its torque (linear interpolation through the
knot and midpoint values) is simulated open loop with scipy ``solve_ivp(DOP853, rtol = atol =
1e-10)`` on the numeric forward dynamics (pin.aba) over the first 25 % of the horizon and
compared with the collocation states at the knots there (an unstable swing-up diverges later:
this only confirms the transcription is faithful); and the Hermite-Simpson defect at the
interval midpoints, |x'_H(t_m) - f(x_H(t_m), u_m)| with x_H the cubic Hermite interpolant of the
knots, is reported (max over midpoints, q and v parts).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner import Problem  # noqa: E402
from planner.tasks import load_robot  # noqa: E402

ZOO = ROOT / "tests" / "zoo"
OUT = ROOT / "benchmarks" / "zoo_reference.json"

SETTINGS = {
    "transcription": "Hermite-Simpson, separated form, uniform mesh, u at knots and midpoints",
    "coarse_intervals": "max(40, ceil(12 * T0_max / P))",
    "coarse_ipopt": {"tol": 1e-6, "acceptable_tol": 1e-4, "max_iter": 200},
    "fine_ipopt": {"tol": 1e-9, "max_iter": 1000, "mu_init": 1e-4},
    "T0_range": "[0.3 P, P (2 + 1 / r)], log-uniform, clipped to the horizon bounds",
    "q_noise": "line + sum_{j=1..4} N(0, (1.5/j)^2) sin(j pi s) + N(0, 0.1^2) per point",
    "u": "uniform within the effort limits",
    "basin_cluster": {"cost_rel": 1e-4, "T_rel": 1e-3},
    "refine": {"max_basins": 3, "within_cost": 0.05, "T_change": 5e-4, "max_intervals": 1280},
    "hit_tolerance": 0.005,
    "reliable_min_hits": 3,
    "validation": "solve_ivp DOP853 rtol=atol=1e-10 over the first 25 % of T, u linear in time",
}


# ----------------------------------------------------------------------------- the problem
class Case:
    """A zoo problem: robot, boundary states, limits, weights and scales."""

    def __init__(self, name: str, path: Path | None = None):
        self.name = name
        self.problem = Problem.from_yaml(path or ZOO / f"{name}.yaml")
        self.path_constraint: ca.Function | None = None
        """q -> values that must be >= ``path_lower`` at every knot and midpoint (none in the zoo;
        ``benchmarks/obstacles_reference.py`` sets the obstacles' clearances)."""
        self.path_lower = 0.0
        self.robot = load_robot(self.problem)
        r = self.robot
        self.nq, self.nx, self.nu = r.nq, r.nx, r.nu
        task = self.problem.task
        self.x0 = np.r_[self._vector(task.initial.q, 0.0), self._vector(task.initial.v, 0.0)]
        self.xT = np.r_[self._vector(task.final.q, 0.0), self._vector(task.final.v, 0.0)]
        self.u_max = np.asarray(r.effort_limit, dtype=float)
        if not np.all(np.isfinite(self.u_max)):
            raise SystemExit(f"{name}: every actuated joint needs an effort limit")
        vmax = getattr(r, "velocity_limit", None)
        self.v_max = (
            np.full(self.nq, np.inf) if vmax is None else np.broadcast_to(np.asarray(vmax, float), (self.nq,)).copy()
        )
        obj = self.problem.objective
        if obj.energy:
            raise SystemExit(f"{name}: the energy term is not supported here")
        self.w_time, self.w_effort = float(obj.time), float(obj.effort)
        hz = self.problem.horizon
        if not hz.free:
            raise SystemExit(f"{name}: the zoo problems have a free final time")
        self.T_min, self.T_max = float(hz.min), float(hz.max)
        self.f = r.dynamics
        # scales from the robot
        q0, z = self.x0[: self.nq], np.zeros(self.nq)
        M11 = r.mass_matrix_numeric(q0)[0, 0]
        eps = 1e-6
        dq = np.zeros(self.nq)
        dq[0] = eps
        dg = (r.inverse_dynamics_numeric(q0 + dq, z, z)[0] - r.inverse_dynamics_numeric(q0 - dq, z, z)[0]) / (2 * eps)
        if dg > 0:
            self.period = 2 * math.pi * math.sqrt(M11 / dg)
        else:  # nothing restores the arm (a horizontal one): joint 1 moved rigidly, bang-bang
            move = float(np.max(np.abs(self.xT[: self.nq] - self.x0[: self.nq])))
            self.period = 2 * math.sqrt(M11 * move / float(np.min(self.u_max)))
        grid = np.linspace(-math.pi, math.pi, 73 if self.nq <= 2 else 37)
        hold = np.zeros(self.nu)
        for q in itertools.product(grid, repeat=self.nq):
            g = r.inverse_dynamics_numeric(np.array(q), z, z)
            hold = np.maximum(hold, np.abs(r.B.T @ g))
        self.hold = hold
        ratios = np.divide(self.u_max, hold, out=np.full(self.nu, np.inf), where=hold > 0)
        self.ratio = float(np.min(ratios))
        P = self.period
        self.T0_range = (
            max(self.T_min, 0.3 * P),
            min(self.T_max, P * (2.0 + 1.0 / self.ratio)),
        )
        self.N_coarse = max(40, math.ceil(12 * self.T0_range[1] / P))
        self.v_scale = 4 * math.pi / P

    def _vector(self, entries, default: float) -> np.ndarray:
        if entries is None:
            return np.full(self.nq, default)
        if isinstance(entries, (int, float)):
            return np.full(self.nq, float(entries))
        if isinstance(entries, dict):
            names = self.robot.joint_names
            return np.array([float(entries.get(n, default)) for n in names])
        values = [float(e) for e in entries]
        if len(values) != self.nq:
            raise SystemExit(f"{self.name}: boundary entry of length {len(values)}, expected {self.nq}")
        return np.array(values)


# ----------------------------------------------------------------------------- the NLP
class HermiteSimpson:
    """The NLP of one case on N uniform intervals, built once and solved from many starts.

    Decision vector: [T, X (nx x N+1), Xm (nx x N), U (nu x N+1), Um (nu x N)], with velocities
    divided by v_scale and torques by u_max (unit-size variables); the defects are scaled alike.
    """

    def __init__(self, case: Case, N: int, ipopt: dict):
        self.case, self.N = case, N
        nx, nu, nq = case.nx, case.nu, case.nq
        xs = ca.DM(np.r_[np.ones(nq), np.full(nq, case.v_scale)])
        us = ca.DM(case.u_max)
        T = ca.SX.sym("T")
        Xs = ca.SX.sym("X", nx, N + 1)
        Xms = ca.SX.sym("Xm", nx, N)
        Us = ca.SX.sym("U", nu, N + 1)
        Ums = ca.SX.sym("Um", nu, N)
        X = Xs * ca.repmat(xs, 1, N + 1)
        Xm = Xms * ca.repmat(xs, 1, N)
        U = Us * ca.repmat(us, 1, N + 1)
        Um = Ums * ca.repmat(us, 1, N)
        h = T / N
        F = case.f.map(N + 1)(X, U)
        Fm = case.f.map(N)(Xm, Um)
        Fk, Fk1 = F[:, :N], F[:, 1:]
        d1 = X[:, 1:] - X[:, :N] - h / 6 * (Fk + 4 * Fm + Fk1)
        d2 = Xm - (X[:, :N] + X[:, 1:]) / 2 - h / 8 * (Fk - Fk1)
        inv = ca.repmat(1 / xs, 1, N)
        g = ca.vertcat(ca.vec(d1 * inv), ca.vec(d2 * inv))
        n_eq = g.shape[0]
        if case.path_constraint is not None:
            points = ca.horzcat(X[:nq, :], Xm[:nq, :])
            g = ca.vertcat(g, ca.vec(case.path_constraint.map(2 * N + 1)(points)))
        u2 = ca.sum1(U**2)
        um2 = ca.sum1(Um**2)
        effort = ca.sum2(h / 6 * (u2[:, :N] + 4 * um2 + u2[:, 1:]))
        J = case.w_time * T + case.w_effort * effort
        w = ca.vertcat(T, ca.vec(Xs), ca.vec(Xms), ca.vec(Us), ca.vec(Ums))
        self.n = w.shape[0]
        opts = {
            "ipopt": {"print_level": 0, "sb": "yes", "mu_strategy": "adaptive", **ipopt},
            "print_time": False,
        }
        self.solver = ca.nlpsol("hs", "ipopt", {"x": w, "f": J, "g": g}, opts)
        self.ng = g.shape[0]
        self.n_eq = n_eq
        self.lbg = np.r_[np.zeros(n_eq), np.full(self.ng - n_eq, case.path_lower)]
        self.ubg = np.r_[np.zeros(n_eq), np.full(self.ng - n_eq, np.inf)]
        # bounds
        vmax_s = case.v_max / case.v_scale
        xlo = np.r_[np.full(nq, -np.inf), -vmax_s]
        xhi = np.r_[np.full(nq, np.inf), vmax_s]
        Xlo = np.tile(xlo[:, None], (1, N + 1))
        Xhi = np.tile(xhi[:, None], (1, N + 1))
        x0s, xTs = case.x0 / np.asarray(xs).ravel(), case.xT / np.asarray(xs).ravel()
        Xlo[:, 0] = Xhi[:, 0] = x0s
        Xlo[:, -1] = Xhi[:, -1] = xTs
        Xmlo, Xmhi = np.tile(xlo[:, None], (1, N)), np.tile(xhi[:, None], (1, N))
        self.lbx = np.r_[case.T_min, Xlo.ravel("F"), Xmlo.ravel("F"), -np.ones(nu * (2 * N + 1))]
        self.ubx = np.r_[case.T_max, Xhi.ravel("F"), Xmhi.ravel("F"), np.ones(nu * (2 * N + 1))]
        self.xs = np.asarray(xs).ravel()

    def pack(self, T: float, x_pts: np.ndarray, u_pts: np.ndarray) -> np.ndarray:
        """Decision vector from T and the 2N+1 points (knots and midpoints alternating)."""
        N, c = self.N, self.case
        xk, xm = x_pts[:, 0::2] / self.xs[:, None], x_pts[:, 1::2] / self.xs[:, None]
        uk, um = u_pts[:, 0::2] / c.u_max[:, None], u_pts[:, 1::2] / c.u_max[:, None]
        assert xk.shape[1] == N + 1 and xm.shape[1] == N
        return np.r_[T, xk.ravel("F"), xm.ravel("F"), uk.ravel("F"), um.ravel("F")]

    def unpack(self, w: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """T and the 2N+1 states and controls (physical units) at t = 0, h/2, h, ..., T."""
        N, c = self.N, self.case
        nx, nu = c.nx, c.nu
        i = 1
        xk = w[i : i + nx * (N + 1)].reshape((nx, N + 1), order="F") * self.xs[:, None]
        i += nx * (N + 1)
        xm = w[i : i + nx * N].reshape((nx, N), order="F") * self.xs[:, None]
        i += nx * N
        uk = w[i : i + nu * (N + 1)].reshape((nu, N + 1), order="F") * c.u_max[:, None]
        i += nu * (N + 1)
        um = w[i : i + nu * N].reshape((nu, N), order="F") * c.u_max[:, None]
        x = np.empty((nx, 2 * N + 1))
        u = np.empty((nu, 2 * N + 1))
        x[:, 0::2], x[:, 1::2] = xk, xm
        u[:, 0::2], u[:, 1::2] = uk, um
        return float(w[0]), x, u

    def solve(self, w0: np.ndarray) -> dict:
        t0 = time.perf_counter()
        try:
            sol = self.solver(x0=w0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        except RuntimeError as exc:  # an evaluation error IPOPT could not recover from
            return {"ok": False, "status": f"error: {exc}"[:80], "wall": time.perf_counter() - t0}
        stats = self.solver.stats()
        w = np.asarray(sol["x"]).ravel()
        f = float(sol["f"])
        ok = stats["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level") and np.isfinite(f)
        gv = np.asarray(sol["g"]).ravel()
        eq, path = gv[: self.n_eq], gv[self.n_eq :]
        viol = float(max(np.max(np.abs(eq), initial=0.0), np.max(self.lbg[self.n_eq :] - path, initial=0.0)))
        return {
            "ok": bool(ok and viol < 1e-5),
            "status": stats["return_status"],
            "iterations": int(stats["iter_count"]),
            "cost": f,
            "w": w,
            "T": float(w[0]),
            "violation": viol,
            "wall": time.perf_counter() - t0,
        }


# ----------------------------------------------------------------------------- starts
def random_start(case: Case, nlp: HermiteSimpson, rng: np.random.Generator) -> np.ndarray:
    N, nq = nlp.N, case.nq
    lo, hi = case.T0_range
    T0 = math.exp(rng.uniform(math.log(lo), math.log(hi)))
    s = np.linspace(0.0, 1.0, 2 * N + 1)
    dq = (case.xT[:nq] - case.x0[:nq])[:, None]
    a = rng.normal(0.0, 1.0, (nq, 4)) * (1.5 / np.arange(1, 5))[None, :]
    modes = np.sin(np.pi * np.arange(1, 5)[:, None] * s[None, :])
    dmodes = np.pi * np.arange(1, 5)[:, None] * np.cos(np.pi * np.arange(1, 5)[:, None] * s[None, :])
    q = case.x0[:nq, None] + dq * s[None, :] + a @ modes
    q[:, 1:-1] += rng.normal(0.0, 0.1, (nq, 2 * N - 1))
    v = (dq + a @ dmodes) / T0
    v[:, 0], v[:, -1] = case.x0[nq:], case.xT[nq:]
    vmax = case.v_max[:, None]
    v = np.clip(v, -0.99 * vmax, 0.99 * vmax)
    u = rng.uniform(-1.0, 1.0, (case.nu, 2 * N + 1)) * case.u_max[:, None]
    return nlp.pack(T0, np.vstack([q, v]), u)


def resample(nlp_from: HermiteSimpson, w: np.ndarray, nlp_to: HermiteSimpson) -> np.ndarray:
    """Warm start on another mesh: linear interpolation of the 2N+1 points in s = t / T."""
    T, x, u = nlp_from.unpack(w)
    s0 = np.linspace(0, 1, x.shape[1])
    s1 = np.linspace(0, 1, 2 * nlp_to.N + 1)
    xi = np.vstack([np.interp(s1, s0, row) for row in x])
    ui = np.vstack([np.interp(s1, s0, row) for row in u])
    return nlp_to.pack(T, xi, ui)


# ----------------------------------------------------------------------------- validation
def validate(case: Case, nlp: HermiteSimpson, w: np.ndarray) -> dict:
    T, x, u = nlp.unpack(w)
    N, nq = nlp.N, case.nq
    t = np.linspace(0.0, T, 2 * N + 1)
    r = case.robot

    def rhs(tt, y):
        uu = np.array([np.interp(tt, t, row) for row in u])
        return np.r_[y[nq:], r.forward_dynamics_numeric(y[:nq], y[nq:], uu)]

    t_end = 0.25 * T
    knots = t[0::2]
    sel = knots <= t_end + 1e-12
    sim = solve_ivp(rhs, (0.0, t_end), case.x0, method="DOP853", rtol=1e-10, atol=1e-10, t_eval=knots[sel])
    dev = np.abs(sim.y - x[:, 0::2][:, sel]) if sim.success else np.full((1, 1), np.inf)
    # midpoint defect of the cubic Hermite interpolant of the knots
    h = T / N
    xk = x[:, 0::2]
    fk = np.asarray(case.f(xk, u[:, 0::2]))
    xH = (xk[:, :-1] + xk[:, 1:]) / 2 + h / 8 * (fk[:, :-1] - fk[:, 1:])
    dxH = 3 / (2 * h) * (xk[:, 1:] - xk[:, :-1]) - (fk[:, :-1] + fk[:, 1:]) / 4
    fm = np.asarray(case.f(xH, u[:, 1::2]))
    defect = np.abs(dxH - fm)
    return {
        "sim_window_s": t_end,
        "sim_max_dev_q_rad": float(dev[:nq].max()),
        "sim_max_dev_v_rad_s": float(dev[nq:].max()) if dev.shape[0] > nq else float("inf"),
        "midpoint_defect_q_rad_s": float(defect[:nq].max()),
        "midpoint_defect_v_rad_s2": float(defect[nq:].max()),
        "max_abs_u_over_limit": float(np.max(np.abs(u) / case.u_max[:, None])),
        "max_abs_v_rad_s": float(np.max(np.abs(x[nq:]))),
    }


# ----------------------------------------------------------------------------- per robot
def reference(case: Case, starts: int, seed: int, index: int, log) -> dict:
    t_start = time.perf_counter()
    rng = np.random.default_rng([seed, index])
    coarse = HermiteSimpson(case, case.N_coarse, SETTINGS["coarse_ipopt"])
    build = time.perf_counter() - t_start
    results = []
    for k in range(starts):
        res = coarse.solve(random_start(case, coarse, rng))
        res["start"] = k
        results.append(res)
    ok = sorted((r for r in results if r["ok"]), key=lambda r: r["cost"])
    failed = {}
    for r in results:
        if not r["ok"]:
            failed[r["status"]] = failed.get(r["status"], 0) + 1
    log(
        f"  coarse N={coarse.N}: {len(ok)}/{starts} converged, best cost "
        f"{ok[0]['cost']:.6g} T={ok[0]['T']:.5g}" if ok else f"  coarse: none of {starts} converged"
    )
    if not ok:
        return {"error": "no start converged", "failed": failed}
    cl = SETTINGS["basin_cluster"]
    basins: list[dict] = []
    for r in ok:
        for b in basins:
            if abs(r["cost"] - b["cost"]) <= cl["cost_rel"] * abs(b["cost"]) and abs(r["T"] - b["T"]) <= cl["T_rel"] * b["T"]:
                b["members"] += 1
                break
        else:
            basins.append({"cost": r["cost"], "T": r["T"], "w": r["w"], "members": 1, "start": r["start"]})
    rf = SETTINGS["refine"]
    chosen = [b for b in basins if b["cost"] <= (1 + rf["within_cost"]) * basins[0]["cost"]][: rf["max_basins"]]
    nlps: dict[int, HermiteSimpson] = {coarse.N: coarse}
    refined = []
    for b in chosen:
        prev_nlp, w, T_prev = coarse, b["w"], b["T"]
        history = [(coarse.N, b["T"], b["cost"])]
        converged = False
        res = None
        while 2 * prev_nlp.N <= rf["max_intervals"]:
            N = 2 * prev_nlp.N
            if N not in nlps:
                nlps[N] = HermiteSimpson(case, N, SETTINGS["fine_ipopt"])
            nlp = nlps[N]
            res = nlp.solve(resample(prev_nlp, w, nlp))
            if not res["ok"]:
                history.append((N, None, res["status"]))
                break
            history.append((N, res["T"], res["cost"]))
            change = abs(res["T"] - T_prev) / T_prev
            prev_nlp, w, T_prev = nlp, res["w"], res["T"]
            if change < rf["T_change"] and len(history) >= 3:
                converged = True
                break
        refined.append({"basin": b, "nlp": prev_nlp, "w": w, "history": history, "converged": converged,
                        "cost": history[-1][2] if history[-1][1] is not None else math.inf,
                        "T": T_prev, "N": prev_nlp.N,
                        "jumped": len(history) > 1 and history[1][1] is not None
                        and abs(history[1][1] - history[0][1]) > 0.02 * history[0][1]})
        log(f"  basin cost {b['cost']:.6g} T={b['T']:.5g} ({b['members']} starts): " +
            ", ".join(f"N={n} T={t:.6g}" if t is not None else f"N={n} {c}" for n, t, c in history))
    best = min(refined, key=lambda r: (r["cost"] if r["history"][-1][1] is not None else math.inf))
    tol = SETTINGS["hit_tolerance"]
    hits = sum(1 for r in ok if r["cost"] <= (1 + tol) * best["basin"]["cost"])
    hits_any = sum(1 for r in ok if r["cost"] <= (1 + tol) * ok[0]["cost"])
    check = validate(case, best["nlp"], best["w"])
    wall = time.perf_counter() - t_start
    _, xb, _ = best["nlp"].unpack(best["w"])
    return {
        "T_star_s": best["T"],
        "cost": best["cost"],
        "effort_integral": (best["cost"] - case.w_time * best["T"]) / case.w_effort if case.w_effort else None,
        "intervals": best["N"],
        "mesh_converged": best["converged"],
        "refinement": [{"N": n, "T": t, "cost_or_status": c} for n, t, c in best["history"]],
        "starts": starts,
        "converged_starts": len(ok),
        "failed_starts": failed,
        "hits_within_0p5pct": hits,
        "hits_within_0p5pct_of_best_coarse": hits_any,
        "reliable": hits >= SETTINGS["reliable_min_hits"],
        "distinct_basins": len(basins),
        "basins_top": [{"cost": b["cost"], "T": b["T"], "starts": b["members"]} for b in basins[:6]],
        "refined_basins": [
            {"coarse_cost": r["basin"]["cost"], "coarse_T": r["basin"]["T"], "coarse_starts": r["basin"]["members"],
             "T": r["T"], "cost": r["cost"], "N": r["N"], "converged": r["converged"], "jumped": r["jumped"]}
            for r in refined
        ],
        "coarse_intervals": coarse.N,
        "coarse_median_iterations": float(np.median([r.get("iterations", 0) for r in results])),
        "coarse_median_solve_s": float(np.median([r["wall"] for r in results])),
        "build_s": build,
        "wall_s": wall,
        "scales": {
            "hanging_period_s": case.period,
            "holding_torque_Nm": case.hold.tolist(),
            "effort_limit_Nm": case.u_max.tolist(),
            "torque_ratio": case.ratio,
            "T0_range_s": list(case.T0_range),
        },
        "weights": {"time": case.w_time, "effort": case.w_effort},
        "validation": check,
        "velocity_limit_active": bool(np.any(np.abs(xb[case.nq :]) >= 0.999 * case.v_max[:, None])),
    }


def summary_line(entry: dict) -> str:
    """One line of a reference's figures (T*, cost, mesh, starts in the best basin, wall)."""
    return (
        f"  T*={entry['T_star_s']:.6g} cost={entry['cost']:.6g} N={entry['intervals']} "
        f"hits={entry['hits_within_0p5pct']}/{entry['starts']} wall={entry['wall_s']:.1f}s "
        f"sim dev q={entry['validation']['sim_max_dev_q_rad']:.2e}"
    )


def write_atomic(path: Path, data: dict) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(data, fh, indent=1, allow_nan=True)
        fh.write("\n")
    os.replace(tmp, path)


def main(argv=None) -> int:
    names = sorted(p.stem for p in ZOO.glob("*.yaml"))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", default=",".join(names), help="comma-separated zoo robot names")
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument(
        "--problem",
        type=Path,
        action="append",
        default=[],
        help="a minimum-time problem file outside the zoo (repeatable; its stem names it; use --out)",
    )
    args = ap.parse_args(argv)
    chosen = [n for n in args.robots.split(",") if n] if not args.problem else []
    for n in chosen:
        if n not in names:
            ap.error(f"unknown robot {n!r}; zoo robots are {names}")
    paths = {p.stem: p for p in args.problem}
    chosen += list(paths)
    data = {"seed": args.seed, "settings": SETTINGS, "robots": {}}
    if args.out.exists():
        try:
            old = json.loads(args.out.read_text())
            if old.get("seed") == args.seed and old.get("settings") == SETTINGS:
                data["robots"] = old.get("robots", {})
        except (OSError, ValueError):
            pass
    t0 = time.perf_counter()
    for name in chosen:
        index = names.index(name) if name in names else len(names) + list(paths).index(name)
        print(f"{name}:", flush=True)
        case = Case(name, paths.get(name))
        print(f"  P={case.period:.4g}s ratio={case.ratio:.3g} T0 in [{case.T0_range[0]:.3g}, {case.T0_range[1]:.3g}]",
              flush=True)
        entry = reference(case, args.starts, args.seed, index, lambda s: print(s, flush=True))
        entry["robot_index_in_seed"] = index
        data["robots"][name] = entry
        data["wall_s_this_run"] = time.perf_counter() - t0
        write_atomic(args.out, data)
        if "T_star_s" in entry:
            print(summary_line(entry), flush=True)
    print(f"total {time.perf_counter() - t0:.1f}s -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
