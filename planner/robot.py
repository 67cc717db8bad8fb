"""Robots: a Pinocchio model, its exact CasADi dynamics, joint passive forces and an actuation spec.

A :class:`Robot` has two independent paths to the same equations of motion

    M(q) ddq + h(q, v) = tau,   tau = B u + tau_passive(q, v),
    tau_passive = -k (q - q_rest) - d v - f_c tanh(s v),

- a symbolic one, :attr:`Robot.casadi` (Pinocchio's algorithms on ``casadi::SX`` through the
  bridge) and :meth:`Robot.state_derivative`, used by the planners;
- a numeric one, :meth:`Robot.forward_dynamics_numeric` (``pin.aba``), used by the simulator.

Rotor inertia (armature) enters both through Pinocchio's ``model.armature``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

from . import _bridge
from .errors import RobotError


@dataclass(frozen=True)
class JointProperties:
    """Passive forces and limits of one joint (all SI units, angles in radians)."""

    stiffness: float = 0.0
    """Spring stiffness k [N m/rad] (or [N/m] for a prismatic joint)."""
    rest_angle: float = 0.0
    """Spring rest position q_rest [rad]."""
    damping: float = 0.0
    """Viscous damping d [N m s/rad]."""
    friction: float = 0.0
    """Coulomb friction torque f_c [N m], smoothed as f_c tanh(s v)."""
    friction_sharpness: float = 100.0
    """Sharpness s of the smoothed Coulomb friction [s/rad]: tanh(s v) = 0.76 at v = 1/s."""
    armature: float = 0.0
    """Rotor inertia reflected to the joint [kg m^2], added to the mass matrix diagonal."""
    effort_limit: float = math.inf
    """Maximal |torque| of the joint's actuator [N m] (inf: unlimited)."""
    velocity_limit: float = math.inf
    """Maximal |velocity| [rad/s] (inf: unlimited)."""
    position_limits: tuple[float, float] = (-math.inf, math.inf)
    """(lower, upper) joint position [rad] (or [m] for a prismatic joint); (-inf, inf): no
    position limit."""


NO_LIMIT = "none"
"""The value of a limit option meaning "no limit" (as ``position_limits: none`` in a problem file)."""

PI_AS_NO_LIMIT = (math.pi - 1e-6, math.pi + 1e-4)
"""Symmetric revolute URDF limits with |limit| in this range [rad] are ±pi to rounding: exporters
write continuous joints that way, so they are read as no position limit."""


JOINT_OPTIONS: tuple[str, ...] = tuple(f.name for f in fields(JointProperties))

_NONNEGATIVE = {"stiffness", "damping", "friction", "armature"}
_POSITIVE = {"friction_sharpness", "effort_limit", "velocity_limit"}
_LIMITS = {"effort_limit", "velocity_limit", "position_limits"}
_UNITS = {
    "stiffness": "N m/rad",
    "rest_angle": "rad",
    "damping": "N m s/rad",
    "friction": "N m",
    "friction_sharpness": "s/rad",
    "armature": "kg m^2",
    "effort_limit": "N m",
    "velocity_limit": "rad/s",
    "position_limits": "rad",
}


def _read_urdf(path_or_xml: str | Path) -> tuple[str, str]:
    """Return (URDF text, a label naming where it came from)."""
    if isinstance(path_or_xml, str) and path_or_xml.lstrip().startswith("<"):
        return path_or_xml, "URDF text"
    path = Path(path_or_xml)
    if not path.is_file():
        raise RobotError(f"URDF file '{path}' does not exist")
    return path.read_text(), f"URDF file '{path}'"


def _xml_root(urdf_xml: str, label: str) -> ET.Element:
    """The parsed URDF, comments kept (they name the sources of the built-in robots)."""
    try:
        return ET.fromstring(urdf_xml, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))
    except ET.ParseError as exc:
        raise RobotError(f"{label}: malformed XML ({exc})") from None


def _with_implicit_world(urdf_xml: str, label: str) -> str:
    """The URDF with ``<link name="world"/>`` declared when a joint names ``world`` as its parent
    without the file declaring it (as Drake and other tools read such files, and many published
    URDFs rely on it): its joint then fixes the robot to the universe."""
    root = _xml_root(urdf_xml, label)
    links = {link.get("name") for link in root.iter("link")}
    parents = {p.get("link") for joint in root.iter("joint") for p in joint.iter("parent")}
    if "world" in parents and "world" not in links:
        root.insert(0, ET.Element("link", {"name": "world"}))
        return ET.tostring(root, encoding="unicode")
    return urdf_xml


