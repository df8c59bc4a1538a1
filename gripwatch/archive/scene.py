"""A plan drawn as Foxglove's published ``foxglove.SceneUpdate`` (protobuf), for /gripwatch/scene.

One entity per part (its ``id`` is the part's name, so each revision replaces the last in
Foxglove's 3D panel), in the frame ``plane``: the slice plane, x and y as in the plan
result, z = 0, lengths in the part's own units. The entity holds the slice rings (outer
rings blue, holes orange), the ranked grips as jaw-contact segments (rank 1 green, the
rest yellow), the projected center of mass as a small sphere and a one-line label.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.Point3_pb2 import Point3
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3

__all__ = ["SCENE_FRAME_ID", "scene_update"]

SCENE_FRAME_ID = "plane"

_OUTER = Color(r=0.30, g=0.55, b=0.95, a=1.0)
_HOLE = Color(r=0.95, g=0.55, b=0.20, a=1.0)
_BEST = Color(r=0.15, g=0.85, b=0.35, a=1.0)
_OTHER = Color(r=0.95, g=0.85, b=0.20, a=0.8)
_COM = Color(r=0.90, g=0.20, b=0.20, a=1.0)
_TEXT = Color(r=1.0, g=1.0, b=1.0, a=1.0)


def _pt(xy: Sequence[float]) -> Point3:
    return Point3(x=float(xy[0]), y=float(xy[1]), z=0.0)


def _line(kind: Any, points: list[Point3], color: Color, thickness_px: float) -> LinePrimitive:
    line = LinePrimitive(type=kind, thickness=thickness_px, scale_invariant=True, color=color)
    line.pose.orientation.w = 1.0
    line.points.extend(points)
    return line


def _diagonal(rings: list[dict[str, Any]]) -> float:
    pts = [p for ring in rings for p in ring.get("points", [])]
    if not pts:
        return 1.0
    xs = [p[0] for p in pts]
    ys = [p[1] for p in pts]
    return math.hypot(max(xs) - min(xs), max(ys) - min(ys)) or 1.0


def scene_update(
    result: Mapping[str, Any],
    *,
    name: str,
    revision: int,
    saved_at_ns: int,
    content_hash: str,
) -> SceneUpdate:
    """Draw one plan result (docs/result-format.md) as a SceneUpdate with one entity.

    Parameters
    ----------
    result : the plan result; only ``slice`` and ``grips`` are drawn.
    name : the part's name, used as the entity id.
    revision, saved_at_ns, content_hash : shown in the entity's metadata; the entity's
        timestamp is ``saved_at_ns``.

    Returns
    -------
    SceneUpdate with one entity; a slice without rings gives an entity without outline.
    """
    rings = list(result.get("slice", {}).get("rings", []))
    grips = list(result.get("grips", []))
    update = SceneUpdate()
    entity = update.entities.add()
    entity.id = name
    entity.frame_id = SCENE_FRAME_ID
    entity.timestamp.FromNanoseconds(int(saved_at_ns))
    for key, value in (
        ("revision", str(revision)),
        ("content_hash", content_hash),
        ("grips", str(len(grips))),
        ("grippable", str(bool(grips)).lower()),
    ):
        kv = entity.metadata.add()
        kv.key, kv.value = key, value
    for ring in rings:
        color = _HOLE if ring.get("kind") == "hole" else _OUTER
        points = [_pt(p) for p in ring.get("points", [])]
        entity.lines.append(_line(LinePrimitive.LINE_LOOP, points, color, 2.0))
    best = [g for g in grips if g.get("rank") == 1]
    rest = [g for g in grips if g.get("rank") != 1]
    for chosen, color, px in ((rest, _OTHER, 2.0), (best, _BEST, 4.0)):
        if chosen:
            points = [pt for g in chosen for pt in (_pt(g["p"]), _pt(g["q"]))]
            entity.lines.append(_line(LinePrimitive.LINE_LIST, points, color, px))
    com = result.get("slice", {}).get("com")
    if com is not None:
        sphere = entity.spheres.add()
        sphere.pose.position.x, sphere.pose.position.y = float(com[0]), float(com[1])
        sphere.pose.orientation.w = 1.0
        size = 0.02 * _diagonal(rings)
        sphere.size.CopyFrom(Vector3(x=size, y=size, z=size))
        sphere.color.CopyFrom(_COM)
        text = entity.texts.add()
        text.pose.position.x, text.pose.position.y = float(com[0]), float(com[1])
        text.pose.orientation.w = 1.0
        text.billboard, text.scale_invariant, text.font_size = True, True, 14.0
        text.color.CopyFrom(_TEXT)
        text.text = f"{name} r{revision}: {len(grips)} grip{'s' if len(grips) != 1 else ''}"
    return update
