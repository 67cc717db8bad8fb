"""URDF writer for serial chains of rigid links (n-link Acrobots, Pendubots, PA^(n-1) arms), on a
fixed base or on the prismatic carriages of a Cartesian base (seed 001's PPR arm)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from .._atomic import write_atomic
from ..errors import RobotError


def _fmt(x: float) -> str:
    return f"{float(x):.12g}"


def _as_list(name: str, values, n: int) -> list:
    if np.ndim(values) == 0:
        return [values] * n
    values = list(values)
    if len(values) != n:
        raise RobotError(f"serial_chain: {name} has {len(values)} entries, expected n = {n}")
    return values


# Longer than 80 lines: most of it is the URDF template of one link, which reads best whole.
def serial_chain(
    n: int,
    masses: Sequence[float] | float,
    lengths: Sequence[float] | float,
    coms: Sequence[float] | float,
    inertias: Sequence[float | Sequence[float]] | float,
    passive: Sequence[int | str] = (),
    planar: bool = False,
    *,
    name: str = "serial_chain",
    source: str | None = None,
    effort_limits: Sequence[float] | float | None = None,
    path: str | Path | None = None,
    carriages: Sequence[float] = (),
) -> str:
    """URDF text of an n-link serial chain of revolute joints, and optionally write it to ``path``.

    The joints are written as URDF ``continuous`` joints (no position limit; velocity="0", i.e.
    unspecified), which :meth:`planner.Robot.from_urdf` reads as revolute joints without limits.

    Joints are ``joint1`` .. ``jointn`` (joint 1 at the base), links ``link1`` .. ``linkn``, and
    a massless frame ``tip`` sits at the far end of link n.

    Conventions (book chapter 2): q_i is the angle of link i relative to link i-1 and all angles
    are zero with the arm straight.
    - ``planar=False`` (vertical plane, gravity along -z): joint axes +y, links along +z at
      q = 0, so q = 0 is straight up and the COM of link 1 is at (Lc1 sin q1, 0, Lc1 cos q1).
    - ``planar=True`` (horizontal plane, joint axes +z parallel to gravity, so gravity does no
      work): links along +y at q = 0, the end point at (-sum L_i sin(q1+..+qi), sum L_i cos(..))
      as in book (4.68).

    Args:
        n: number of links.
        masses: link masses [kg].
        lengths: link lengths [m] (joint to next joint).
        coms: joint-to-COM distances along the link [m].
        inertias: inertia about the COM [kg m^2]: one value (used for all three principal axes;
            only the joint-axis value matters for a planar chain) or (ixx, iyy, izz).
        passive: passive joints, by number (1 = the base joint) or name; the others get a
            ``<transmission>`` element, which :meth:`planner.Robot.from_urdf` reads as the
            actuation spec.
        planar: horizontal plane (see above) instead of vertical.
        name: the robot's name.
        source: where the parameters come from, written as a comment.
        effort_limits: actuator effort limits [N m] written to the URDF (default: 0, meaning
            unspecified).
        path: if given, the URDF is also written there (atomically).
        carriages: masses [kg] of one or two prismatic carriages under the chain (horizontal
            plane only; massless carriages with the first joint passive make a free-floating
            planar base): the first moves along world x, the second (on the first) along world y,
            as URDF ``prismatic`` joints without position limits. They take the first joint
            names: with two carriages, ``joint1`` (x [m]), ``joint2`` (y [m]) and the revolute
            joints from ``joint3``, and ``passive``, ``effort_limits`` (forces [N] for the
            carriages) count all of them. On carriages the chain lies along +x at q = 0, so the
            first link's angle is measured from the x axis (seed 001's PPR: COM of the link at
            (x + Lc cos q3, y + Lc sin q3)).
    """
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise RobotError(f"serial_chain: n must be a positive integer, got {n!r}")
    carriages = [float(m) for m in carriages]
    if len(carriages) > 2 or any(not m >= 0 for m in carriages):
        raise RobotError(f"serial_chain: carriages must be one or two masses >= 0 [kg], got {carriages}")
    if carriages and not planar:
        raise RobotError("serial_chain: carriages move in the horizontal plane: they need planar=True")
    slides = len(carriages)
    n_joints = n + slides
    masses = [float(m) for m in _as_list("masses", masses, n)]
    lengths = [float(v) for v in _as_list("lengths", lengths, n)]
    coms = [float(v) for v in _as_list("coms", coms, n)]
    inertias = _as_list("inertias", inertias, n)
    efforts = (
        [0.0] * n_joints
        if effort_limits is None
        else [float(e) for e in _as_list("effort_limits", effort_limits, n_joints)]
    )
    for label, values in (("masses", masses), ("lengths", lengths)):
        if any(v < 0 for v in values):
            raise RobotError(f"serial_chain: {label} must be >= 0, got {values}")
    if any(m <= 0 for m in masses):
        raise RobotError(f"serial_chain: masses must be > 0 [kg], got {masses}")
    joint_names = [f"joint{i + 1}" for i in range(n_joints)]
    passive_names = set()
    for p in passive:
        pname = p if isinstance(p, str) else f"joint{int(p)}"
        if pname not in joint_names:
            raise RobotError(f"serial_chain: passive joint {p!r} is not one of {joint_names}")
        passive_names.add(pname)

    axis = "0 0 1" if planar else "0 1 0"

    def along(d: float) -> str:
        return f"0 {_fmt(d)} 0" if planar else f"0 0 {_fmt(d)}"

    lines = ['<?xml version="1.0"?>', f'<robot name="{escape(name)}">']
    if source:
        lines.append(f"  <!-- Source: {escape(source)} -->")
    lines.append(
        "  <!-- "
        + (
            (
                f"Horizontal plane: {slides} prismatic carriage(s) along x, y, then joint axes +z, "
                "links along +x at q = 0."
                if slides
                else "Horizontal plane: joint axes +z, links along +y at q = 0."
            )
            if planar
            else "Vertical plane: joint axes +y, links along +z at q = 0 (straight up), gravity -z."
        )
        + " Passive joints: "
        + (", ".join(sorted(passive_names)) or "none")
        + ". -->"
    )
    lines.append('  <link name="base"/>')
    parent, offset = "base", 0.0
    turn = f"0 0 {-math.pi / 2!r}"  # on carriages: the chain's +y turned onto the world's +x
    for k, mass in enumerate(carriages):
        lines += [
            f'  <joint name="{joint_names[k]}" type="prismatic">',
            f'    <parent link="{parent}"/>',
            f'    <child link="carriage{k + 1}"/>',
            '    <origin xyz="0 0 0" rpy="0 0 0"/>',
            f'    <axis xyz="{("1 0 0", "0 1 0")[k]}"/>',
            f'    <limit effort="{_fmt(efforts[k])}" velocity="0"/>',
            "  </joint>",
            f'  <link name="carriage{k + 1}">',
            "    <inertial>",
            '      <origin xyz="0 0 0" rpy="0 0 0"/>',
            f'      <mass value="{_fmt(mass)}"/>',
            '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
            "    </inertial>",
            "  </link>",
        ]
        parent = f"carriage{k + 1}"
    for i in range(n):
        j = i + slides
        inertia = inertias[i]
        ixx, iyy, izz = (float(inertia),) * 3 if np.ndim(inertia) == 0 else (float(v) for v in inertia)
        lines += [
            f'  <joint name="{joint_names[j]}" type="continuous">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link{i + 1}"/>',
            f'    <origin xyz="{along(offset)}" rpy="{turn if slides and i == 0 else "0 0 0"}"/>',
            f'    <axis xyz="{axis}"/>',
            f'    <limit effort="{_fmt(efforts[j])}" velocity="0"/>',
            "  </joint>",
            f'  <link name="link{i + 1}">',
            "    <inertial>",
            f'      <origin xyz="{along(coms[i])}" rpy="0 0 0"/>',
            f'      <mass value="{_fmt(masses[i])}"/>',
            f'      <inertia ixx="{_fmt(ixx)}" ixy="0" ixz="0" iyy="{_fmt(iyy)}" iyz="0" izz="{_fmt(izz)}"/>',
            "    </inertial>",
            "  </link>",
        ]
        parent, offset = f"link{i + 1}", lengths[i]
    lines += [
        '  <joint name="tip_joint" type="fixed">',
        f'    <parent link="{parent}"/>',
        '    <child link="tip"/>',
        f'    <origin xyz="{along(offset)}" rpy="0 0 0"/>',
        "  </joint>",
        '  <link name="tip"/>',
    ]
    for j in joint_names:
        if j in passive_names:
            continue
        lines += [
            f'  <transmission name="{j}_transmission">',
            "    <type>transmission_interface/SimpleTransmission</type>",
            f'    <joint name="{j}"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>',
            f'    <actuator name="{j}_motor"><mechanicalReduction>1</mechanicalReduction></actuator>',
            "  </transmission>",
        ]
    lines.append("</robot>")
    text = "\n".join(lines) + "\n"
    if path is not None:
        write_atomic(Path(path), text)
    return text