def _continuous_as_revolute(urdf_xml: str, label: str) -> tuple[str, list[str]]:
    """The URDF with every ``continuous`` joint rewritten as a ``revolute`` joint with no position
    limit (its axis, origin, effort and velocity kept), and the names of those joints.

    Pinocchio builds a continuous joint as a unit-circle joint (nq = 2, nv = 1); the planner
    needs nq = nv, with the angle as the coordinate. The rewritten joint has no ``lower`` and
    ``upper``: :func:`_urdf_limits` reads that as no position limit.
    """
    root = _xml_root(urdf_xml, label)
    names = []
    for joint in root.iter("joint"):
        if joint.get("type") != "continuous":
            continue
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit")
        for side in ("lower", "upper"):
            limit.attrib.pop(side, None)
        limit.set("effort", limit.get("effort", "0"))
        limit.set("velocity", limit.get("velocity", "0"))
        names.append(joint.get("name"))
    if not names:
        return urdf_xml, []
    return ET.tostring(root, encoding="unicode"), names


def _limit_value(limit: ET.Element | None, attribute: str, joint: str, label: str) -> float | None:
    text = None if limit is None else limit.get(attribute)
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise RobotError(
            f"{label}: joint '{joint}': <limit {attribute}=\"{text}\"> is not a number"
        ) from None
    if math.isnan(value):
        raise RobotError(f"{label}: joint '{joint}': <limit {attribute}=\"{text}\"> is not a number")
    return value


def _urdf_limits(
    urdf_xml: str, label: str, continuous: Iterable[str]
) -> tuple[dict[str, dict[str, object]], dict[str, str]]:
    """Per joint, the URDF's limits as joint options, and notes on how they were read.

    ``<limit lower upper velocity effort>``: velocity="0" and effort="0" mean unspecified; a
    missing lower or upper means no limit on that side; a ``continuous`` joint has no position
    limit; symmetric revolute limits of ±pi to rounding (:data:`PI_AS_NO_LIMIT`) and an empty range
    (lower == upper, as CAD exporters write "not set") are no position limit either, and a note
    says so.
    """
    options: dict[str, dict[str, object]] = {}
    notes: dict[str, str] = {}
    continuous = set(continuous)
    for joint in _xml_root(urdf_xml, label).iter("joint"):
        name, kind = joint.get("name"), joint.get("type")
        if kind not in ("revolute", "prismatic"):
            continue
        limit = joint.find("limit")
        values = {a: _limit_value(limit, a, name, label) for a in ("lower", "upper", "velocity", "effort")}
        opts: dict[str, object] = {}
        for attribute, option in (("velocity", "velocity_limit"), ("effort", "effort_limit")):
            if values[attribute] is not None and values[attribute] > 0:
                opts[option] = values[attribute]
        lower = -math.inf if values["lower"] is None else values["lower"]
        upper = math.inf if values["upper"] is None else values["upper"]
        if name not in continuous:
            if not lower <= upper:
                raise RobotError(
                    f'{label}: joint \'{name}\': <limit lower="{lower:.10g}" upper="{upper:.10g}">: '
                    "expected lower <= upper"
                )
            low, high = PI_AS_NO_LIMIT
            if kind == "revolute" and abs(lower + upper) <= 1e-6 and low <= upper <= high:
                notes[name] = f"{name}: URDF limits ±{upper:.10g} read as no position limit"
                lower, upper = -math.inf, math.inf
            elif lower == upper:  # CAD exporters write lower="0" upper="0" for "not set"
                notes[name] = (
                    f"{name}: URDF limits [{lower:.10g}, {upper:.10g}] (no range) read as no position limit"
                )
                lower, upper = -math.inf, math.inf
        opts["position_limits"] = (lower, upper)
        options[name] = opts
    return options, notes


def _parse_model(urdf_xml: str, label: str) -> pin.Model:
    _xml_root(urdf_xml, label)
    try:
        return pin.buildModelFromXML(urdf_xml)
    except Exception as exc:  # Pinocchio raises ValueError or RuntimeError
        raise RobotError(f"{label}: not a valid URDF model ({exc})") from None


def _transmission_joints(urdf_xml: str) -> list[str]:
    """Joints named by the URDF's <transmission> elements (the actuated ones)."""
    root = ET.fromstring(urdf_xml)
    return [j.get("name") for t in root.iter("transmission") for j in t.iter("joint") if j.get("name")]


