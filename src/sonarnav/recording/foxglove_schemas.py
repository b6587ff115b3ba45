"""JSON schemas of the messages an MCAP recording holds, and builders of their parts.

Most topics use Foxglove's well-known schemas (``foxglove.Grid``, ``foxglove.FrameTransform``,
``foxglove.PoseInFrame``, ``foxglove.PosesInFrame``, ``foxglove.LaserScan``,
``foxglove.SceneUpdate``, ``foxglove.Log``), JSON-encoded so that no Protobuf dependency
is needed; Foxglove recognises them by schema name. The schema text written for each is
the part of the published JSON schema (github.com/foxglove/schemas) that the recorder
fills in. Two schemas are sonarnav's own: ``sonarnav.Command`` (the decision and the
commanded velocity) and ``sonarnav.PolarHistogram`` (the histograms of a VFH-family
decision), both flat enough for Foxglove's Plot and Raw Messages panels.

JSON conventions of these schemas: times are ``{"sec", "nsec"}``, byte arrays (grid cells)
are base64 strings, angles in radians, lengths in metres.
"""

from __future__ import annotations

from typing import Any

from sonarnav import detmath

NUMBER: dict[str, Any] = {"type": "number"}
INTEGER: dict[str, Any] = {"type": "integer"}
STRING: dict[str, Any] = {"type": "string"}
BOOLEAN: dict[str, Any] = {"type": "boolean"}

# foxglove.NumericType and foxglove.LineType (enum values of the published schemas)
UINT8, INT8 = 1, 2
LINE_STRIP, LINE_LOOP = 0, 1
# foxglove.Log levels
LOG_INFO, LOG_WARNING = 2, 3


# the SceneEntity primitive lists the recorder leaves empty (written, so that a reader
# expecting every list finds one)
UNUSED_PRIMITIVES = ("cubes", "spheres", "cylinders", "triangles", "texts", "models")


def _object(title: str, **properties: dict[str, Any]) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": properties}


