"""Planning problems: the YAML schema (pydantic v2), validation, units and defaults.

A problem file names a robot, a task (initial and final conditions), an objective, a horizon,
a transcription, an initial guess, a solver and the outputs. ``planner schema`` prints the JSON
Schema; every field's description gives its unit. Angles are radians, times seconds, torques
N m. Numbers may be written as simple expressions: ``pi``, ``-pi/2``, ``2*pi``, ``90 deg``.

State entries (``task.initial.q``, ``task.final.v``, ...) are, per joint (a mapping by joint
name, a list in model order, or one value for every joint):
- a number: fixed;
- ``free``: unconstrained;
- ``{min: a, max: b}``: bounded (either side may be omitted);
- ``{value: a, wrap: true}``: fixed modulo 2 pi (the final angle may be a + 2 pi k).
"""

from __future__ import annotations

import ast
import math
import operator
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from .errors import ProblemError
from .options import NMPC_SOLVERS, QP_SOLVERS, NMPCOptions, NMPCSlidingModeOptions

# ---------------------------------------------------------------------------- expressions
_OPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
    ast.USub: operator.neg,
    ast.UAdd: operator.pos,
}
_NAMES = {"pi": math.pi, "tau": 2 * math.pi, "e": math.e}


def evaluate_expression(text: str) -> float:
    """Value of a numeric expression such as ``-pi/2``, ``2*pi`` or ``90 deg`` (degrees)."""
    source = text.strip()
    scale = 1.0
    for suffix in (" deg", "deg"):
        if source.endswith(suffix):
            source, scale = source[: -len(suffix)], math.pi / 180
            break

    def ev(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if (
            isinstance(node, ast.Constant)
            and isinstance(node.value, (int, float))
            and not isinstance(node.value, bool)
        ):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in _NAMES:
            return _NAMES[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.operand))
        raise ValueError(f"not a number or a simple expression: {text!r}")

    try:
        value = ev(ast.parse(source, mode="eval")) * scale
    except (SyntaxError, ZeroDivisionError, OverflowError, TypeError, RecursionError, MemoryError):
        raise ValueError(f"not a number or a simple expression: {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"expression {text!r} is not finite")
    return value


def _number(value: Any) -> Any:
    if isinstance(value, str) and value.strip() != "free":
        return evaluate_expression(value)
    return value


Number = Annotated[float, BeforeValidator(_number)]
LimitNumber = Annotated[float, Field(allow_inf_nan=True), BeforeValidator(_number)]
"""A number that may be infinite (YAML ``.inf``): a limit, where inf is no limit."""


class StrictModel(BaseModel):
    model_config = ConfigDict(
        extra="forbid", allow_inf_nan=False, validate_default=True, validate_assignment=True
    )
    """Assignments (CLI overrides, scaled copies) are validated like the file."""


# ---------------------------------------------------------------------------- robot
class JointOptions(StrictModel):
    """Per-joint passive forces and limits (see :class:`planner.JointProperties`)."""

    stiffness: Number | None = Field(None, ge=0, description="spring stiffness [N m/rad]")
    rest_angle: Number | None = Field(None, description="spring rest angle [rad]")
    damping: Number | None = Field(None, ge=0, description="viscous damping [N m s/rad]")
    friction: Number | None = Field(
        None, ge=0, description="Coulomb friction torque [N m] (smoothed with tanh)"
    )
    friction_sharpness: Number | None = Field(
        None, gt=0, description="tanh sharpness of the Coulomb friction [s/rad]"
    )
    armature: Number | None = Field(None, ge=0, description="rotor inertia reflected to the joint [kg m^2]")
    brake_torque: Number | None = Field(
        None,
        gt=0,
        description="a brake on a passive joint: the largest torque it holds or dissipates [N m] (the "
        "planner chooses the brake torque tau_b with |tau_b| <= brake_torque and tau_b v <= 0; in "
        "all_joints: every passive joint)",
    )
    effort_limit: Literal["none"] | LimitNumber | None = Field(
        None,
        description="actuator torque limit |u| <= effort_limit [N m] (default: the URDF's <limit effort>; "
        "'none' or .inf: no limit)",
    )
    velocity_limit: Literal["none"] | LimitNumber | None = Field(
        None,
        description="|v| <= velocity_limit along the path [rad/s] (default: the URDF's <limit velocity>; "
        "'none' or .inf: no limit)",
    )
    position_limits: Literal["none"] | tuple[LimitNumber, LimitNumber] | None = Field(
        None,
        description="[lower, upper] joint angle along the path [rad] (default: the URDF's <limit lower "
        "upper>, none for continuous joints and for revolute limits of ±pi to rounding; 'none': no limit; "
        "-.inf or .inf: no limit on that side)",
    )

    @field_validator("effort_limit", "velocity_limit", "position_limits", mode="before")
    @classmethod
    def _no_limit(cls, value):
        if isinstance(value, str) and value.strip().lower() == "none":
            return "none"
        return value

    @field_validator("effort_limit", "velocity_limit", "position_limits")
    @classmethod
    def _ordered(cls, value, info):
        if isinstance(value, tuple):
            if not value[0] < value[1]:
                raise ValueError(f"lower limit must be below the upper limit, got {list(value)} [rad]")
            if value == (-math.inf, math.inf):
                return "none"
        elif isinstance(value, float) and (math.isnan(value) or value <= 0):
            raise ValueError(f"{info.field_name} must be > 0 or 'none', got {value}")
        elif value == math.inf:
            return "none"
        return value


class FlexibleJointSpec(StrictModel):
    """An actuated joint driven through a spring (book (2.43); see :mod:`planner.robots.flexible`):
    the joint becomes the motor (its angle theta) and a passive ``<joint>_spring`` follows it (the
    deflection delta; the link's angle is theta + delta)."""

    rotor_inertia: Number = Field(gt=0, description="the motor's rotor inertia J_m [kg m^2]")
    stiffness: Number = Field(gt=0, description="the spring between motor and link k [N m/rad]")
    damping: Number = Field(0.0, ge=0, description="viscous damping of the deflection [N m s/rad]")


class RobotSpec(StrictModel):
    """Which robot, with which actuation and joint options."""

    name: str = Field(
        description="built-in robot name, 'example-robot-data:<name>', or a URDF path relative to the problem file [-]"
    )
    actuated: list[str] | None = Field(
        None, description="actuated joint names (default: the robot's own) [-]"
    )
    gravity: Number | None = Field(
        None, ge=0, description="gravity magnitude along -z [m/s^2] (default: the robot's)"
    )
    joints: dict[str, JointOptions] = Field(default_factory=dict, description="options by joint name")
    all_joints: JointOptions | None = Field(
        None, description="options applied to every joint (joints override)"
    )
    flexible: dict[str, FlexibleJointSpec] = Field(
        default_factory=dict,
        description="actuated joints driven through a spring, by name: each adds its motor angle as a "
        "state (the joint's coordinate; '<joint>_spring' is the deflection) [-]",
    )

    def joint_option(self, joint: str, option: str):
        """The value of a joint option for one joint: ``joints.<joint>`` overrides
        ``all_joints``; None where neither sets it."""
        spec = self.joints.get(joint)
        value = getattr(spec, option) if spec is not None else None
        if value is None and self.all_joints is not None:
            value = getattr(self.all_joints, option)
        return value


# ---------------------------------------------------------------------------- task
class Bounded(StrictModel):
    """A bounded, or fixed-modulo-2-pi, state entry."""

    value: Number | None = Field(None, description="fixed value [rad or rad/s]")
    min: Number | None = Field(None, description="lower bound [rad or rad/s]")
    max: Number | None = Field(None, description="upper bound [rad or rad/s]")
    wrap: bool = Field(False, description="angle fixed modulo 2 pi: value + 2 pi k for any integer k [-]")

    @model_validator(mode="after")
    def _consistent(self):
        if self.value is not None and (self.min is not None or self.max is not None):
            raise ValueError("give either value or min/max, not both")
        if self.wrap and self.value is None:
            raise ValueError("wrap needs a value")
        if self.value is None and self.min is None and self.max is None:
            raise ValueError("give value, min or max (or write 'free')")
        if self.min is not None and self.max is not None and not self.min <= self.max:
            raise ValueError(f"min must not exceed max, got min={self.min}, max={self.max}")
        return self


def _entry(value: Any) -> Any:
    if isinstance(value, str):
        if value.strip() == "free":
            return "free"
        return evaluate_expression(value)
    return value


Entry = Annotated[float | Literal["free"] | Bounded, BeforeValidator(_entry)]
EntryField = dict[str, Entry] | list[Entry] | Entry


class StateSpec(StrictModel):
    """Joint angles q [rad] and velocities v [rad/s]; see the module docstring for entries."""

    q: EntryField | None = Field(None, description="joint angles [rad]: per joint name, a list, or one value")
    v: EntryField | None = Field(
        None,
        description="joint velocities [rad/s]: per joint name, a list, or one value (default 0: at rest)",
    )


class EndEffectorSpec(StrictModel):
    """A final position of a frame (world coordinates)."""

    frame: str = Field("tip", description="frame name of the robot model [-]")
    position: list[Entry] = Field(description="[x, y, z] [m]; entries may be 'free' or bounded")

    @field_validator("position")
    @classmethod
    def _three(cls, value):
        if len(value) != 3:
            raise ValueError(f"expected 3 entries [x, y, z] [m], got {len(value)}")
        return value


class FinalSpec(StateSpec):
    end_effector: EndEffectorSpec | None = Field(None, description="final end-effector position")


class TaskSpec(StrictModel):
    """Initial and final conditions; ``kind`` selects the task family's defaults."""

    kind: Literal["swing_up", "rest_to_rest", "point_to_point"] = Field(
        "point_to_point",
        description="swing_up, rest_to_rest, point_to_point (default guesses: initial_guess.type auto) [-]",
    )
    initial: StateSpec = Field(description="state at t = 0 (q required; v defaults to rest)")
    final: FinalSpec = Field(default_factory=FinalSpec, description="state at t = T (v defaults to rest)")
    modes: dict[str, list[Literal["A", "P"]]] | None = Field(
        None,
        description="brake modes by braked joint, one per phase (A: brake on, the joint held at rest; P: "
        "released); every list has one entry per phase, phases of free duration; a braked joint not named "
        "keeps its brake torque free (default: no phases, the planner chooses the brake torques) [-]",
    )

    @model_validator(mode="after")
    def _initial_q(self):
        if self.initial.q is None:
            raise ValueError("task.initial.q is required [rad]")
        return self

    @field_validator("modes")
    @classmethod
    def _phases(cls, value):
        if value is None:
            return value
        if not value:
            raise ValueError("give the modes of at least one braked joint, or leave modes out")
        lengths = {joint: len(modes) for joint, modes in value.items()}
        if min(lengths.values()) == 0:
            raise ValueError("every joint's modes need at least one phase (A or P)")
        if len(set(lengths.values())) > 1:
            raise ValueError(f"every joint needs one mode per phase; got {lengths} modes")
        return value


# ---------------------------------------------------------------------------- scene
def _points(value: list, n: int, what: str) -> list:
    if len(value) != n:
        raise ValueError(f"expected {n} coordinates {what} [m], got {len(value)}")
    return value


class _Obstacle(StrictModel):
    name: str = Field("", description="name used in messages [-]")


class CircleSpec(_Obstacle):
    """A disc in the plane of a planar robot (coordinates: see :class:`SceneSpec`)."""

    type: Literal["circle"] = Field(description="obstacle shape [-]")
    center: list[Number] = Field(description="centre (a, b) in the robot's plane [m]")
    radius: Number = Field(gt=0, description="radius [m]")

    _two = field_validator("center")(lambda v: _points(v, 2, "(a, b) in the robot's plane"))


class BoxSpec(_Obstacle):
    """A rectangle in the plane of a planar robot."""

    type: Literal["box"] = Field(description="obstacle shape [-]")
    center: list[Number] = Field(description="centre (a, b) in the robot's plane [m]")
    size: list[Annotated[Number, Field(gt=0)]] = Field(description="side lengths along its own axes [m]")
    angle: Number = Field(0.0, description="rotation of its first side from the plane's a axis [rad]")

    _two = field_validator("center", "size")(lambda v: _points(v, 2, "in the robot's plane"))

    def polygon(self) -> list[tuple[float, float]]:
        """Its corners (a, b) [m], counter-clockwise."""
        (ca_, cb), (w, h), th = self.center, self.size, self.angle
        c, s = math.cos(th), math.sin(th)
        local = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
        return [(ca_ + c * x - s * y, cb + s * x + c * y) for x, y in local]


class PolygonSpec(_Obstacle):
    """A convex polygon in the plane of a planar robot (vertices in either order)."""

    type: Literal["polygon"] = Field(description="obstacle shape [-]")
    vertices: list[list[Number]] = Field(description="at least 3 vertices (a, b) of a convex polygon [m]")

    @field_validator("vertices")
    @classmethod
    def _convex(cls, value):
        if len(value) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices, got {len(value)}")
        for v in value:
            _points(v, 2, "per vertex (a, b)")
        turns = []
        for i in range(len(value)):
            (ax, ay), (bx, by), (cx, cy) = value[i - 2], value[i - 1], value[i]
            turns.append((bx - ax) * (cy - by) - (by - ay) * (cx - bx))
        if not (all(t > 0 for t in turns) or all(t < 0 for t in turns)):
            raise ValueError("the vertices must form a convex polygon with no three in a line")
        return value

    def polygon(self) -> list[tuple[float, float]]:
        """Its vertices (a, b) [m], counter-clockwise."""
        v = [(float(a), float(b)) for a, b in self.vertices]
        area = sum(a0 * b1 - a1 * b0 for (a0, b0), (a1, b1) in zip(v, v[1:] + v[:1], strict=True))
        return v if area > 0 else v[::-1]


class SphereSpec(_Obstacle):
    """A ball in the world frame (any robot)."""

    type: Literal["sphere"] = Field(description="obstacle shape [-]")
    center: list[Number] = Field(description="centre (x, y, z) in the world frame [m]")
    radius: Number = Field(gt=0, description="radius [m]")

    _three = field_validator("center")(lambda v: _points(v, 3, "(x, y, z)"))


class CuboidSpec(_Obstacle):
    """A box with sides along the world axes (any robot)."""

    type: Literal["cuboid"] = Field(description="obstacle shape [-]")
    center: list[Number] = Field(description="centre (x, y, z) in the world frame [m]")
    size: list[Annotated[Number, Field(gt=0)]] = Field(description="side lengths along x, y, z [m]")

    _three = field_validator("center", "size")(lambda v: _points(v, 3, "along (x, y, z)"))


ObstacleSpec = Annotated[
    CircleSpec | BoxSpec | PolygonSpec | SphereSpec | CuboidSpec, Field(discriminator="type")
]


class LinkGeometrySpec(StrictModel):
    """How one link is seen by the obstacles: a capsule (a segment with a radius)."""

    radius: Number | None = Field(
        None,
        gt=0,
        description="capsule radius (default: the URDF's collision geometry, else scene.link_radius) [m]",
    )
    segment: list[list[Number]] | None = Field(
        None,
        description="the capsule's axis, two points (x, y, z) in the link's frame (default: see scene) [m]",
    )
    collide: bool = Field(True, description="false: this link is not checked against the obstacles [-]")

    @field_validator("segment")
    @classmethod
    def _segment(cls, value):
        if value is not None:
            if len(value) != 2:
                raise ValueError(f"a segment has 2 end points, got {len(value)}")
            for v in value:
                _points(v, 3, "per end point (x, y, z)")
        return value


class SceneSpec(StrictModel):
    """Obstacles, and the links' collision capsules.

    Each moving link is a capsule: its URDF ``<collision>`` cylinder, capsule or sphere where
    it has one, else the segments from its joint to its child joints and fixed child frames,
    with radius ``link_radius`` (``links.<name>`` overrides either). ``circle``, ``box`` and
    ``polygon`` are for planar robots (every joint axis along one world axis): their
    coordinates (a, b) are the other two world axes in x, y, z order (a robot turning about z:
    (x, y); about y: (x, z)), and they extend without end along the joint axes. ``sphere`` and
    ``cuboid`` are in world coordinates, for any robot."""

    obstacles: list[ObstacleSpec] = Field(default_factory=list, description="obstacles [-]")
    margin: Number = Field(0.01, ge=0, description="clearance required at every collocation point [m]")
    link_radius: Number = Field(
        0.02, gt=0, description="capsule radius of links without collision geometry [m]"
    )
    links: dict[str, LinkGeometrySpec] = Field(
        default_factory=dict, description="per-link geometry by link name"
    )
    self_collision: bool | list[list[str]] = Field(
        False,
        description="links kept apart from each other by scene.margin: true for every pair of links "
        "that no joint connects directly, or a list of [link, link] pairs; off by default (a planar "
        "arm's links usually move in planes of their own) [-]",
    )

    @field_validator("self_collision")
    @classmethod
    def _pairs(cls, value):
        if isinstance(value, list):
            for pair in value:
                if len(pair) != 2 or pair[0] == pair[1]:
                    raise ValueError(f"each pair names two different links, got {pair}")
        return value

    @property
    def active(self) -> bool:
        """True when the scene constrains anything: obstacles or self-collision."""
        return bool(self.obstacles) or bool(self.self_collision)

    def obstacle_label(self, i: int) -> str:
        """How messages name obstacle i: its field path, type and name."""
        o = self.obstacles[i]
        return f"scene.obstacles[{i}] ({o.type}{' ' + repr(o.name) if o.name else ''})"


# ---------------------------------------------------------------------------- objective, horizon
class ObjectiveSpec(StrictModel):
    """Weighted sum w_time T + w_effort int u^2 dt + w_energy int |u v| dt; a bare name means weight 1."""

    time: Number = Field(0.0, ge=0, description="weight of the final time T [1/s]")
    effort: Number = Field(0.0, ge=0, description="weight of int u^2 dt [1/(N^2 m^2 s)]")
    energy: Number = Field(0.0, ge=0, description="weight of the actuator work int |u v| dt [1/J]")

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, value):
        if isinstance(value, str):
            if value not in ("time", "effort", "energy"):
                raise ValueError(f"expected time, effort, energy or a mapping of weights, got {value!r}")
            return {value: 1.0}
        return value

    @model_validator(mode="after")
    def _something(self):
        if self.time == 0 and self.effort == 0 and self.energy == 0:
            raise ValueError("at least one of time, effort, energy must have a positive weight")
        return self


