"""The Pinocchio-to-CasADi bridge.

PyPI's ``pin`` wheel has no ``pinocchio.casadi`` module, but its headers hold Pinocchio's
algorithms templated on the scalar type. The compiled module ``planner._bridge._core``
instantiates them on ``casadi::SX`` and hands back serialized ``casadi.Function`` objects; this
module turns those into a :class:`FunctionSet` and caches them on disk, keyed by the URDF text,
the options and the versions of everything that produced them, so that a second load of the same
robot costs milliseconds.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import casadi as ca
import pinocchio as pin  # loads libpinocchio_* before the extension that links them

from .._atomic import write_atomic
from .._version import __version__
from ..errors import BridgeError, RobotError

#: Names of the functions every :class:`FunctionSet` holds, with their inputs.
FUNCTION_SIGNATURES: dict[str, tuple[str, ...]] = {
    "forward_dynamics": ("q", "v", "tau"),
    "inverse_dynamics": ("q", "v", "a"),
    "mass_matrix": ("q",),
    "nonlinear_effects": ("q", "v"),
    "gravity": ("q",),
    "kinetic_energy": ("q", "v"),
    "potential_energy": ("q",),
    "com": ("q",),
    "frame_placement": ("q",),
    "frame_jacobian": ("q",),
}

_CACHE_FORMAT = 1


class FunctionSet:
    """CasADi functions of one robot's rigid-body dynamics, deserialized on first access.

    Attributes are the names of :data:`FUNCTION_SIGNATURES`, for example
    ``fs.forward_dynamics(q, v, tau) -> ddq``. ``frame_placement(q)`` returns every frame at
    once: positions ``p`` (3 x nframes, [m]) and rotations ``R`` (3 x 3 nframes, frame i in
    columns 3i..3i+2); ``frame_jacobian(q)`` returns ``J`` (6 x nv nframes, frame i in columns
    nv i..nv (i+1)), expressed in the world-aligned frame at the frame's origin (linear part first).
    Functions with an extra last input ``theta`` (the 10 standard inertial parameters of every
    body) live in :attr:`parametric` when the source provides them.
    """

    def __init__(
        self,
        serialized: Mapping[str, str | ca.Function],
        parametric: FunctionSet | None = None,
    ) -> None:
        self._items = dict(serialized)
        self.parametric = parametric

    def __getattr__(self, name: str) -> ca.Function:
        items = self.__dict__.get("_items")
        if items is None or name not in items:
            raise AttributeError(name)
        value = items[name]
        if isinstance(value, str):
            value = ca.Function.deserialize(value)
            items[name] = value
        return value

    def names(self) -> list[str]:
        """Names of the functions held."""
        return sorted(self._items)

    def __dir__(self) -> list[str]:
        return [*super().__dir__(), *self._items]


def _extension():
    try:
        from . import _core
    except ImportError as exc:  # pragma: no cover - only on a broken install
        raise BridgeError(
            "the compiled bridge planner._bridge._core is not importable "
            f"({exc}); reinstall planner (make test or pip install -e .)"
        ) from exc
    if _core.pinocchio_version != pin.__version__:
        raise BridgeError(
            f"the bridge was compiled against Pinocchio {_core.pinocchio_version}, "
            f"but Pinocchio {pin.__version__} is installed; reinstall planner"
        )
    return _core


def cache_dir() -> Path:
    """Where generated functions are cached: ``$PLANNER_CACHE_DIR`` or ``~/.cache/planner``."""
    root = os.environ.get("PLANNER_CACHE_DIR")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "planner" / "bridge"


def _cache_key(payload: dict) -> str:
    core = _extension()
    stat = Path(core.__file__).stat()
    versions = {
        "format": _CACHE_FORMAT,
        "planner": __version__,
        "pin": pin.__version__,
        "casadi": ca.__version__,
        # A rebuilt extension (new code, same version number) must not reuse old functions.
        "extension": [stat.st_size, stat.st_mtime_ns],
    }
    text = json.dumps({"versions": versions, **payload}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def generate(
    urdf_xml: str,
    *,
    gravity: Sequence[float],
    armature: Sequence[float],
    locked_joints: Sequence[str] = (),
    reference_q: Sequence[float] = (),
    use_cache: bool = True,
) -> dict:
    """Run the bridge (or read its cached output) for one robot.

    Args:
        urdf_xml: URDF text of the full robot.
        gravity: gravity vector [m/s^2], 3 values.
        armature: rotor inertia of every velocity coordinate of the (reduced) model [kg m^2].
        locked_joints: joints to lock (Pinocchio's ``buildReducedModel``).
        reference_q: full-model configuration giving the locked joints' angles [rad].
        use_cache: read and write the on-disk cache.

    Returns:
        A dict with ``functions`` and ``parametric`` (name to serialized ``casadi.Function``),
        ``theta`` (nominal inertial parameters), ``nq``, ``nv``, ``joint_names``, ``frame_names``.
    """
    payload = {
        "urdf": urdf_xml,
        "gravity": [float(g) for g in gravity],
        "armature": [float(a) for a in armature],
        "locked_joints": list(locked_joints),
        "reference_q": [float(x) for x in reference_q],
    }
    path = cache_dir() / f"{_cache_key(payload)}.json" if use_cache else None
    if path is not None and path.is_file():
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError):
            pass  # unreadable or truncated by another process: regenerate
    try:
        out = _extension().generate(
            urdf_xml,
            payload["gravity"],
            payload["armature"],
            payload["locked_joints"],
            payload["reference_q"],
        )
    except ValueError as exc:
        raise RobotError(f"URDF: {exc}") from exc
    if path is not None:
        try:
            write_atomic(path, json.dumps(out))
        except OSError:
            pass  # a read-only cache only costs time
    return out


def function_set(out: dict) -> FunctionSet:
    """The :class:`FunctionSet` (with its parametric twin) of a :func:`generate` result."""
    return FunctionSet(out["functions"], parametric=FunctionSet(out["parametric"]))