def _gravity_vector(gravity: float | Sequence[float] | None) -> np.ndarray:
    if gravity is None:
        return np.array([0.0, 0.0, -9.81])
    if np.ndim(gravity) == 0:
        return np.array([0.0, 0.0, -float(gravity)])
    g = np.asarray(gravity, dtype=float)
    if g.shape != (3,):
        raise RobotError(f"gravity: expected a magnitude [m/s^2] or 3 values, got {gravity!r}")
    return g


class Robot:
    """A rigid-body robot with an actuation spec; see the module docstring for the equations.

    Build one with :meth:`from_urdf` or :func:`planner.robots.load`. The state is
    ``x = [q; v]`` in the order of the Pinocchio model's joints; ``u`` holds the torques of
    the actuated joints only, in model order.
    """

    def __init__(
        self,
        *,
        name: str,
        urdf_xml: str,
        model: pin.Model,
        actuated: Sequence[str],
        joints: Mapping[str, JointProperties],
        gravity: np.ndarray,
        locked: Mapping[str, float] | None = None,
        limit_notes: Mapping[str, str] | None = None,
        source_dir: Path | None = None,
    ) -> None:
        self.name = name
        self.urdf_xml = urdf_xml
        self.source_dir = source_dir
        """The directory of the URDF file the robot was read from (None for URDF text): where
        relative and ``package://`` mesh file names are looked up (:mod:`planner.viewer`)."""
        self.model = model
        self.gravity = np.asarray(gravity, dtype=float)
        self.model.gravity.linear = self.gravity
        self.joint_names: list[str] = list(model.names)[1:]
        self.joints: dict[str, JointProperties] = {n: joints[n] for n in self.joint_names}
        order = {n: i for i, n in enumerate(self.joint_names)}
        self.actuated: list[str] = sorted(actuated, key=order.__getitem__)
        self.passive: list[str] = [n for n in self.joint_names if n not in set(self.actuated)]
        self._locked = dict(locked or {})
        self._limit_notes = {n: t for n, t in (limit_notes or {}).items() if n in self.joints}
        self._data = model.createData()
        self._casadi: _bridge.FunctionSet | None = None
        self._bridge_info: dict | None = None
        self._dynamics: ca.Function | None = None

        dof = self._dof_of_joint()
        self.actuated_v = np.array([i for n in self.actuated for i in dof[n]], dtype=int)
        self.passive_v = np.array([i for n in self.passive for i in dof[n]], dtype=int)
        self._revolute = np.zeros(self.nv, dtype=bool)
        for joint in model.joints[1:]:
            if joint.nv == 1 and joint.shortname().startswith("JointModelR"):
                self._revolute[joint.idx_v] = True
        self.B = np.zeros((self.nv, len(self.actuated_v)))
        self.B[self.actuated_v, np.arange(len(self.actuated_v))] = 1.0

        per_dof = {f: np.zeros(self.nv) for f in JOINT_OPTIONS if f != "position_limits"}
        lower, upper = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for n, props in self.joints.items():
            for f in per_dof:
                per_dof[f][dof[n]] = getattr(props, f)
            if len(dof[n]) == 1:
                lower[dof[n]], upper[dof[n]] = props.position_limits
        self.position_lower, self.position_upper = lower, upper
        """Per velocity coordinate, the joint's lower and upper position limits [rad] (+-inf: none)."""
        self._stiffness = per_dof["stiffness"]
        self._rest = per_dof["rest_angle"]
        self._damping = per_dof["damping"]
        self._friction = per_dof["friction"]
        self._sharpness = per_dof["friction_sharpness"]
        self.armature = per_dof["armature"]
        self.velocity_limit = per_dof["velocity_limit"]
        self.effort_limit = per_dof["effort_limit"][self.actuated_v]
        self.model.armature = self.armature.copy()
        model_lower, model_upper = self.model.lowerPositionLimit.copy(), self.model.upperPositionLimit.copy()
        for jm in self.model.joints[1:]:
            if jm.nq == 1 and jm.nv == 1:  # the model's limits are the robot's (inf: none)
                model_lower[jm.idx_q], model_upper[jm.idx_q] = lower[jm.idx_v], upper[jm.idx_v]
        self.model.lowerPositionLimit, self.model.upperPositionLimit = model_lower, model_upper

    @property
    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) position limits per velocity coordinate [rad] (-inf, inf: no limit)."""
        return self.position_lower.copy(), self.position_upper.copy()

    @property
    def limit_notes(self) -> list[str]:
        """How the URDF's limits were read where that is not plain, one line per joint (e.g.
        ``joint1: URDF limits ±3.1415926 read as no position limit``), in model order."""
        return [self._limit_notes[n] for n in self.joint_names if n in self._limit_notes]

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_urdf(
        cls,
        path_or_xml: str | Path,
        actuated: Iterable[str] | None = None,
        *,
        name: str | None = None,
        gravity: float | Sequence[float] | None = None,
        **joint_options: float | Mapping[str, float],
    ) -> Robot:
        """Load a robot from a URDF file or URDF text.

        Args:
            path_or_xml: a path to a URDF file, or the URDF text itself.
            actuated: names of the actuated joints. Default: the joints named by the URDF's
                ``<transmission>`` elements, or every joint if there are none.
            name: the robot's name (default: the URDF's robot name).
            gravity: gravity magnitude [m/s^2] along -z, or a 3-vector (default 9.81).
            **joint_options: any of :data:`JOINT_OPTIONS`, each either one value for every
                joint or a mapping ``{joint name: value}``; units as in :class:`JointProperties`.
                ``effort_limit``, ``velocity_limit`` and ``position_limits`` default to the URDF's
                ``<limit effort velocity lower upper>`` (see :func:`_urdf_limits`: 0 means
                unspecified, ±pi to rounding is no position limit); ``"none"`` or inf sets no limit.

        A ``continuous`` joint is read as a revolute joint with no position limit (nq = nv = 1).

        Raises:
            RobotError: a missing file, malformed XML, an unknown joint, an invalid option.
        """
        urdf_xml, label = _read_urdf(path_or_xml)
        urdf_xml = _with_implicit_world(urdf_xml, label)
        urdf_xml, continuous = _continuous_as_revolute(urdf_xml, label)
        urdf_options, notes = _urdf_limits(urdf_xml, label, continuous)
        model = _parse_model(urdf_xml, label)
        names = list(model.names)[1:]
        if actuated is None:
            actuated = _transmission_joints(urdf_xml) or names
        elif isinstance(actuated, str):
            actuated = [actuated]
        actuated = list(actuated)
        for joint in actuated:
            if joint not in names:
                raise RobotError(f"actuated: unknown joint '{joint}' in {label}; joints are {names}")
        if len(set(actuated)) != len(actuated):
            raise RobotError(f"actuated: joint listed twice in {actuated}")
        joints = {n: JointProperties(**urdf_options.get(n, {})) for n in names}
        joints = _apply_joint_options(joints, joint_options, model)
        notes = {n: t for n, t in notes.items() if n not in _overridden(joint_options, names)}
        robot_name = name or ET.fromstring(urdf_xml).get("name") or "robot"
        return cls(
            name=robot_name,
            urdf_xml=urdf_xml,
            model=model,
            actuated=actuated,
            joints=joints,
            gravity=_gravity_vector(gravity),
            limit_notes=notes,
            source_dir=None if label == "URDF text" else Path(path_or_xml).resolve().parent,
        )

    def with_options(
        self, actuated: Iterable[str] | None = None, **joint_options: float | Mapping[str, float]
    ) -> Robot:
        """This robot with another actuation and/or joint options (as in :meth:`from_urdf`), on a
        copy of the same Pinocchio model: the URDF is not parsed again."""
        if self._locked:
            raise RobotError("with_options: set the actuation and joint options before locking joints")
        if actuated is None:
            actuated = self.actuated
        else:
            actuated = [actuated] if isinstance(actuated, str) else list(actuated)
            for joint in actuated:
                if joint not in self.joint_names:
                    raise RobotError(f"actuated: unknown joint '{joint}'; joints are {self.joint_names}")
            if len(set(actuated)) != len(actuated):
                raise RobotError(f"actuated: joint listed twice in {actuated}")
        model = self.model.copy()
        joints = _apply_joint_options(dict(self.joints), joint_options, model)
        overridden = _overridden(joint_options, self.joint_names)
        return Robot(
            name=self.name,
            urdf_xml=self.urdf_xml,
            model=model,
            actuated=actuated,
            joints=joints,
            gravity=self.gravity,
            limit_notes={n: t for n, t in self._limit_notes.items() if n not in overridden},
            source_dir=self.source_dir,
        )

    def locked(self, joints: str | Sequence[str], at: float | Sequence[float] = 0.0) -> Robot:
        """This robot with ``joints`` locked (a brake) at the angles ``at`` [rad].

        The result is a new :class:`Robot` on Pinocchio's ``buildReducedModel``: the locked
        joints disappear from q, v and u; their bodies merge into their parents.
        """
        joints = [joints] if isinstance(joints, str) else list(joints)
        angles = np.broadcast_to(np.asarray(at, dtype=float), (len(joints),))
        for j in joints:
            if j not in self.joint_names:
                raise RobotError(f"locked: unknown joint '{j}'; joints are {self.joint_names}")
            if self.model.joints[self.model.getJointId(j)].nq != 1:
                raise RobotError(f"locked: joint '{j}' is not a one-degree-of-freedom joint")
        locked = {**self._locked, **{j: float(a) for j, a in zip(joints, angles)}}
        full = pin.buildModelFromXML(self.urdf_xml)
        model = pin.buildReducedModel(full, *self._lock_arguments(full, locked))
        keep = [n for n in list(model.names)[1:]]
        return Robot(
            name=self.name,
            urdf_xml=self.urdf_xml,
            model=model,
            actuated=[a for a in self.actuated if a in keep],
            joints={n: self.joints[n] for n in keep},
            gravity=self.gravity,
            locked=locked,
            limit_notes=self._limit_notes,
            source_dir=self.source_dir,
        )

    @staticmethod
    def _lock_arguments(full: pin.Model, locked: Mapping[str, float]) -> tuple[list[int], np.ndarray]:
        q_ref = pin.neutral(full)
        ids = []
        for j, angle in locked.items():
            jid = full.getJointId(j)
            ids.append(jid)
            q_ref[full.joints[jid].idx_q] = angle
        return ids, q_ref

    # ------------------------------------------------------------------ sizes and names
    @property
    def nq(self) -> int:
        """Number of configuration coordinates."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of velocity coordinates."""
        return self.model.nv

    @property
    def nu(self) -> int:
        """Number of actuated velocity coordinates (inputs)."""
        return self.B.shape[1]

    @property
    def nx(self) -> int:
        """State dimension nq + nv."""
        return self.nq + self.nv

    @property
    def revolute(self) -> np.ndarray:
        """Per velocity coordinate: True for a revolute joint's angle [rad], False for a
        prismatic joint's position [m] (Pinocchio's joint types, one coordinate each)."""
        return self._revolute.copy()

    @property
    def angular_states(self) -> np.ndarray:
        """Per state entry ([q; v]): True for the revolute joints' angles, which wrap modulo 2 pi
        (``planner.angles.wrap_angles(e, nq, robot.angular_states)``); False for the prismatic
        joints' positions and every velocity."""
        return np.r_[self.revolute, np.zeros(self.nv, dtype=bool)]

    @property
    def locked_joints(self) -> dict[str, float]:
        """Joints locked by :meth:`locked`, with their angles [rad]."""
        return dict(self._locked)

    @property
    def frame_names(self) -> list[str]:
        """Names of the model's frames, in the column order of the frame functions."""
        return [f.name for f in self.model.frames]

    def frame_index(self, frame: str) -> int:
        """Index of a frame in :attr:`frame_names` (the column block of the frame functions)."""
        if not self.model.existFrame(frame):
            raise RobotError(f"unknown frame '{frame}'; frames are {self.frame_names}")
        return int(self.model.getFrameId(frame))

    def v_index(self, joint: str) -> int:
        """Index of a one-degree-of-freedom joint in v (and in q when nq == nv)."""
        if joint not in self.joint_names:
            raise RobotError(f"unknown joint '{joint}'; joints are {self.joint_names}")
        return int(self.model.joints[self.model.getJointId(joint)].idx_v)

    @property
    def theta(self) -> np.ndarray:
        """Nominal inertial parameters: for every body, Pinocchio's 10 dynamic parameters
        (m [kg], m c [kg m], I about the joint frame: xx, xy, yy, xz, yz, zz [kg m^2])."""
        return np.concatenate(
            [self.model.inertias[i].toDynamicParameters() for i in range(1, self.model.njoints)]
        )

    def _dof_of_joint(self) -> dict[str, list[int]]:
        out = {}
        for n in self.joint_names:
            jm = self.model.joints[self.model.getJointId(n)]
            out[n] = list(range(jm.idx_v, jm.idx_v + jm.nv))
        return out

    # ------------------------------------------------------------------ symbolic path
    @property
    def casadi(self) -> _bridge.FunctionSet:
        """The bridge's CasADi functions (Pinocchio's ABA, RNEA, CRBA, ... on SX); the
        functions with inertial parameters ``theta`` are in ``robot.casadi.parametric``."""
        if self._casadi is None:
            reference = self.reference_configuration()
            info = _bridge.generate(
                self.urdf_xml,
                gravity=self.gravity,
                armature=self.armature,
                locked_joints=list(self._locked),
                reference_q=reference,
            )
            if info["joint_names"] != self.joint_names:
                raise RobotError(f"bridge model joints {info['joint_names']} differ from {self.joint_names}")
            self._bridge_info = info
            self._casadi = _bridge.function_set(info)
        return self._casadi

    def passive_torque(self, q, v):
        """Joint-space passive torque -k (q - q_rest) - d v - f_c tanh(s v) (CasADi or numeric)."""
        k, q0, d = ca.DM(self._stiffness), ca.DM(self._rest), ca.DM(self._damping)
        fc, s = ca.DM(self._friction), ca.DM(self._sharpness)
        return -k * (q - q0) - d * v - fc * ca.tanh(s * v)

    def require_nq_equals_nv(self, what: str) -> None:
        """Raise a RobotError naming ``what`` unless q and v have the same size."""
        if self.nq != self.nv:
            raise RobotError(
                f"{what} needs nq == nv; robot '{self.name}' has nq={self.nq}, nv={self.nv} "
                "(continuous or free-flyer joints)"
            )

    @property
    def dynamics(self) -> ca.Function:
        """``state_derivative(x, u) -> xdot`` as an SX ``casadi.Function``."""
        if self._dynamics is None:
            self.require_nq_equals_nv("state_derivative")
            x = ca.SX.sym("x", self.nx)
            u = ca.SX.sym("u", self.nu)
            q, v = x[: self.nq], x[self.nq :]
            tau = ca.mtimes(ca.DM(self.B), u) + self.passive_torque(q, v)
            ddq = self.casadi.forward_dynamics(q, v, tau)
            self._dynamics = ca.Function(
                "state_derivative", [x, u], [ca.vertcat(v, ddq)], ["x", "u"], ["xdot"]
            )
        return self._dynamics

    def braked_accelerations(self, x, u, brake_v: Sequence[int], tau_b, hold):
        """(ddq, brake torques) with brakes on the velocity coordinates ``brake_v``: each brake
        adds its torque tau_b and, by the fraction ``hold`` in [0, 1], lambda, the torque that
        locks its joint: (H W H + I - H) lambda = -H ddq_free[brake_v], W = S^T M^-1 S,
        H = diag(hold), so that a held joint (hold 1) does not accelerate and a free one (hold 0)
        gets no lock torque. The brake torques are tau_b + lambda [N m]. CasADi (SX) in and out."""
        nq, nb = self.nq, len(brake_v)
        q, v = x[:nq], x[nq:]
        S = np.zeros((self.nv, nb))
        S[list(brake_v), np.arange(nb)] = 1.0
        S = ca.DM(S)
        tau = ca.mtimes(ca.DM(self.B), u) + self.passive_torque(q, v) + ca.mtimes(S, tau_b)
        free = self.casadi.forward_dynamics(q, v, tau)
        MinvS = ca.solve(self.casadi.mass_matrix(q), S)
        H = ca.diag(hold)
        lock = ca.solve(
            ca.mtimes([H, ca.mtimes(S.T, MinvS), H]) + ca.DM.eye(nb) - H,
            -ca.mtimes(H, free[list(brake_v)]),
        )
        return free + ca.mtimes(MinvS, lock), tau_b + lock

    def state_derivative(self, x, u):
        """xdot = [v; ddq] with tau = B u + tau_passive, for CasADi (SX, MX) or numeric input."""
        return self.dynamics(x, u)

    # ------------------------------------------------------------------ numeric path
    def passive_parameters(self) -> dict[str, np.ndarray]:
        """Per-velocity-coordinate stiffness, rest angle, damping, friction, sharpness, armature."""
        return {
            "stiffness": self._stiffness.copy(),
            "rest": self._rest.copy(),
            "damping": self._damping.copy(),
            "friction": self._friction.copy(),
            "sharpness": self._sharpness.copy(),
            "armature": self.armature.copy(),
        }

    def reference_configuration(self) -> list[float]:
        """Full-model configuration holding the locked joints' angles (empty if none are locked)."""
        if not self._locked:
            return []
        full = pin.buildModelFromXML(self.urdf_xml)
        return self._lock_arguments(full, self._locked)[1].tolist()

    def passive_torque_numeric(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Numeric :meth:`passive_torque` [N m]."""
        return (
            -self._stiffness * (q - self._rest)
            - self._damping * v
            - self._friction * np.tanh(self._sharpness * v)
        )

    def forward_dynamics_numeric(self, q: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
        """ddq [rad/s^2] from ``pin.aba`` with tau = B u + tau_passive(q, v)."""
        tau = self.B @ np.asarray(u, dtype=float) + self.passive_torque_numeric(q, v)
        return pin.aba(self.model, self._data, q, v, tau).copy()

    def inverse_dynamics_numeric(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Torque [N m] that the joints must receive in total (``pin.rnea``), passive forces excluded."""
        return pin.rnea(self.model, self._data, q, v, a).copy()

    def static_torque_numeric(self, q: np.ndarray) -> np.ndarray:
        """Torque [N m] each joint must receive to hold the robot still at ``q`` (gravity and
        springs: ``pin.rnea(q, 0, 0)`` minus the passive forces at rest)."""
        zero = np.zeros(self.nv)
        return self.inverse_dynamics_numeric(q, zero, zero) - self.passive_torque_numeric(q, zero)

    def small_oscillation_eigenvalues(self, q: np.ndarray) -> np.ndarray:
        """omega^2 [1/s^2] of the small oscillations about ``q``: the real parts of eig(M^-1 K),
        K the symmetrized stiffness d tau_static / dq by central differences (negative where the
        configuration is unstable: an e-folding rate squared)."""
        h = 1e-6
        K = np.empty((self.nv, self.nv))
        for j in range(self.nv):
            dq = np.zeros(self.nv)
            dq[j] = h
            K[:, j] = (self.static_torque_numeric(q + dq) - self.static_torque_numeric(q - dq)) / (2 * h)
        return np.linalg.eigvals(np.linalg.solve(self.mass_matrix_numeric(q), 0.5 * (K + K.T))).real

    def slowest_frequency(self, q: np.ndarray) -> float | None:
        """omega_min [rad/s]: the slowest restoring small oscillation about ``q`` (the smallest
        positive :meth:`small_oscillation_eigenvalues`, ignoring those below 1e-9 of the largest);
        None when nothing restores the arm (no gravity or springs, or an unstable ``q``)."""
        w2 = self.small_oscillation_eigenvalues(q)
        w2 = w2[w2 > 1e-9 * max(1.0, float(np.max(np.abs(w2), initial=0.0)))]
        return None if len(w2) == 0 else math.sqrt(float(w2.min()))

    def mass_matrix_numeric(self, q: np.ndarray) -> np.ndarray:
        """Symmetric joint-space mass matrix M(q) [kg m^2], armature included."""
        M = pin.crba(self.model, self._data, q)
        return np.triu(M) + np.triu(M, 1).T

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Total mechanical energy [J]: kinetic + gravitational + spring (numeric)."""
        kinetic = pin.computeKineticEnergy(self.model, self._data, q, v)
        gravitational = pin.computePotentialEnergy(self.model, self._data, q)
        spring = (
            0.5 * float(np.sum(self._stiffness * (np.asarray(q)[: self.nv] - self._rest) ** 2))
            if self.nq == self.nv
            else 0.0
        )
        return float(kinetic + gravitational + spring)

    def passive_momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """M_p(q) v: the rows of M(q) v of the passive joints (book (4.11)).

        For a planar robot with a passive cyclic first joint this is the angular momentum about
        the base axis, conserved when no torque acts on the passive joint.
        """
        if len(self.passive_v) == 0:
            raise RobotError(f"robot '{self.name}' has no passive joint; passive_momentum needs one")
        return self.mass_matrix_numeric(q)[self.passive_v] @ np.asarray(v, dtype=float)

    def frame_placement_numeric(self, q: np.ndarray, frame: str) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] and rotation of a frame in the world (``pin.framesForwardKinematics``)."""
        fid = self.frame_index(frame)
        pin.framesForwardKinematics(self.model, self._data, q)
        placement = self._data.oMf[fid]
        return placement.translation.copy(), placement.rotation.copy()

    def random_state(
        self, rng: np.random.Generator, velocity_scale: float = 2.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """A random (q, v) within the robot's limits: a one-degree-of-freedom joint's q uniform
        within its position limits when they span at most 2 pi, else within the 2 pi window
        inside them nearest to [-pi, pi]; v uniform in [-velocity_scale, velocity_scale] clipped to
        the velocity limits (other joints through ``pin.randomConfiguration``)."""
        lo = self.model.lowerPositionLimit.copy()
        hi = self.model.upperPositionLimit.copy()
        bad = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi - lo <= 0) | (hi - lo > 2 * np.pi)
        lo[bad], hi[bad] = -np.pi, np.pi
        for jm in self.model.joints[1:]:
            if jm.nq == 1 and jm.nv == 1:
                low, high = self.position_lower[jm.idx_v], self.position_upper[jm.idx_v]
                if high - low > 2 * np.pi:
                    low = float(np.clip(-np.pi, low, high - 2 * np.pi))
                    high = low + 2 * np.pi
                lo[jm.idx_q], hi[jm.idx_q] = low, high
        q = pin.randomConfiguration(self.model, lo, hi)
        q_uniform = rng.uniform(lo, hi)
        for jm in self.model.joints[1:]:
            if jm.nq == jm.nv:  # vector-space joints: seeded sampling
                q[jm.idx_q : jm.idx_q + jm.nq] = q_uniform[jm.idx_q : jm.idx_q + jm.nq]
        speed = np.minimum(velocity_scale, self.velocity_limit)
        v = rng.uniform(-speed, speed, self.nv)
        return q, v

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, actuated={self.actuated})"


