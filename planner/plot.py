"""Plots of trajectories (PNG, matplotlib's Agg backend): angles, velocities, torques, energy and
a stroboscopic drawing of the arm."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from ._atomic import write_atomic  # noqa: E402


def _save(fig, path: Path) -> Path:
    def fill(f):
        fig.savefig(f, format="png", dpi=110, bbox_inches="tight")

    write_atomic(path, fill)
    plt.close(fig)
    return path


def _series(ax, t, values, names, ylabel, others=()):
    for k, name in enumerate(names):
        line = ax.plot(t, values[:, k], label=name)[0]
        for label, (t2, v2) in others:
            ax.plot(t2, v2[:, k], "--", color=line.get_color(), alpha=0.6, label=f"{name} ({label})")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def plot_trajectory(
    trajectory, robot, directory: str | Path, dt: float = 0.005, compare: Sequence = ()
) -> list[Path]:
    """Write angles.png, velocities.png, torques.png, energy.png and strobe.png.

    ``compare`` holds (label, trajectory) pairs drawn dashed (e.g. the rewinding baseline).
    """
    directory = Path(directory)
    s = trajectory.resample(dt)
    others = [(label, other.resample(dt)) for label, other in compare]
    paths = []
    for name, attr, ylabel in (("angles", "q", "q [rad]"), ("velocities", "v", "v [rad/s]")):
        fig, ax = plt.subplots(figsize=(7, 3.5))
        _series(
            ax,
            s.t,
            getattr(s, attr),
            trajectory.joint_names,
            ylabel,
            [(lbl, (o.t, getattr(o, attr))) for lbl, o in others],
        )
        paths.append(_save(fig, directory / f"{name}.png"))
    fig, ax = plt.subplots(figsize=(7, 3.5))
    _series(ax, s.t, s.u, trajectory.actuated, "u [N m]", [(lbl, (o.t, o.u)) for lbl, o in others])
    paths.append(_save(fig, directory / "torques.png"))

    fig, ax = plt.subplots(figsize=(7, 3.5))
    energy = [robot.energy(q, v) for q, v in zip(s.q, s.v)]
    ax.plot(s.t, energy, label="planned")
    for label, o in others:
        ax.plot(o.t, [robot.energy(q, v) for q, v in zip(o.q, o.v)], "--", label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("E = T + V [J]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    paths.append(_save(fig, directory / "energy.png"))
    paths.append(plot_strobe(trajectory, robot, directory / "strobe.png"))
    return paths


def arm_points(robot, q: np.ndarray) -> np.ndarray:
    """World positions of the joints and the last frame (rows) at configuration q."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    points = [data.oMi[j].translation.copy() for j in range(1, robot.model.njoints)]
    points.append(data.oMf[robot.model.nframes - 1].translation.copy())
    return np.array(points)


def plot_strobe(trajectory, robot, path: str | Path, frames: int = 24) -> Path:
    """The arm drawn at evenly spaced times, in the plane it moves in."""
    t = np.linspace(trajectory.t0, trajectory.tf, frames)
    arms = np.array([arm_points(robot, q) for q in trajectory.q(t)])  # frames x points x 3
    spread = arms.reshape(-1, 3).std(axis=0)
    axes = np.sort(np.argsort(spread)[-2:])
    labels = "xyz"
    fig, ax = plt.subplots(figsize=(5, 5))
    colors = plt.cm.viridis(np.linspace(0, 1, frames))
    for arm, color in zip(arms, colors):
        ax.plot(arm[:, axes[0]], arm[:, axes[1]], "-o", color=color, ms=2, lw=1.2, alpha=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{labels[axes[0]]} [m]")
    ax.set_ylabel(f"{labels[axes[1]]} [m]")
    ax.set_title(f"{robot.name}: {trajectory.duration:.3f} s (dark: start, light: end)")
    ax.grid(alpha=0.3)
    return _save(fig, Path(path))


def plot_sweep(
    rows: Sequence[dict], fields: Sequence[str], directory: str | Path, title: str = ""
) -> list[Path]:
    """T* of a sweep's points against each swept field, one PNG per field
    (``final_time_vs_<field>.png``): solved points as dots coloured by the first other field,
    points that did not solve as crosses at their last T (where they have one)."""
    paths = []
    for name in fields:
        others = [f for f in fields if f != name]
        fig, ax = plt.subplots(figsize=(6, 4))
        solved = [r for r in rows if r.get("status") == "solved" and r.get("final_time") is not None]
        failed = [r for r in rows if r.get("status") != "solved" and r.get("final_time") is not None]
        x = np.array([r[name] for r in solved], dtype=float)
        y = np.array([r["final_time"] for r in solved], dtype=float)
        if others and solved:
            c = np.array([r[others[0]] for r in solved], dtype=float)
            dots = ax.scatter(x, y, c=c, cmap="viridis", s=22, zorder=3)
            fig.colorbar(dots, ax=ax, label=others[0])
        else:
            ax.scatter(x, y, s=22, zorder=3, label="solved")
        if failed:
            ax.scatter(
                [r[name] for r in failed],
                [r["final_time"] for r in failed],
                marker="x",
                color="tab:red",
                s=22,
                zorder=2,
                label="not solved (last T)",
            )
            ax.legend(fontsize=8)
        ax.set_xlabel(name)
        ax.set_ylabel("T* [s]")
        ax.set_title(title or f"T* against {name}")
        ax.grid(alpha=0.3)
        paths.append(_save(fig, Path(directory) / f"final_time_vs_{name}.png"))
    return paths