class HorizonSpec(StrictModel):
    """Fixed final time, or free within bounds."""

    T: Number | Literal["free"] = Field("free", description="final time [s], or 'free'")
    min: Number = Field(0.1, gt=0, description="lower bound of a free final time [s]")
    max: Number = Field(30.0, gt=0, description="upper bound of a free final time [s]")
    guess: Number | None = Field(None, gt=0, description="initial guess of the final time [s]")

    @model_validator(mode="after")
    def _bounds(self):
        if self.T == "free":
            if not self.min < self.max:
                raise ValueError(f"min must be below max, got min={self.min}, max={self.max} [s]")
        elif not self.T > 0:
            raise ValueError(f"T must be positive [s], got {self.T}")
        return self

    @property
    def free(self) -> bool:
        return self.T == "free"


# ---------------------------------------------------------------------------- transcription
class MeshRefinementSpec(StrictModel):
    """Add intervals where the dynamics residual between collocation points exceeds a tolerance."""

    tolerance: Number | None = Field(
        None,
        gt=0,
        description="largest passive-joint torque residual allowed (default: 1e-6 x max(1, largest torque limit / 10 N m)) [N m]",
    )
    max_rounds: int = Field(10, ge=1, description="refinement rounds, each re-solving warm-started [-]")
    max_intervals: int = Field(6000, ge=2, description="stop refining beyond this many intervals [-]")
    samples_per_interval: int = Field(20, ge=2, description="residual samples per interval [-]")
    degree: int | None = Field(
        None,
        ge=1,
        le=9,
        description=(
            "collocation degree of the refinement's re-solves (radau, legendre; default: the "
            "transcription's, at least 7): a higher degree reaches the residual tolerance on far fewer "
            "intervals [-]"
        ),
    )
    cost_tolerance: Number | None = Field(
        1e-5,
        gt=0,
        description=(
            "also halve the intervals where a bounded control is off its bounds (interior arcs, switches), "
            "until the cost's estimated discretization error is below this x |cost| (null: the residual "
            "alone decides) [-]"
        ),
    )
    align_switches: bool = Field(
        False,
        description=(
            "first re-solve as phases of free duration, one per run of the same control saturation, so "
            "that bang-bang switches fall on interval boundaries [-]"
        ),
    )