def _apply_joint_options(
    joints: dict[str, JointProperties],
    options: Mapping[str, float | Mapping[str, float]],
    model: pin.Model,
) -> dict[str, JointProperties]:
    names = list(joints)
    for option, value in options.items():
        if option not in JOINT_OPTIONS:
            raise RobotError(f"unknown joint option '{option}'; expected one of {list(JOINT_OPTIONS)}")
        if value is None:
            continue
        per_joint = value if isinstance(value, Mapping) else {n: value for n in names}
        for joint, v in per_joint.items():
            if joint not in joints:
                raise RobotError(f"{option}: unknown joint '{joint}'; joints are {names}")
            v = _option_value(option, joint, v)
            jm = model.joints[model.getJointId(joint)]
            if jm.nv != 1 and v != getattr(JointProperties(), option):
                raise RobotError(
                    f"{option} of joint '{joint}': only one-degree-of-freedom joints take joint options"
                )
            joints[joint] = replace(joints[joint], **{option: v})
    return joints


def _overridden(options: Mapping[str, object], names: Sequence[str]) -> set[str]:
    """The joints whose position limits ``options`` set (their URDF notes no longer apply)."""
    value = options.get("position_limits")
    if value is None:
        return set()
    return set(value) if isinstance(value, Mapping) else set(names)


