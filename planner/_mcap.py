"""MCAP files of trajectories: JSON messages with JSON schemas (readable by Foxglove and the
``mcap`` reader), one message per sample on ``/joint_states`` and ``/torques``; a caller may add
its own topics to the same file (``extra``: Foxglove's frame transforms, scene entities,
plottable torques and the URDF, from :func:`planner.viewer.foxglove.foxglove_topics`)."""

from __future__ import annotations

import json
import struct
from collections.abc import Callable
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import Writer

from ._atomic import write_atomic
from .errors import InputError

JOINT_STATE_SCHEMA = {
    "title": "planner.JointState",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "time [s]"},
        "name": {"type": "array", "items": {"type": "string"}},
        "position": {"type": "array", "items": {"type": "number"}, "description": "q [rad]"},
        "velocity": {"type": "array", "items": {"type": "number"}, "description": "v [rad/s]"},
        "acceleration": {"type": "array", "items": {"type": "number"}, "description": "a [rad/s^2]"},
    },
}
TORQUE_SCHEMA = {
    "title": "planner.JointTorques",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "time [s]"},
        "name": {"type": "array", "items": {"type": "string"}},
        "effort": {"type": "array", "items": {"type": "number"}, "description": "tau, every joint [N m]"},
        "actuated": {"type": "array", "items": {"type": "string"}},
        "u": {"type": "array", "items": {"type": "number"}, "description": "actuator torques [N m]"},
        "brakes": {"type": "array", "items": {"type": "string"}},
        "brake": {"type": "array", "items": {"type": "number"}, "description": "brake torques [N m]"},
    },
}


def stamp_ns(t: float) -> int:
    """The MCAP log time [ns] of a sample at time t [s]: round(t 1e9)."""
    return int(round(float(t) * 1e9))


TOPICS = ("/joint_states", "/torques")
"""The planner's own topics (what :func:`read` reads back)."""


def write(
    trajectory,
    path: Path,
    times: np.ndarray,
    metadata: dict[str, dict[str, str]],
    extra: Callable[[Writer, object], None] | None = None,
) -> Path:
    """Write the samples of ``trajectory`` at ``times``, with ``metadata`` records, atomically;
    ``extra(writer, samples)`` adds topics or attachments of the caller's to the open writer
    (``samples``: :meth:`Trajectory.sample` at ``times``)."""
    s = trajectory.sample(times)

    def fill(f) -> None:
        writer = Writer(f)
        writer.start(profile="", library="planner")
        js = writer.register_schema(
            "planner.JointState", "jsonschema", json.dumps(JOINT_STATE_SCHEMA).encode()
        )
        ts = writer.register_schema("planner.JointTorques", "jsonschema", json.dumps(TORQUE_SCHEMA).encode())
        joint_channel = writer.register_channel("/joint_states", "json", js)
        torque_channel = writer.register_channel("/torques", "json", ts)
        for i, t in enumerate(s.t):
            stamp = stamp_ns(t)
            joint = {
                "t": float(t),
                "name": trajectory.joint_names,
                "position": s.q[i].tolist(),
                "velocity": s.v[i].tolist(),
                "acceleration": s.a[i].tolist(),
            }
            torque = {
                "t": float(t),
                "name": trajectory.joint_names,
                "effort": s.tau[i].tolist(),
                "actuated": trajectory.actuated,
                "u": s.u[i].tolist(),
            }
            if trajectory.brakes:
                torque["brakes"] = trajectory.brakes
                torque["brake"] = s.brake[i].tolist()
            writer.add_message(
                joint_channel, log_time=stamp, publish_time=stamp, sequence=i, data=json.dumps(joint).encode()
            )
            writer.add_message(
                torque_channel,
                log_time=stamp,
                publish_time=stamp,
                sequence=i,
                data=json.dumps(torque).encode(),
            )
        if extra is not None:
            extra(writer, s)
        for name, record in metadata.items():
            writer.add_metadata(name, {str(k): str(v) for k, v in record.items()})
        writer.finish()

    return write_atomic(path, fill)


def read(path: Path) -> dict:
    """The samples of a file written by :func:`write`: joint and actuated names, and the arrays
    t, q, v, a, u, tau (one row per message), and the braked joints and their brake torques."""
    if not path.is_file():
        raise InputError(f"MCAP file '{path}' does not exist")
    joints: list[dict] = []
    torques: list[dict] = []
    with path.open("rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(topics=list(TOPICS)):
            record = json.loads(message.data)
            (joints if channel.topic == "/joint_states" else torques).append(record)
    if len(joints) < 2 or len(torques) != len(joints):
        raise InputError(f"MCAP file '{path}': expected matching /joint_states and /torques messages")
    actuated = torques[0]["actuated"]
    brakes = torques[0].get("brakes", [])
    return {
        "joint_names": joints[0]["name"],
        "actuated": actuated,
        "t": np.array([m["t"] for m in joints]),
        "q": np.array([m["position"] for m in joints]),
        "v": np.array([m["velocity"] for m in joints]),
        "a": np.array([m["acceleration"] for m in joints]),
        "u": np.array([m["u"] for m in torques]).reshape(len(torques), len(actuated)),
        "tau": np.array([m["effort"] for m in torques]),
        "brakes": brakes,
        "brake": np.array([m.get("brake", []) for m in torques]).reshape(len(torques), len(brakes)),
    }


def read_metadata(path: Path) -> dict[str, dict[str, str]]:
    """The metadata records of an MCAP file.

    Raises:
        InputError: the file is not a readable MCAP file (truncated, another format).
    """
    try:
        with path.open("rb") as f:
            return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    except (McapError, OSError, ValueError, struct.error) as exc:
        raise InputError(f"{path}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None