class TranscriptionSpec(StrictModel):
    method: Literal["radau", "legendre", "hermite_simpson", "multiple_shooting"] = Field(
        "radau",
        description="direct collocation (radau, legendre), hermite_simpson, or multiple_shooting (RK4) [-]",
    )
    intervals: int = Field(60, ge=2, le=20000, description="number of intervals N [-]")
    degree: int = Field(
        5,
        ge=1,
        le=9,
        description=(
            "collocation polynomial degree d (default 5: a minimum-time swing-up refines to a 1e-6 N m residual "
            "on ~150 to 300 intervals, against ~1500 to 3000 at degree 3) [-]"
        ),
    )
    rk4_steps: int = Field(4, ge=1, le=100, description="RK4 sub-steps per interval (multiple shooting) [-]")
    interval_lengths: Literal["uniform", "optimized"] = Field(
        "uniform",
        description="uniform h = T/N, or lengths optimized as variables, bounded to 0.2..5 x T/N [-]",
    )
    mesh_refinement: MeshRefinementSpec | None = Field(
        default_factory=MeshRefinementSpec,
        description="mesh refinement (default: on, to its default tolerance; null: off)",
    )
    scaling: Literal["robot", "none"] = Field(
        "none",
        description=(
            "NLP variables scaled to unit size by the robot (velocities by 4 pi / the hanging period, "
            "torques by the effort limits) or not scaled [-]"
        ),
    )
    brake_relaxation: Number = Field(
        0.0,
        ge=0,
        description=(
            "upper bound of a brake's power over its torque limit, tau v / brake_torque (0: exact, a brake only "
            "resists motion; the screening's coarse solves relax it by initial_guess.screening.brake_relaxation) "
            "[rad/s]"
        ),
    )


# ---------------------------------------------------------------------------- initial guess
ANGLE_TOLERANCE = [0.05 * math.pi, 0.05]
"""Book (3.78)'s settling half-widths of the two angles [rad], the rewinding's default."""