def _option_value(option: str, joint: str, value: object) -> float | tuple[float, float]:
    """One joint option checked and converted: a number, or (lower, upper) for ``position_limits``;
    ``"none"`` (any case) for a limit means no limit."""
    unit = _UNITS[option]
    if isinstance(value, str) and value.strip().lower() == NO_LIMIT and option in _LIMITS:
        return (-math.inf, math.inf) if option == "position_limits" else math.inf
    if option == "position_limits":
        try:
            lower, upper = (float(x) for x in value)  # type: ignore[union-attr]
        except (TypeError, ValueError):
            raise RobotError(
                f"position_limits of joint '{joint}': expected (lower, upper) [{unit}] or 'none', "
                f"got {value!r}"
            ) from None
        if math.isnan(lower) or math.isnan(upper) or not lower < upper:
            raise RobotError(
                f"position_limits of joint '{joint}': expected lower < upper [{unit}], got ({lower}, {upper})"
            )
        return (lower, upper)
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        expected = "a number or 'none'" if option in _LIMITS else "a number"
        raise RobotError(
            f"{option} of joint '{joint}': expected {expected} [{unit}], got {value!r}"
        ) from None
    if math.isnan(v) or (option in _NONNEGATIVE and v < 0) or (option in _POSITIVE and v <= 0):
        bound = ">= 0" if option in _NONNEGATIVE else "> 0"
        raise RobotError(f"{option} of joint '{joint}' must be {bound} [{unit}], got {v}")
    return v