def _array(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


TIME = {"title": "time", "type": "object", "properties": {
    "sec": {"type": "integer", "minimum": 0},
    "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}}
DURATION = {**TIME, "title": "duration"}
VECTOR2 = _object("foxglove.Vector2", x=NUMBER, y=NUMBER)
VECTOR3 = _object("foxglove.Vector3", x=NUMBER, y=NUMBER, z=NUMBER)
POINT3 = _object("foxglove.Point3", x=NUMBER, y=NUMBER, z=NUMBER)
QUATERNION = _object("foxglove.Quaternion", x=NUMBER, y=NUMBER, z=NUMBER, w=NUMBER)
POSE = _object("foxglove.Pose", position=VECTOR3, orientation=QUATERNION)
COLOR = _object("foxglove.Color", r=NUMBER, g=NUMBER, b=NUMBER, a=NUMBER)
ARROW = _object("foxglove.ArrowPrimitive", pose=POSE, shaft_length=NUMBER,
                shaft_diameter=NUMBER, head_length=NUMBER, head_diameter=NUMBER, color=COLOR)
LINE = _object("foxglove.LinePrimitive", type=INTEGER, pose=POSE, thickness=NUMBER,
               scale_invariant=BOOLEAN, points=_array(POINT3), color=COLOR,
               colors=_array(COLOR), indices=_array(INTEGER))
ENTITY = _object("foxglove.SceneEntity", timestamp=TIME, frame_id=STRING, id=STRING,
                 lifetime=DURATION, frame_locked=BOOLEAN,
                 metadata=_array(_object("foxglove.KeyValuePair", key=STRING, value=STRING)),
                 arrows=_array(ARROW), lines=_array(LINE),
                 **{kind: _array({"type": "object"}) for kind in UNUSED_PRIMITIVES})

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.FrameTransform": _object(
        "foxglove.FrameTransform", timestamp=TIME, parent_frame_id=STRING,
        child_frame_id=STRING, translation=VECTOR3, rotation=QUATERNION),
    "foxglove.PoseInFrame": _object("foxglove.PoseInFrame", timestamp=TIME, frame_id=STRING,
                                    pose=POSE),
    "foxglove.PosesInFrame": _object("foxglove.PosesInFrame", timestamp=TIME,
                                     frame_id=STRING, poses=_array(POSE)),
    "foxglove.Grid": _object(
        "foxglove.Grid", timestamp=TIME, frame_id=STRING, pose=POSE, column_count=INTEGER,
        cell_size=VECTOR2, row_stride=INTEGER, cell_stride=INTEGER,
        fields=_array(_object("foxglove.PackedElementField", name=STRING, offset=INTEGER,
                              type=INTEGER)),
        data={"type": "string", "contentEncoding": "base64"}),
    "foxglove.LaserScan": _object(
        "foxglove.LaserScan", timestamp=TIME, frame_id=STRING, pose=POSE,
        start_angle=NUMBER, end_angle=NUMBER, ranges=_array(NUMBER),
        intensities=_array(NUMBER)),
    "foxglove.SceneUpdate": _object(
        "foxglove.SceneUpdate",
        deletions=_array(_object("foxglove.SceneEntityDeletion", timestamp=TIME,
                                 type=INTEGER, id=STRING)),
        entities=_array(ENTITY)),
    "foxglove.Log": _object("foxglove.Log", timestamp=TIME, level=INTEGER, message=STRING,
                            name=STRING, file=STRING, line=INTEGER),
    "sonarnav.Command": _object(
        "sonarnav.Command", timestamp=TIME, heading=NUMBER, speed=NUMBER,
        velocity=VECTOR2, direction={"type": ["number", "null"]}, trapped=BOOLEAN,
        searched=BOOLEAN, recovery=BOOLEAN, compute_s=NUMBER),
    "sonarnav.PolarHistogram": _object(
        "sonarnav.PolarHistogram", timestamp=TIME, sector_angle=_array(NUMBER),
        primary=_array(NUMBER), binary=_array(BOOLEAN), masked=_array(BOOLEAN),
        thresholds=_array(NUMBER), target_sector=NUMBER,
        chosen_sector={"type": ["number", "null"]}),
}


def stamp(t_s: float) -> dict[str, int]:
    """A ``time`` of simulated seconds ``t_s`` (s ≥ 0), whole nanoseconds."""
    ns = nanoseconds(t_s)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def nanoseconds(t_s: float) -> int:
    """Simulated time ``t_s`` (s) as whole nanoseconds, the MCAP log time."""
    return round(t_s * 1e9)


def vector3(x: float, y: float, z: float = 0.0) -> dict[str, float]:
    return {"x": float(x), "y": float(y), "z": float(z)}


def yaw_quaternion(yaw: float) -> dict[str, float]:
    """The rotation by ``yaw`` (rad) about +z."""
    return {"x": 0.0, "y": 0.0, "z": detmath.sin(yaw / 2), "w": detmath.cos(yaw / 2)}


def pose(x: float, y: float, yaw: float, z: float = 0.0) -> dict[str, Any]:
    """A ``foxglove.Pose`` at ``(x, y, z)`` (m) turned by ``yaw`` (rad) about +z."""
    return {"position": vector3(x, y, z), "orientation": yaw_quaternion(yaw)}


def color(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


def frame_transform(t_s: float, parent: str, child: str, x: float, y: float, z: float,
                    yaw: float) -> dict[str, Any]:
    """``foxglove.FrameTransform``: ``child`` at ``(x, y, z)`` (m) turned by ``yaw`` (rad)
    in ``parent``."""
    return {"timestamp": stamp(t_s), "parent_frame_id": parent, "child_frame_id": child,
            "translation": vector3(x, y, z), "rotation": yaw_quaternion(yaw)}


def line(points, rgba: dict[str, float], *, kind: int = LINE_STRIP, thickness: float = 0.03,
         colors: list[dict[str, float]] | None = None) -> dict[str, Any]:
    """A ``foxglove.LinePrimitive`` through ``points`` (iterable of (x, y), m, z = 0),
    ``thickness`` in metres."""
    return {"type": kind, "pose": pose(0.0, 0.0, 0.0), "thickness": thickness,
            "scale_invariant": False, "points": [vector3(x, y) for x, y in points],
            "color": rgba, "colors": colors or [], "indices": []}


def arrow(x: float, y: float, heading: float, length_m: float,
          rgba: dict[str, float]) -> dict[str, Any]:
    """A ``foxglove.ArrowPrimitive`` of total ``length_m`` (m) from ``(x, y)`` towards
    ``heading`` (rad)."""
    head = min(0.25, 0.4 * length_m)
    return {"pose": pose(x, y, heading), "shaft_length": max(length_m - head, 0.0),
            "shaft_diameter": 0.04, "head_length": head, "head_diameter": 0.12,
            "color": rgba}


def entity(t_s: float, frame_id: str, entity_id: str, *, arrows=(), lines=(),
           frame_locked: bool = False) -> dict[str, Any]:
    """A ``foxglove.SceneEntity`` that stays until the next one with the same id."""
    return {"timestamp": stamp(t_s), "frame_id": frame_id, "id": entity_id,
            "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": frame_locked,
            "metadata": [], "arrows": list(arrows), "lines": list(lines),
            **{kind: [] for kind in UNUSED_PRIMITIVES}}