class RewindingSpec(StrictModel):
    """The book's rewinding method (section 3.2): fall from near the target under artificial
    friction tau = -mu v on the active joints, search mu for the shortest settling time t_d,
    then reverse time and velocities."""

    epsilon: Number = Field(
        0.01, description="offset of the start of the fall from the target, on joint_offset [rad]"
    )
    joint_offset: str | None = Field(
        None, description="joint whose angle is offset by epsilon (default: the first) [-]"
    )
    mu_min: Number | None = Field(
        None,
        gt=0,
        description=(
            "smallest friction coefficient searched (default: 0.02 mu_s, with mu_s = |E_top - E_bottom| / "
            "(2 pi omega n_a) from the robot: the friction that dissipates the energy in one period of "
            "its slowest oscillation at 1 rad of swing, shared by its n_a actuated joints) [N m s/rad]"
        ),
    )
    mu_max: Number | None = Field(
        None, gt=0, description="largest friction coefficient searched (default: mu_s) [N m s/rad]"
    )
    mu_step: Number | None = Field(
        None, gt=0, description="grid step of the global search (default: 1/80 of the range) [N m s/rad]"
    )
    refine: bool = Field(True, description="refine the best grid points with a bounded scalar search [-]")
    settling: Literal["first_entry", "stay", "angles"] = Field(
        "first_entry",
        description="t_d: first entry into the settling set, entry after which the state stays, or angles only [-]",
    )
    angle_tolerance: list[Number] | Number = Field(
        default_factory=lambda: list(ANGLE_TOLERANCE),
        description=(
            "settling set half-widths of the angles, one for every joint or one per joint [rad] (default: "
            "book (3.78)'s two, the second for every joint after the first on a longer arm)"
        ),
    )
    velocity_tolerance: list[Number] | Number = Field(
        0.05, description="settling set half-widths of velocities [rad/s]"
    )
    step: Number = Field(1e-3, gt=0, description="RK4 step of the fall simulation [s]")
    max_time: Number = Field(40.0, gt=0, description="longest fall simulated [s]")
    max_torque: Number | None = Field(
        None, gt=0, description="only accept mu whose peak |tau| stays below this [N m]"
    )
    torque_bound: bool = Field(
        False,
        description="bound the OCP's torques by the rewinding trajectory's peak |u| (the book 3.2 comparison) [-]",
    )
    fallback_energy_fraction: Number = Field(
        0.05,
        gt=0,
        lt=1,
        description="if no mu settles, cut the fall where E - E_bottom has dropped to this fraction of E_top - E_bottom [-]",
    )

    @model_validator(mode="after")
    def _range(self):
        if self.mu_min is not None and self.mu_max is not None and not self.mu_min < self.mu_max:
            raise ValueError(f"mu_min must be below mu_max, got {self.mu_min} >= {self.mu_max} [N m s/rad]")
        return self


class MultistartSpec(StrictModel):
    """Global search: multiple shooting on a few arcs with optimized durations, from random
    bang-bang controls simulated forward; the best solutions seed the fine transcription."""

    starts: int = Field(8, ge=1, le=1000, description="random starts [-]")
    arcs: int = Field(12, ge=2, le=200, description="constant-control arcs [-]")
    rk4_step: Number = Field(0.05, gt=0, description="largest RK4 step inside an arc [s]")
    max_arc: Number | None = Field(
        None, gt=0, description="longest arc [s] (default: 1.25 x reference horizon / arcs)"
    )
    keep: int = Field(3, ge=1, description="distinct best solutions passed on to the fine transcription [-]")
    seed: int = Field(0, description="random seed, recorded in the summary [-]")
    max_iterations: int = Field(150, ge=1, description="NLP iterations per start [-]")
    torque_scale: Number | None = Field(
        None, gt=0, description="amplitude of the random controls where the torque is unbounded [N m]"
    )


class SimulationGuessSpec(StrictModel):
    """A controller simulated from the initial state (numeric plant)."""

    controller: Literal["zero", "constant", "pd"] = Field(
        "zero", description="zero torque, constant u, or PD to the final q [-]"
    )
    u: list[Number] | Number = Field(0.0, description="constant torque [N m] (controller: constant)")
    kp: Number = Field(10.0, ge=0, description="PD stiffness [N m/rad]")
    kd: Number = Field(2.0, ge=0, description="PD damping [N m s/rad]")
    duration: Number | None = Field(None, gt=0, description="simulated time [s] (default: the horizon guess)")


class PassivePathSpec(StrictModel):
    """Active joints moved in stages, passive joints from the conserved momentum (chapter 4 robots)."""

    stages: list[list[str]] | None = Field(
        None,
        description=(
            "active joints moved together in each stage, stages in order (default: all at once to a final q, "
            "one at a time to an end-effector target) [-]"
        ),
    )
    starts: int = Field(60, ge=1, description="multistart of the stage targets of an end-effector target [-]")
    seed: int = Field(0, description="random seed of that multistart [-]")
    orders: Literal["given", "all"] = Field(
        "all", description="stage orders tried: the given (or default) order only, or every permutation [-]"
    )
    horizon_factors: list[Annotated[Number, Field(gt=0)]] = Field(
        default_factory=lambda: [0.5, 0.75, 1.0, 1.5],
        min_length=1,
        description="horizons of the guesses as factors of horizon.guess, tried in this order, short first (free final time) [-]",
    )


class RandomPathSpec(StrictModel):
    """Random smooth paths between the boundary states, screened on a coarse mesh (the default
    global search of a minimum-time problem; scales from the robot, see planner.guesses.scales)."""

    starts: int = Field(
        16, ge=1, le=2000, description="random paths generated (screening may stop earlier) [-]"
    )
    seed: int = Field(0, description="random seed, recorded in the summary [-]")
    horizons: tuple[Annotated[Number, Field(gt=0)], Annotated[Number, Field(gt=0)]] = Field(
        (0.3, 2.0),
        description="horizons drawn log-uniformly in this range x the robot's horizon estimate [-]",
    )
    amplitude: Number = Field(1.0, gt=0, description="standard deviation of the path's sine amplitudes [rad]")
    revolutions: Number = Field(
        0.5,
        ge=0,
        le=1,
        description=(
            "share of the starts followed by a copy that turns one joint free to turn, other than the base, "
            "a revolution or more and back [-]"
        ),
    )
    intervals_per_period: int = Field(
        10, ge=2, description="coarse intervals per oscillation period over the longest horizon [-]"
    )
    max_iterations: int = Field(
        200,
        ge=1,
        description="NLP iterations of each coarse solve of a start (a start that needs more is dropped) [-]",
    )
    start_solve: Literal["objective", "continuation", "alternate"] = Field(
        "alternate",
        description=(
            "each start's coarse solve: the objective alone (one solve: cheap, and enough where the "
            "torque is strong), the continuation (a fixed-horizon minimum-effort solve, effort_steps "
            "effort weights, the objective: finds the pumping swing-ups of weak motors), or alternate "
            "(the 1st, 3rd, ... start the continuation, the 2nd, 4th, ... the objective alone) [-]"
        ),
    )
    start_options: dict[str, Any] = Field(
        default_factory=lambda: {"mu_strategy": "adaptive"},
        description=(
            "solver options of the starts' coarse solves, under the problem's own (the hops use the "
            "problem's alone) [-]"
        ),
    )
    scaling: Literal["robot", "none"] = Field(
        "none",
        description=(
            "NLP variable scaling of the starts' and hops' coarse solves (see transcription.scaling; "
            "the fine solves keep the transcription's) [-]"
        ),
    )
    effort_steps: int = Field(
        1,
        ge=0,
        description=(
            "default continuation effort weights (0.1, 0.01) each start's coarse solve runs through, "
            "the largest first, between the fixed-horizon minimum-effort solve and the objective [-]"
        ),
    )
    agree: int = Field(3, ge=1, description="starts that must reach the best cost before screening stops [-]")
    min_starts: int = Field(8, ge=1, description="starts screened before the agreement rule may stop [-]")
    hops: int = Field(
        160,
        ge=0,
        description=(
            "basin hops after the starts, when they did not agree: perturbations of the best coarse "
            "solution so far, each solved for the objective (0: none) [-]"
        ),
    )
    hop_patience: int = Field(
        50,
        ge=1,
        description="a chain of basin hops stops after this many hops in a row that found nothing better [-]",
    )
    hop_chains: int = Field(
        1,
        ge=1,
        description=(
            "chains of basin hops, each from the next best distinct basin of the starts, sharing the hops [-]"
        ),
    )
    hop_round: int = Field(
        2,
        ge=1,
        description=(
            "hops solved from one centre before it may move (in parallel where there are workers; the plan "
            "does not depend on their number) [-]"
        ),
    )
    hop_check: int = Field(
        8,
        ge=0,
        description=(
            "basin hops after starts that agreed, to test the agreement: a hop that finds a better basin "
            "turns them into a chain of hop_patience (0: no hops after agreement) [-]"
        ),
    )
    hop_iterations: int = Field(
        150,
        ge=1,
        description="NLP iterations of each hop's coarse solve (a hop that needs more is dropped) [-]",
    )
    hop_amplitudes: tuple[Annotated[Number, Field(gt=0)], Annotated[Number, Field(gt=0)]] = Field(
        (0.2, 1.0),
        description="a hop's path waves have a standard deviation drawn log-uniformly in this range [rad]",
    )
    hop_revolutions: Number = Field(
        0.3,
        ge=0,
        le=1,
        description="share of the hops that also turn one joint free to turn, other than the base, once around [-]",
    )
    keep: int = Field(
        4,
        ge=1,
        description="distinct coarse basins solved on the fine mesh (the coarse ranking can mislead) [-]",
    )
    keep_within: Number = Field(
        0.1,
        ge=0,
        description="a further basin goes on to the fine mesh only within this relative cost of the best [-]",
    )
    workers: int | Literal["auto"] = Field(
        "auto",
        description=(
            "worker processes solving the starts (auto: $PLANNER_WORKERS, else the usable cores, at most 8; "
            "1: in this process) [-]"
        ),
    )
    batch: int = Field(
        2,
        ge=1,
        description=(
            "starts read before the agreement rule is applied, in this process as in any pool: the plan does "
            "not depend on the number of workers [-]"
        ),
    )


