"""Generate the robot zoo of issue 11 item 8: URDFs, minimal problem files and the README table.

    .venv/bin/python tests/zoo/make_zoo.py

Every URDF except ``realaigym_acrobot.urdf`` (written by hand, see below) is made here with
``planner.robots.serial_chain`` (vertical plane, q = 0 straight up, uniform-rod-like links unless
stated). The effort limit of every actuated joint is ``ratio x`` its *static holding torque*:

    tau_hold_j = max over all configurations q of |g_j(q)|,

the largest gravity torque that actuated joint j must supply to hold the arm still in some
configuration (g = RNEA(q, 0, 0), evaluated here on a 361-point grid per joint, which is exact
for these chains: the maximum sits where the links are horizontal). For an Acrobot this is
m2 g lc2; for a Pendubot g (m1 lc1 + m2 (l1 + lc2)).

Effort weight rule: W = 1e-3 (10 N m / u_max)^2 with u_max the largest effort limit of the robot,
so that W u_max^2 = 0.1 on every robot and the effort term stays a regularization of the
minimum-time objective (T + W int u^2 dt).
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np

from planner import Robot, robots

HERE = Path(__file__).resolve().parent
G = 9.81


def rod(m: float, length: float) -> dict:
    return {"m": m, "L": length, "lc": length / 2, "I": m * length**2 / 12}


# name -> links, passive joint numbers, torque ratio, joint options (problem file), why
ZOO: dict[str, dict] = {
    "acrobot_tiny": dict(
        links=[rod(0.3, 0.2), rod(0.3, 0.2)], passive=[1], ratio=1.0,
        why="smallest scale (0.2 m / 0.3 kg), torque at the holding level",
    ),
    "acrobot_tiny_strong": dict(
        links=[rod(0.3, 0.2), rod(0.3, 0.2)], passive=[1], ratio=3.0,
        why="smallest scale, strongest motor (3x): short, fast swing-up",
    ),
    "acrobot_spong_weak": dict(
        links=[{"m": 1.0, "L": 1.0, "lc": 0.5, "I": 0.083}, {"m": 1.0, "L": 2.0, "lc": 1.0, "I": 0.33}],
        passive=[1], ratio=0.3,
        why="Spong's Acrobot (book Table 3.1) with the weakest motor (0.3x): many pumping swings",
    ),
    "acrobot_unit": dict(
        links=[rod(1.0, 1.0), rod(1.0, 1.0)], passive=[1], ratio=0.6,
        why="unit scale (1 m / 1 kg), motor below the holding torque",
    ),
    "acrobot_damped": dict(
        links=[rod(1.0, 1.0), rod(1.0, 1.0)], passive=[1], ratio=1.0,
        joints={"joint1": {"damping": 0.05}, "joint2": {"damping": 0.1, "armature": 0.05}},
        why="viscous damping on both joints and rotor inertia (armature) on the motor joint",
    ),
    "acrobot_large": dict(
        links=[rod(20.0, 2.0), rod(20.0, 2.0)], passive=[1], ratio=1.0,
        why="largest scale (2 m / 20 kg): torques of hundreds of N m, slow dynamics",
    ),
    "acrobot_large_strong": dict(
        links=[rod(20.0, 2.0), rod(20.0, 2.0)], passive=[1], ratio=3.0,
        why="largest scale, strongest motor (3x)",
    ),
    "pendubot_tiny": dict(
        links=[rod(0.3, 0.2), rod(0.3, 0.2)], passive=[2], ratio=0.5,
        why="smallest Pendubot, half the holding torque",
    ),
    "pendubot_unit_weak": dict(
        links=[rod(1.0, 1.0), rod(1.0, 1.0)], passive=[2], ratio=0.3,
        why="unit Pendubot with the weakest motor (0.3x): long pumping horizon",
    ),
    "pendubot_heavy_base": dict(
        links=[rod(20.0, 2.0), rod(2.0, 1.0)], passive=[2], ratio=1.0,
        why="mixed scale: 2 m / 20 kg base link, 1 m / 2 kg passive link (mass ratio 10)",
    ),
    "pendubot_large_strong": dict(
        links=[rod(20.0, 2.0), rod(20.0, 2.0)], passive=[2], ratio=3.0,
        why="largest Pendubot, strongest motor (3x)",
    ),
    "paa_three_link": dict(
        links=[rod(1.0, 0.5), rod(1.0, 0.5), rod(1.0, 0.5)], passive=[1], ratio=1.0,
        why="three links, passive base joint, two motors (PAA)",
    ),
}

# Written by hand in the style of the RealAIGym double pendulum (see its header comment).
HANDWRITTEN = {
    "realaigym_acrobot": dict(
        kind="Acrobot (hand-written URDF)",
        why="URDF as published benchmarks ship them: undeclared `world` parent, ±π revolute "
        "limits, `<transmission>`, off-COM inertial origins; q = 0 hangs down, goal q1 = π",
    )
}


def holding_torques(robot) -> np.ndarray:
    """max_q |g_j(q)| for every actuated joint j [N m] (grid of 361 points per joint)."""
    grid = np.linspace(-math.pi, math.pi, 361 if robot.nq <= 2 else 73)
    best = np.zeros(robot.nu)
    for q in itertools.product(grid, repeat=robot.nq):
        g = robot.inverse_dynamics_numeric(np.array(q), np.zeros(robot.nv), np.zeros(robot.nv))
        best = np.maximum(best, np.abs(robot.B.T @ g))
    return best


def problem_text(name: str, actuated: list[str], u_max: float, q0: list[str], qT: list[str],
                 joints: dict | None) -> str:
    weight = 1e-3 * (10.0 / u_max) ** 2
    extra = ""
    if joints:
        opts = ", ".join(f"{j}: {{{', '.join(f'{k}: {v}' for k, v in o.items())}}}" for j, o in joints.items())
        extra = f", joints: {{{opts}}}"
    return (
        f"name: {name}\n"
        f"robot: {{name: {name}.urdf, actuated: [{', '.join(actuated)}], gravity: 9.81{extra}}}\n"
        f"task: {{kind: swing_up, initial: {{q: [{', '.join(q0)}]}}, final: {{q: [{', '.join(qT)}]}}}}\n"
        f"objective: {{time: 1.0, effort: {weight:.4g}}}\n"
        "horizon: {T: free}\n"
    )


def main() -> None:
    rows = []
    for name, spec in ZOO.items():
        links, passive = spec["links"], spec["passive"]
        n = len(links)
        args = dict(
            n=n,
            masses=[lk["m"] for lk in links],
            lengths=[lk["L"] for lk in links],
            coms=[lk["lc"] for lk in links],
            inertias=[lk["I"] for lk in links],
            passive=passive,
            name=name,
            source="planner robot zoo (tests/zoo/make_zoo.py), issue 11 item 8",
        )
        probe = Robot.from_urdf(robots.serial_chain(**args), gravity=G)
        hold = holding_torques(probe)
        limits = spec["ratio"] * hold
        efforts = [0.0] * n
        for j, lim in zip(probe.actuated, limits):
            efforts[int(j.removeprefix("joint")) - 1] = round(float(lim), 4)
        robots.serial_chain(**args, effort_limits=efforts, path=HERE / f"{name}.urdf")
        u_max = max(e for e in efforts if e > 0)
        q0 = ["pi"] + ["0"] * (n - 1)
        qT = ["0"] * n
        (HERE / f"{name}.yaml").write_text(problem_text(name, probe.actuated, u_max, q0, qT, spec.get("joints")))
        kind = ("Acrobot" if passive == [1] and n == 2 else "Pendubot" if n == 2 else "PAA (3 links)")
        if spec.get("joints"):
            kind += " + damping, armature"
        rows.append(dict(
            name=name, kind=kind,
            L=" / ".join(f"{lk['L']:g}" for lk in links), m=" / ".join(f"{lk['m']:g}" for lk in links),
            limit=" / ".join(f"{e:.4g}" for e in efforts if e > 0),
            hold=" / ".join(f"{h:.4g}" for h in hold), ratio=spec["ratio"],
            W=1e-3 * (10.0 / u_max) ** 2, why=spec["why"],
        ))
    # the hand-written robot: limits read from its URDF
    rg = Robot.from_urdf(HERE / "realaigym_acrobot.urdf", gravity=G)
    hold = holding_torques(rg)
    u_max = float(rg.effort_limit.max())
    (HERE / "realaigym_acrobot.yaml").write_text(
        problem_text("realaigym_acrobot", rg.actuated, u_max, ["0", "0"], ["pi", "0"], None)
    )
    rows.append(dict(
        name="realaigym_acrobot", kind=HANDWRITTEN["realaigym_acrobot"]["kind"], L="0.3 / 0.2",
        m="0.608 / 0.63", limit=f"{u_max:.4g}", hold=f"{hold[0]:.4g}", ratio=round(u_max / hold[0], 3),
        W=1e-3 * (10.0 / u_max) ** 2, why=HANDWRITTEN["realaigym_acrobot"]["why"],
    ))
    table = [
        "| name | kind | link lengths [m] | masses [kg] | torque limit [N m] | holding torque [N m] | ratio | W | why |",
        "|---|---|---|---|---|---|---|---|---|",
    ] + [
        f"| {r['name']} | {r['kind']} | {r['L']} | {r['m']} | {r['limit']} | {r['hold']} | {r['ratio']:g} | "
        f"{r['W']:.4g} | {r['why']} |"
        for r in rows
    ]
    readme = HERE / "README.md"
    text = readme.read_text()
    start, end = "<!-- table start -->", "<!-- table end -->"
    head, rest = text.split(start)
    _, tail = rest.split(end)
    readme.write_text(head + start + "\n" + "\n".join(table) + "\n" + end + tail)
    print("\n".join(table))


if __name__ == "__main__":
    main()
