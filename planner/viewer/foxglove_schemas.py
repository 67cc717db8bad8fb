"""JSON schemas of the Foxglove message types that the MCAP file uses, for the ``jsonschema``
schema encoding with ``json`` message encoding.

The ``foxglove-sdk`` package encodes its messages as Protobuf and ships no JSON schemas, so they
are built here, field for field as Foxglove publishes them (the ``schemas/jsonschema`` files of
its SDK): the same titles, field names, types and required fields. Two details matter to the
app: bytes fields are base64 strings (``"contentEncoding": "base64"``, which Foxglove decodes),
and time stamps are ``{"sec", "nsec"}`` objects titled ``time`` (``duration`` for lifetimes).
"""

from __future__ import annotations

from collections.abc import Sequence


def _object(title: str | None, properties: dict, required: Sequence[str] | None = None) -> dict:
    out: dict = {"type": "object"}
    if title is not None:
        out = {"title": title, **out}
    out["properties"] = properties
    out["required"] = list(properties) if required is None else list(required)
    return out


def _array(items: dict) -> dict:
    return {"type": "array", "items": items}


NUMBER = {"type": "number"}
STRING = {"type": "string"}
BOOLEAN = {"type": "boolean"}


def time() -> dict:
    """A time stamp: seconds and nanoseconds since the epoch (here: since the trajectory's t = 0)."""
    return {
        "type": "object",
        "title": "time",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
    }


def duration() -> dict:
    return {
        "type": "object",
        "title": "duration",
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
    }


def vector3() -> dict:
    return _object("foxglove.Vector3", {"x": NUMBER, "y": NUMBER, "z": NUMBER})


def point3() -> dict:
    return _object("foxglove.Point3", {"x": NUMBER, "y": NUMBER, "z": NUMBER})


def quaternion() -> dict:
    return _object("foxglove.Quaternion", {"x": NUMBER, "y": NUMBER, "z": NUMBER, "w": NUMBER})


def pose() -> dict:
    return _object("foxglove.Pose", {"position": vector3(), "orientation": quaternion()})


def color() -> dict:
    return _object("foxglove.Color", {"r": NUMBER, "g": NUMBER, "b": NUMBER, "a": NUMBER})


def _enum(title: str, values: Sequence[str]) -> dict:
    return {"title": title, "oneOf": [{"title": v, "const": i} for i, v in enumerate(values)]}


def frame_transform() -> dict:
    return _object(
        "foxglove.FrameTransform",
        {
            "timestamp": time(),
            "parent_frame_id": STRING,
            "child_frame_id": STRING,
            "translation": vector3(),
            "rotation": quaternion(),
        },
    )


def frame_transforms() -> dict:
    return _object("foxglove.FrameTransforms", {"transforms": _array(frame_transform())})


def _primitives() -> dict[str, dict]:
    """The primitive arrays of a scene entity, by field name."""
    return {
        "arrows": _object(
            "foxglove.ArrowPrimitive",
            {
                "pose": pose(),
                "shaft_length": NUMBER,
                "shaft_diameter": NUMBER,
                "head_length": NUMBER,
                "head_diameter": NUMBER,
                "color": color(),
            },
        ),
        "cubes": _object("foxglove.CubePrimitive", {"pose": pose(), "size": vector3(), "color": color()}),
        "spheres": _object("foxglove.SpherePrimitive", {"pose": pose(), "size": vector3(), "color": color()}),
        "cylinders": _object(
            "foxglove.CylinderPrimitive",
            {
                "pose": pose(),
                "size": vector3(),
                "bottom_scale": NUMBER,
                "top_scale": NUMBER,
                "color": color(),
            },
        ),
        "lines": _object(
            "foxglove.LinePrimitive",
            {
                "type": _enum("foxglove.LineType", ("LINE_STRIP", "LINE_LOOP", "LINE_LIST")),
                "pose": pose(),
                "thickness": NUMBER,
                "scale_invariant": BOOLEAN,
                "points": _array(point3()),
                "color": color(),
                "colors": _array(color()),
                "indices": _array({"type": "integer", "minimum": 0}),
            },
        ),
        "triangles": _object(
            "foxglove.TriangleListPrimitive",
            {
                "pose": pose(),
                "points": _array(point3()),
                "color": color(),
                "colors": _array(color()),
                "indices": _array({"type": "integer", "minimum": 0}),
            },
        ),
        "texts": _object(
            "foxglove.TextPrimitive",
            {
                "pose": pose(),
                "billboard": BOOLEAN,
                "font_size": NUMBER,
                "scale_invariant": BOOLEAN,
                "color": color(),
                "text": STRING,
            },
        ),
        "models": _object(
            "foxglove.ModelPrimitive",
            {
                "pose": pose(),
                "scale": vector3(),
                "color": color(),
                "override_color": BOOLEAN,
                "url": STRING,
                "media_type": STRING,
                "data": {"type": "string", "contentEncoding": "base64"},
            },
        ),
    }


PRIMITIVE_FIELDS = tuple(_primitives())
"""The primitive array fields of a foxglove.SceneEntity, in Foxglove's order."""


def scene_entity() -> dict:
    return _object(
        "foxglove.SceneEntity",
        {
            "timestamp": time(),
            "frame_id": STRING,
            "id": STRING,
            "lifetime": duration(),
            "frame_locked": BOOLEAN,
            "metadata": _array(_object("foxglove.KeyValuePair", {"key": STRING, "value": STRING})),
            **{name: _array(item) for name, item in _primitives().items()},
        },
    )


def scene_entity_deletion() -> dict:
    return _object(
        "foxglove.SceneEntityDeletion",
        {
            "timestamp": time(),
            "type": _enum("foxglove.SceneEntityDeletionType", ("MATCHING_ID", "ALL")),
            "id": STRING,
        },
    )


def scene_update() -> dict:
    return _object(
        "foxglove.SceneUpdate",
        {"deletions": _array(scene_entity_deletion()), "entities": _array(scene_entity())},
    )


SCHEMAS = {
    "foxglove.FrameTransforms": frame_transforms,
    "foxglove.SceneUpdate": scene_update,
}
"""Schema builders by Foxglove schema name."""