class PerturbationSpec(StrictModel):
    """Every guess scaled by (1 + relative r), r ~ N(0, 1) seeded: a rounding-level change, to
    test that a result does not hang on the last digits of its start."""

    relative: Number = Field(1e-10, gt=0, le=1e-3, description="size of the relative change [-]")
    seed: int = Field(0, description="random seed of r [-]")


class ScreeningSpec(StrictModel):
    """Many guesses of one provider (passive path: stage orders x horizons) are solved first on a
    coarse transcription; the best distinct ones go on to the problem's own transcription."""

    intervals: int = Field(40, ge=2, description="intervals of the coarse transcription [-]")
    degree: int = Field(3, ge=1, le=9, description="collocation degree of the coarse transcription [-]")
    keep: int = Field(
        2, ge=1, description="distinct best coarse solutions solved on the fine transcription [-]"
    )
    max_iterations: int = Field(
        600, ge=1, description="iteration limit of each coarse solve (a start that needs more is dropped) [-]"
    )
    agree: int = Field(
        2, ge=1, description="stop once this many starts reached the best cost so far (within 1e-3) [-]"
    )
    min_starts: int = Field(3, ge=1, description="starts screened before the agreement rule may stop [-]")
    brake_relaxation: Number = Field(
        0.01,
        ge=0,
        description=(
            "the coarse solves' transcription.brake_relaxation: tau v <= 0 is a complementarity, on which most "
            "coarse starts fail exactly; the fine solves start from the relaxed optima and are exact [rad/s]"
        ),
    )


class FreePathSpec(StrictModel):
    """A collision-free path through joint space (a roadmap of random configurations searched for
    the shortest free path), traversed from rest to rest over the horizon guess at zero torque."""

    samples: int = Field(
        600, ge=10, description="random configurations per round of the roadmap (x the joint count) [-]"
    )
    rounds: int = Field(5, ge=1, description="rounds of samples before the search gives up [-]")
    neighbours: int = Field(12, ge=2, description="edges tried from each configuration [-]")
    clearance: Number = Field(
        2.0, ge=1, description="clearance the path keeps, as a multiple of scene.margin [-]"
    )
    seed: int = Field(0, description="random seed [-]")


class APChainSpec(StrictModel):
    """Seed 003's chain of A and P segments (:mod:`planner.methods.ap_chain`)."""

    step: Number = Field(5.0, gt=0, le=45, description="lattice step of the search [deg]")
    switch_cost: Number = Field(0.5, ge=0, description="cost of a brake event, as joint-space length [rad]")
    max_expansions: int = Field(200_000, ge=100, description="search states expanded before it gives up [-]")
    clearance: Number = Field(
        2.0, ge=1, description="clearance the chain keeps, as a multiple of scene.margin [-]"
    )


GuessType = Literal[
    "linear",
    "csv",
    "simulation",
    "rewinding",
    "multistart",
    "passive_path",
    "random",
    "free_path",
    "ap_chain",
]


class GuessSpec(StrictModel):
    """Initial guess (one type, or several candidates: the best solution wins)."""

    type: GuessType | Literal["auto"] | list[GuessType] = Field(
        "auto",
        description=(
            "linear, csv, simulation, rewinding, multistart, passive_path, random, free_path, ap_chain "
            "(seed 003's A/P chain: phases of brake modes; the modes of task.modes where given), a list "
            "of them, or auto (task.modes given: ap_chain; minimum time: random; a swing-up of fixed "
            "time: rewinding; else linear, or free_path when the scene has obstacles) [-]"
        ),
    )
    path: str | None = Field(
        None, description="CSV trajectory file (type csv), relative to the problem file [path]"
    )
    rewinding: RewindingSpec = Field(default_factory=RewindingSpec)
    multistart: MultistartSpec = Field(default_factory=MultistartSpec)
    simulation: SimulationGuessSpec = Field(default_factory=SimulationGuessSpec)
    passive_path: PassivePathSpec = Field(default_factory=PassivePathSpec)
    screening: ScreeningSpec = Field(default_factory=ScreeningSpec)
    random: RandomPathSpec = Field(default_factory=RandomPathSpec)
    free_path: FreePathSpec = Field(default_factory=FreePathSpec)
    ap_chain: APChainSpec = Field(default_factory=APChainSpec)
    perturbation: PerturbationSpec | None = Field(
        None, description="rounding-level change of every guess (tests of fragility; default none)"
    )

    @model_validator(mode="after")
    def _csv_path(self):
        types = self.type if isinstance(self.type, list) else [self.type]
        if "csv" in types and not self.path:
            raise ValueError("type csv needs path (a trajectory CSV file)")
        return self


class ContinuationSpec(StrictModel):
    """Solves run before the final one, each warm-starting the next."""

    effort_weights: list[Number] | None = Field(
        None,
        description="effort weights [1/(N^2 m^2 s)] solved in order before the objective's own (default for time: [0.1, 0.01])",
    )
    torque_scales: list[Number] = Field(
        default_factory=list,
        description="torque-bound factors solved in order before 1 (e.g. [2, 1.5, 1.2]) [-]",
    )
    fixed_time_first: bool = Field(
        True,
        description="free-time problems: first solve minimum effort with the guess's horizon fixed [-]",
    )

    @field_validator("torque_scales")
    @classmethod
    def _positive(cls, value):
        if any(s <= 0 for s in value):
            raise ValueError(f"torque scales must be positive, got {value}")
        return value


