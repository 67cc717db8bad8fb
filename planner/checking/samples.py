"""The samples a check reads: times, q, v and the actuated torques u, from a CSV file (ours or
another tool's, through a column map) or from a :class:`~planner.trajectory.Trajectory`.

Our ``trajectory.csv`` has the columns ``t``, ``q_<joint>``, ``v_<joint>``, ``a_<joint>``,
``tau_<joint>`` (every joint, model order), ``u_<joint>`` (actuated joints) and ``brake_<joint>``
(braked joints), SI units. The check reads only ``t``, ``q_*``, ``v_*``, ``u_*`` and, where the
problem has brakes, ``brake_*``: it derives accelerations from its own spline and joint torques
from u, the brake torques and the robot's passive-force model, so that a file's own ``a`` and
``tau`` cannot vouch for themselves.

A column map names, for a canonical column, the file's column: ``time=time,q1=pos1,v1=vel1,
u2=tau2`` (the columns of a RealAIGym CSV ``time,pos1,pos2,vel1,vel2,tau1,tau2``, but not its
angles, whose q = 0 hangs down: ``planner check --format realaigym`` maps those, through
:func:`planner.interchange.from_realaigym`). Canonical names are ``t``
(or ``time``), ``q_<joint>`` / ``v_<joint>`` / ``u_<joint>``, or the short ``q<k>``, ``v<k>``,
``u<k>`` with k the 1-based joint number in model order. Unmapped canonical columns keep their
own names.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._csv import numeric_columns, read_rows
from ..errors import InputError


@dataclass(frozen=True)
class FileSamples:
    """The samples of a trajectory (rows are samples) [s, rad, rad/s, N m]."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    """Actuated joints' inputs, in the robot's ``actuated`` order."""
    source: str
    brake: np.ndarray | None = None
    """Brake torques of the braked joints (``brake_<joint>`` columns), in the order asked for."""


def parse_column_map(text: str | None) -> dict[str, str]:
    """``"time=time,q1=pos1"`` -> {"time": "time", "q1": "pos1"} (canonical -> file column)."""
    if not text:
        return {}
    out: dict[str, str] = {}
    for item in text.split(","):
        key, sep, value = (s.strip() for s in item.partition("="))
        if not sep or not key or not value:
            raise InputError(f"--columns: expected canonical=file_column, got {item.strip()!r}")
        if key in out:
            raise InputError(f"--columns: column {key!r} mapped twice")
        out[key] = value
    return out


def _canonical(key: str, joints: list[str]) -> str:
    if key in ("t", "time"):
        return "t"
    m = re.fullmatch(r"(q|v|u)_?(\d+)", key)
    if m and f"{m.group(1)}_{m.group(2)}" not in {f"{p}_{j}" for p in "qvu" for j in joints}:
        k = int(m.group(2))
        if not 1 <= k <= len(joints):
            raise InputError(
                f"--columns: {key!r}: joint number {k} out of range 1..{len(joints)} (joints {joints})"
            )
        return f"{m.group(1)}_{joints[k - 1]}"
    m = re.fullmatch(r"(q|v|u)_(.+)", key)
    if m and m.group(2) in joints:
        return key
    raise InputError(
        f"--columns: unknown canonical column {key!r}; expected t, q_<joint>, v_<joint>, u_<joint> or "
        f"q<k>, v<k>, u<k> with joints {joints}"
    )


def read_samples(
    path: str | Path,
    joints: list[str],
    actuated: list[str],
    column_map: dict[str, str] | None = None,
    brakes: list[str] | None = None,
) -> FileSamples:
    """Read t, q, v (every joint), u (actuated joints) and the brake torques of ``brakes``
    (``brake_<joint>``) from a CSV with a header row.

    Raises:
        InputError: a missing file or column, a non-numeric or non-finite value, fewer than 2
            rows, or times that do not increase; the message names the file, column and row.
    """
    path = Path(path)
    mapping = {_canonical(k, joints): v for k, v in (column_map or {}).items()}
    rows = read_rows(path, "trajectory file")
    header = [h.strip() for h in rows[0]]
    col = {name: i for i, name in enumerate(header)}
    brakes = list(brakes or [])
    wanted = (
        ["t"]
        + [f"q_{j}" for j in joints]
        + [f"v_{j}" for j in joints]
        + [f"u_{j}" for j in actuated]
        + [f"brake_{j}" for j in brakes]
    )
    index = {}
    for name in wanted:
        file_name = mapping.get(name, name)
        if file_name not in col:
            if name == "t" and "time" in col and "t" not in mapping:
                file_name = "time"
            else:
                via = f" (mapped from {name})" if name in mapping else ""
                raise InputError(
                    f"trajectory file '{path}': missing column '{file_name}'{via}; "
                    f"the file has {header}; map columns with --columns canonical=file_column"
                )
        index[name] = col[file_name]
    columns = [index[name] for name in wanted]
    data = numeric_columns(rows, columns, [header[i] for i in columns], path, "trajectory file")
    t = data[:, 0]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        r = int(bad[0]) + 3
        raise InputError(
            f"trajectory file '{path}': row {r}, column '{header[index['t']]}': times must increase, "
            f"got {t[bad[0] + 1]!r} after {t[bad[0]]!r}"
        )
    n, m = len(joints), 1 + 2 * len(joints) + len(actuated)
    return FileSamples(
        t=t,
        q=data[:, 1 : 1 + n],
        v=data[:, 1 + n : 1 + 2 * n],
        u=data[:, 1 + 2 * n : m],
        source=str(path),
        brake=data[:, m:],
    )


def samples_of_trajectory(
    trajectory, times: np.ndarray, joints: list[str], actuated: list[str], brakes: list[str] | None = None
) -> FileSamples:
    """The samples of a :class:`~planner.trajectory.Trajectory` at ``times`` (what its CSV
    would hold), in the robot's joint order."""
    if list(trajectory.brakes) != list(brakes or []):
        raise InputError(
            f"trajectory: braked joints {trajectory.brakes} do not match the problem's {list(brakes or [])}"
        )
    if list(trajectory.joint_names) != list(joints) or list(trajectory.actuated) != list(actuated):
        raise InputError(
            f"trajectory: joints {trajectory.joint_names} (actuated {trajectory.actuated}) do not match "
            f"the problem's robot: joints {joints} (actuated {actuated})"
        )
    x = trajectory.state(times)
    n = len(joints)
    return FileSamples(
        t=np.asarray(times, float),
        q=x[:, :n],
        v=x[:, n:],
        u=trajectory.u(times),
        source="trajectory",
        brake=trajectory.brake(times),
    )