class SolverSpec(StrictModel):
    name: Literal["ipopt", "fatrop", "sqpmethod"] = Field("ipopt", description="CasADi NLP solver [-]")
    max_iterations: int = Field(3000, ge=1, description="iteration limit [-]")
    time_budget: Number | None = Field(
        None,
        gt=0,
        description="wall time of the whole plan; the best result within it is reported as such [s]",
    )
    tolerance: Number = Field(1e-8, gt=0, description="convergence tolerance [-]")
    options: dict[str, Any] = Field(
        default_factory=dict, description="options passed to the solver, in its own units [-]"
    )


class VerificationSpec(StrictModel):
    samples_per_interval: int = Field(
        20, ge=20, description="dense resampling for the check, >= 20 per interval [-]"
    )
    passive_residual: Number | None = Field(
        None,
        gt=0,
        description="largest passive-joint torque residual accepted (default: 1e-6 x max(1, largest torque limit / 10 N m)) [N m]",
    )
    bounds: Number = Field(
        1e-6, gt=0, description="largest bound or boundary-condition violation accepted [SI]"
    )
    brake_power: Number = Field(
        1e-6,
        gt=0,
        description="largest power a brake may put into its joint, tau_b v on the dense samples, relative to "
        "its peak power brake_torque x max|v| [-]",
    )


class OutputSpec(StrictModel):
    csv: bool = Field(True, description="write trajectory.csv [-]")
    mcap: bool = Field(True, description="write trajectory.mcap [-]")
    plots: bool = Field(True, description="write PNG plots [-]")
    animation: bool = Field(
        True, description="write animation.html, the plan in 3-D (a self-contained page) [-]"
    )
    sample_period: Number = Field(
        1e-3,
        gt=0,
        description=(
            "time step of the CSV and MCAP samples [s]; when not set, a plan whose motion the "
            "independent check cannot resolve at 1 ms is written at 0.5, 0.25 or 0.125 ms, and the "
            "summary says so"
        ),
    )
    rewinding: bool = Field(
        True, description="also write the rewinding trajectory (rewinding.csv) when computed [-]"
    )
    verification: VerificationSpec = Field(default_factory=VerificationSpec)


# ---------------------------------------------------------------------------- closed loop
class TVLQRSpec(StrictModel):
    Q: list[Number] | Number | None = Field(
        None,
        description=(
            "state weights, diagonal [1/rad^2, 1/(rad/s)^2] (default: 100 on every position, 10 on "
            "every velocity)"
        ),
    )
    R: list[Number] | Number = Field(0.1, description="torque weights, diagonal [1/(N m)^2]")

    def state_weights(self, nq: int) -> list[float] | float:
        """Q as given, else the default for a robot of ``nq`` positions (and as many velocities);
        a ProblemError where a list does not have 2 nq entries (checked before any plan)."""
        if self.Q is None:
            return [100.0] * nq + [10.0] * nq
        if isinstance(self.Q, list) and len(self.Q) != 2 * nq:
            raise ProblemError(
                f"verify.tvlqr.Q: expected {2 * nq} diagonal entries (a position and a velocity per "
                f"joint), got {len(self.Q)}"
            )
        return self.Q


class PDSpec(StrictModel):
    kp: Number = Field(50.0, ge=0, description="stiffness on the actuated joints [N m/rad]")
    kd: Number = Field(5.0, ge=0, description="damping on the actuated joints [N m s/rad]")


class PolePlacementSpec(StrictModel):
    poles: list[Number] = Field(
        [-5.5, -8.0, -10.0, -15.0], description="closed-loop eigenvalues of the error dynamics [1/s]"
    )


class EnergySpec(StrictModel):
    """Book 3.1 swing-up gains (defaults: the book's Acrobot values)."""

    alpha1: Number = Field(0.5, gt=0, description="energy weight [1/J^2]")
    alpha2: Number = Field(30.0, gt=0, description="active-angle weight [1/rad^2]")
    eta: Number = Field(25.0, gt=0, description="beta = eta / b_a [kg m^2]")
    gamma0: Number = Field(1.6, gt=0, description="gamma = gamma0 (E + E0 + eps) [1/J]")
    eps: Number = Field(0.5, gt=0, description="offset of gamma [J]")
    E0: Number | None = Field(None, description="target energy (default: upright at rest) [J]")
    F: list[Number] | None = Field(
        None, description="balance gain, tau = -F x (default: LQR with Q = I, R = 0.5) [N m/rad, N m s/rad]"
    )
    eps_q: tuple[Number, Number] = Field(
        (math.pi / 6, math.pi / 6), description="attractive area: |q1|, |q1 + q2| [rad]"
    )
    eps_E: Number = Field(1.0, gt=0, description="attractive area: |E - E0| [J]")


class PFLSpec(StrictModel):
    kp: Number = Field(100.0, ge=0, description="outer-loop stiffness [1/s^2]")
    kd: Number = Field(20.0, ge=0, description="outer-loop damping [1/s]")


class SlidingModeSpec(StrictModel):
    alpha: Number = Field(5.0, gt=0, description="linear sliding-surface gain [1/s]")
    beta: Number = Field(2.0, gt=0, description="terminal sliding-surface gain [rad^(1-p)/s]")
    p: Number = Field(0.6, gt=0, lt=1, description="terminal exponent [-]")
    k1: Number = Field(10.0, ge=0, description="linear reaching gain [1/s]")
    k2: Number = Field(5.0, ge=0, description="terminal reaching gain [rad^(1-r)/s^(2-r)]")
    r: Number = Field(0.6, gt=0, lt=1, description="reaching exponent [-]")


_NMPC = NMPCOptions()
_NMPC_FTSM = NMPCSlidingModeOptions()


class NMPCSpec(StrictModel):
    """Nonlinear MPC tracking the reference (:class:`planner.control.NMPC`, defaults from
    :class:`planner.control.NMPCOptions`)."""

    horizon: int = Field(_NMPC.horizon, ge=1, description="shooting steps N [-]")
    dt: Number = Field(_NMPC.dt, gt=0, description="shooting step and re-solve period [s]")
    substeps: int = Field(_NMPC.substeps, ge=1, description="RK4 steps per shooting step [-]")
    Q: list[Number] | Number | None = Field(
        _NMPC.Q,
        description="state weights, diagonal (default: 10 per angle, 1 per velocity) [1/rad^2, 1/(rad/s)^2]",
    )
    R: list[Number] | Number = Field(_NMPC.R, description="torque weights, diagonal [1/(N m)^2]")
    solver: Literal[NMPC_SOLVERS] = Field(_NMPC.solver, description="NLP solver [-]")
    qpsol: Literal[QP_SOLVERS] = Field(_NMPC.qpsol, description="QP solver of sqpmethod [-]")
    rti: bool = Field(_NMPC.rti, description="sqpmethod: one SQP step per sample (real-time iteration) [-]")
    max_iterations: int = Field(
        _NMPC.max_iterations, ge=1, description="iteration cap of the converging solvers [-]"
    )
    codegen: bool = Field(
        _NMPC.codegen, description="generate and compile C for the solver (falls back if no compiler) [-]"
    )
    time_budget: Number | None = Field(
        _NMPC.time_budget, gt=0, description="a slower solve is not applied (default: none) [s]"
    )

    def options(self) -> NMPCOptions:
        """These settings as the controller's options (the fields not in the schema at their
        defaults)."""
        return NMPCOptions(**self.model_dump())


class NMPCSlidingModeSpec(StrictModel):
    """Book 4.6: NMPC plans toward task.final.end_effector online, FTSM (verify.ftsm) tracks it
    (:class:`planner.control.NMPCSlidingMode`, defaults from
    :class:`planner.control.NMPCSlidingModeOptions`)."""

    horizon: int = Field(_NMPC_FTSM.horizon, ge=1, description="shooting steps N [-]")
    dt: Number = Field(_NMPC_FTSM.dt, gt=0, description="shooting step [s]")
    replan: Number | None = Field(_NMPC_FTSM.replan, gt=0, description="re-planning period (default dt) [s]")
    end_weight: Number = Field(
        _NMPC_FTSM.end_weight, ge=0, description="terminal weight on the end-point error [1/m^2]"
    )
    stage_weight: Number = Field(
        _NMPC_FTSM.stage_weight, ge=0, description="stage weight on the end-point error [1/(m^2 s)]"
    )
    velocity_weight: Number = Field(
        _NMPC_FTSM.velocity_weight, ge=0, description="terminal weight on the joint velocities [s^2/rad^2]"
    )
    R: Number = Field(_NMPC_FTSM.R, gt=0, description="torque weight [1/(N^2 m^2 s)]")
    u_max: Number | None = Field(
        _NMPC_FTSM.u_max, gt=0, description="torque bound of the plan (default: the effort limits) [N m]"
    )

    def options(self, frame: str, ftsm: dict[str, float] | None = None) -> NMPCSlidingModeOptions:
        """These settings as the controller's options, with the target's ``frame`` and the
        tracker's gains ``ftsm`` (the fields not in the schema at their defaults)."""
        return NMPCSlidingModeOptions(**self.model_dump(), frame=frame, ftsm=ftsm)


ControllerName = Literal[
    "tvlqr",
    "pd",
    "feedforward",
    "pole_placement",
    "collocated_pfl",
    "noncollocated_pfl",
    "ftsm",
    "energy",
    "nmpc",
    "nmpc_ftsm",
    "geometric_phase",
    "partition",
    "two_stage",
]
CaseSetName = Literal[
    "nominal", "book_3_2", "book_3_2_parts", "params_10", "params_20", "delays", "impulse", "book_4_6"
]


class MonteCarloNoiseSpec(StrictModel):
    """Uniform measurement noise of a Monte-Carlo run (peak values; 0: none)."""

    q: Number = Field(0.0, ge=0, description="peak noise on every measured position [rad or m]")
    v: Number = Field(0.0, ge=0, description="peak noise on every measured velocity [rad/s or m/s]")


class MonteCarloBody(StrictModel):
    """Random cases: each run draws every body's mass and inertia (and every spring's stiffness
    and rotor's inertia) uniformly within +-``params`` %, independently, and a control delay
    uniformly in 0 ... ``delay`` samples; its measurement noise has a seed of its own."""

    samples: int = Field(20, ge=1, le=100000, description="number of random runs per controller [-]")
    seed: int = Field(0, ge=0, description="seed of the draws (run i's noise: seed + i) [-]")
    params: Number = Field(10.0, ge=0, lt=100, description="half-width of the parameter draws [%]")
    noise: MonteCarloNoiseSpec = Field(default_factory=MonteCarloNoiseSpec)
    delay: int = Field(0, ge=0, le=100, description="largest control delay drawn [control samples]")


class MonteCarloSpec(StrictModel):
    """``{monte_carlo: {...}}`` in ``verify.cases``."""

    monte_carlo: MonteCarloBody


CaseSet = CaseSetName | MonteCarloSpec


class GeometricPhaseSpec(StrictModel):
    """Seed 001's geometric-phase rest-to-rest control (``planner.control.GeometricPhasePPR`` for a
    PPR arm, ``GeometricPhaseIcebot`` for the icebot); defaults: the seed's."""

    gain: Number | None = Field(
        None,
        gt=0,
        description=(
            "bound of the bang-bang inputs (default: the seed's 1 for the PPR's chained inputs, 5 for "
            "the icebot's joint accelerations) [m/s^2 or rad/s^2]"
        ),
    )
    side: Number = Field(1.0, gt=0, description="the PPR's rectangle side along xi1 [m]")
    side_limit: Number = Field(math.pi, gt=0, description="the icebot's largest square side [rad]")
    switching: Number = Field(1e-3, gt=0, description="band about the switching curve [m or rad]")
    tolerance: Number = Field(
        1e-4, gt=0, description="a move ends within this of its target [m or rad, per s]"
    )


class PartitionSpec(StrictModel):
    """Book 3.3's partition control of the UTGR (``planner.control.PartitionSwingUp``); defaults:
    the book's gains and thresholds."""

    k1: Number = Field(0.01, gt=0, description="energy weight of V [1/J]")
    k2: Number = Field(1.0, gt=0, description="weight of x5^2 in V [s^2]")
    k3: Number = Field(1.0, gt=0, description="weight of x6^2 in V [s^2]")
    lambda1: Number = Field(0.5, gt=0, description="damping of x6 in dV/dt [N m s]")
    lambda2: Number = Field(1.5, gt=0, description="damping of x5 in dV/dt [N m s]")
    eps: list[Number] = Field(
        [math.pi / 6, math.pi / 6, math.pi / 6, 0.1],
        min_length=4,
        max_length=4,
        description="attractive area eps1..eps3 [rad] and eps4 [J]",
    )
    wrap: bool = Field(False, description="the angles in V wrapped (True) or as printed [-]")


class TwoStageSpec(StrictModel):
    """Book 3.4's reduced-order two-stage control of an n-link vertical arm with one passive joint
    (``planner.control.TwoStageSwingUp``). Its gains differ per arm and per passive joint, so they
    have no defaults: book 3.4's two cases are ``problems/book_3_4_case1_two_stage.yaml`` and
    ``problems/book_3_4_case2_two_stage.yaml``. The thresholds default to the book's."""

    gammas: dict[str, Annotated[Number, Field(gt=0)]] = Field(
        description="stage 1's damping gamma_k of each folded joint, by joint name [1/s]"
    )
    mu1: Number = Field(gt=0, description="energy weight of the reduced arm's V_a [-]")
    mu2: Number = Field(gt=0, description="angle weight of the reduced arm's V_a [-]")
    gamma_c: Number = Field(gt=0, description="stage 2's constant damping of the swing-up law [-]")
    eta: Number = Field(gt=0, description="stage 2's swing-up gain [-]")
    break_joint: str | None = Field(
        None,
        description=(
            "the joint that splits the arm into two composite links when joint 1 is passive (default: "
            "joint 2); with another joint passive it is that joint [-]"
        ),
    )
    E0: Number | None = Field(None, description="energy of the upright at rest (default: from the model) [J]")
    K: list[Number] | None = Field(
        None,
        min_length=4,
        max_length=4,
        description="the reduced arm's balance gain on [q1, qv, q1', qv'] (default: its LQR) [-]",
    )
    Q: Number = Field(1.0, gt=0, description="LQR state weight (x identity) where K is not given [-]")
    R: Number = Field(0.5, gt=0, description="LQR input weight where K is not given [-]")
    rho_fold: list[Annotated[Number, Field(gt=0)]] = Field(
        [1e-5, 1e-5],
        min_length=2,
        max_length=2,
        description="stage 2 starts with every folded joint within rho_1k [rad] and rho_2k [rad/s] of rest",
    )
    rho_q: list[Annotated[Number, Field(gt=0)]] = Field(
        [math.pi / 6, math.pi / 6],
        min_length=2,
        max_length=2,
        description="attractive area: |q1| <= rho_11 and |q1 + qv| <= rho_1v [rad]",
    )
    rho_e: Number = Field(0.5, gt=0, description="attractive area: |E - E0| <= rho_e [J]")


class ImpulseSpec(StrictModel):
    torque: Number = Field(1.0, description="torque of the pulse on joint [N m]")
    duration: Number = Field(0.01, gt=0, description="length of the pulse [s]")
    joint: str | None = Field(None, description="joint pushed (default: the first passive joint) [-]")
    at: Number = Field(
        0.5, ge=0, le=1, description="time of the pulse as a fraction of the reference duration [-]"
    )


class VerifySpec(StrictModel):
    """The closed-loop robustness study run by ``planner verify``."""

    controllers: list[ControllerName] = Field(["tvlqr"], description="controllers compared [-]")
    reference: Literal["planned", "rewinding"] = Field("planned", description="trajectory tracked [-]")
    plan_torque_fraction: Number = Field(
        1.0,
        gt=0,
        le=1,
        description="plan within this fraction of the effort limits, keeping the rest for feedback [-]",
    )
    duration: Number | None = Field(None, gt=0, description="simulated time (default: reference + 5 s) [s]")
    plant_dt: Number = Field(1e-3, gt=0, description="plant RK4 step [s]")
    control_dt: Number = Field(1e-3, gt=0, description="controller period [s]")
    cases: list[CaseSet] = Field(
        ["nominal", "book_3_2", "params_10", "params_20", "delays", "impulse"],
        description="named case sets, and {monte_carlo: {samples, seed, params, noise, delay}} [-]",
    )
    success_tolerance: Number = Field(1e-2, gt=0, description="final |x - x_goal| for success [rad, rad/s]")
    seed: int = Field(0, description="seed of the noise [-]")
    impulse: ImpulseSpec = Field(default_factory=ImpulseSpec)
    tvlqr: TVLQRSpec = Field(default_factory=TVLQRSpec)
    pd: PDSpec = Field(default_factory=PDSpec)
    pole_placement: PolePlacementSpec = Field(default_factory=PolePlacementSpec)
    energy: EnergySpec = Field(default_factory=EnergySpec)
    pfl: PFLSpec = Field(default_factory=PFLSpec)
    ftsm: SlidingModeSpec = Field(default_factory=SlidingModeSpec)
    nmpc: NMPCSpec = Field(default_factory=NMPCSpec)
    nmpc_ftsm: NMPCSlidingModeSpec = Field(default_factory=NMPCSlidingModeSpec)
    geometric_phase: GeometricPhaseSpec = Field(default_factory=GeometricPhaseSpec)
    partition: PartitionSpec = Field(default_factory=PartitionSpec)
    two_stage: TwoStageSpec | None = Field(
        None, description="book 3.4's two-stage law's gains (required by the two_stage controller) [-]"
    )

    @model_validator(mode="after")
    def _two_stage_gains(self):
        if "two_stage" in self.controllers and self.two_stage is None:
            raise ValueError(
                "the two_stage controller needs its gains in verify.two_stage (gammas, mu1, mu2, gamma_c, "
                "eta): they differ per arm; book 3.4's are in problems/book_3_4_case1_two_stage.yaml and "
                "problems/book_3_4_case2_two_stage.yaml"
            )
        return self

    @field_validator("cases")
    @classmethod
    def _one_monte_carlo(cls, value):
        if sum(isinstance(c, MonteCarloSpec) for c in value) > 1:  # their rates would be pooled
            raise ValueError(
                "at most one monte_carlo entry: each controller's success rate is over one distribution "
                "(study another one in its own run)"
            )
        return value


class Problem(StrictModel):
    """A planning problem (see the module docstring)."""

    name: str = Field(description="problem name, used in outputs [-]")
    description: str = Field("", description="what the problem is [-]")
    source: str = Field("", description="where the problem comes from: book section, seed, ... [-]")
    robot: RobotSpec
    task: TaskSpec
    objective: ObjectiveSpec
    horizon: HorizonSpec = Field(default_factory=HorizonSpec)
    transcription: TranscriptionSpec = Field(default_factory=TranscriptionSpec)
    initial_guess: GuessSpec = Field(default_factory=GuessSpec)
    continuation: ContinuationSpec = Field(default_factory=ContinuationSpec)
    solver: SolverSpec = Field(default_factory=SolverSpec)
    outputs: OutputSpec = Field(default_factory=OutputSpec)
    verify: VerifySpec = Field(default_factory=VerifySpec, description="closed-loop robustness study [-]")
    scene: SceneSpec = Field(default_factory=SceneSpec, description="obstacles and the links' capsules [-]")
    references: dict[str, Number] = Field(
        default_factory=dict,
        description="published times to compare the final time with, by name [s] (summary: comparison)",
    )

    _path: Path | None = PrivateAttr(None)

    @property
    def path(self) -> Path | None:
        """The file the problem was read from, if any."""
        return self._path

    def resolve(self, relative: str) -> Path:
        """A path given in the problem, relative to the problem file's directory."""
        p = Path(relative)
        if p.is_absolute() or self._path is None:
            return p
        return self._path.parent / p

    @classmethod
    def from_yaml(cls, path: str | Path) -> Problem:
        """Read and validate a problem file.

        Raises:
            ProblemError: missing file, YAML syntax error, wrong types, unknown keys, invalid
                values; the message names the file, the field path and what was expected.
        """
        path = Path(path)
        if not path.is_file():
            raise ProblemError(f"problem file '{path}' does not exist")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ProblemError(f"{path}: cannot read the problem file ({exc})") from None
        return cls.from_text(text, path)

    @classmethod
    def from_text(cls, text: str, path: str | Path | None = None) -> Problem:
        label = str(path) if path is not None else "problem"
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
            reason = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise ProblemError(f"{label}: YAML syntax error{where}: {reason}") from None
        except RecursionError:
            raise ProblemError(f"{label}: YAML nested too deeply") from None
        if not isinstance(data, dict):
            raise ProblemError(
                f"{label}: expected a mapping of problem fields at the top level, got {type(data).__name__}"
            )
        try:
            problem = cls.model_validate(data)
        except ValidationError as exc:
            raise ProblemError(f"{label}: {format_validation_error(exc)}") from None
        except RecursionError:
            raise ProblemError(f"{label}: problem nested too deeply") from None
        problem._path = Path(path) if path is not None else None
        return problem


_TYPE_TAGS = {"float", "int", "str", "bool", "none", "list", "dict", "tuple"}


def _clean_location(loc: tuple) -> str:
    """The field path of a validation error without pydantic's union-member tags."""
    models = {cls.__name__ for cls in _all_models()}
    parts = []
    for part in loc:
        if isinstance(part, str) and (
            "[" in part or part in _TYPE_TAGS or part in models or part.startswith("function-")
        ):
            continue
        parts.append(str(part))
    return ".".join(parts) or "(top level)"


def _all_models() -> list[type]:
    out, todo = [], [StrictModel]
    while todo:
        cls = todo.pop()
        out.append(cls)
        todo.extend(cls.__subclasses__())
    return out


def format_validation_error(exc: ValidationError) -> str:
    """One line naming the first invalid field path and what was expected."""
    errors = exc.errors(include_url=False)
    # In a union, the member that got furthest into the input names the real problem.
    first = max(errors, key=lambda e: len(_clean_location(e["loc"]).split(".")))
    loc = _clean_location(first["loc"])
    group = [e for e in errors if _clean_location(e["loc"]) == loc]
    messages = []
    for e in group:
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        elif e["type"] == "missing":
            msg = "required field is missing"
        else:
            msg = e["msg"].removeprefix("Value error, ")
        if msg not in messages:
            messages.append(msg)
    if len(messages) > 1:
        msg = "expected one of: " + "; or ".join(messages)
    else:
        msg = messages[0]
    rest = len({_clean_location(e["loc"]) for e in errors}) - 1
    more = f" (and {rest} more invalid field{'s' if rest > 1 else ''})" if rest > 0 else ""
    return f"field '{loc}': {msg}{more}"


def schema() -> dict:
    """The JSON Schema of problem files."""
    return Problem.model_json_schema()
