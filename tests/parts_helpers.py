"""Meshes with known answers and small file writers for the tests of gripwatch.parts."""

from __future__ import annotations

import math
from pathlib import Path

import shapely
import trimesh

from gripwatch.config import PartSettings

__all__ = [
    "settings",
    "write_mesh",
    "box",
    "l_bracket_extruded",
    "l_bracket_boxes",
    "L_BRACKET",
    "ngon_area",
    "slice_vertex_count",
]


def settings(**changes: object) -> PartSettings:
    """Part settings with simplification off unless asked (analytic answers are exact)."""
    values: dict[str, object] = {"simplify_tolerance": 0.0}
    values.update(changes)
    return PartSettings(**values)  # type: ignore[arg-type]


def write_mesh(mesh: trimesh.Trimesh, path: Path, **export: object) -> Path:
    """Write ``mesh`` with trimesh's exporter for the extension of ``path``."""
    data = mesh.export(file_type=path.suffix[1:].lower(), **export)
    path.write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))
    return path


def box(extents: tuple[float, float, float], center: tuple[float, float, float]) -> trimesh.Trimesh:
    mesh = trimesh.creation.box(extents=extents)
    mesh.apply_translation(center)
    return mesh


# An L-bracket (mm): base plate 40 x 20 x 5 (x 0..40, y 0..20, z 0..5) and a wall
# 5 x 20 x 30 on its left end (x 0..5, z 5..35).
# volume 4000 + 3000 = 7000; com x = (4000 * 20 + 3000 * 2.5) / 7000 = 12.5,
# com y = 10, com z = (4000 * 2.5 + 3000 * 20) / 7000 = 10: the z-slice cuts the wall
# only (a 5 x 20 rectangle) and the com lies outside it.
L_BRACKET = {
    "volume": 7000.0,
    "com": (12.5, 10.0, 10.0),
    "z_slice": shapely.box(0.0, 0.0, 5.0, 20.0),
}


def l_bracket_extruded() -> trimesh.Trimesh:
    """The L-bracket as one body: its XZ profile extruded along +y."""
    profile = shapely.Polygon([(0, 0), (40, 0), (40, 5), (5, 5), (5, 35), (0, 35)])
    mesh = trimesh.creation.extrude_polygon(profile, height=20.0)
    # profile (x, y) -> part (x, z); extrusion axis -> part -y, then shift into y 0..20
    rotate = trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0])
    mesh.apply_transform(rotate)
    mesh.apply_translation([0.0, 20.0, 0.0])
    return mesh


def l_bracket_boxes() -> trimesh.Trimesh:
    """The L-bracket as two bodies that touch along a face (concatenated)."""
    base = box((40.0, 20.0, 5.0), (20.0, 10.0, 2.5))
    wall = box((5.0, 20.0, 30.0), (2.5, 10.0, 20.0))
    return trimesh.util.concatenate([base, wall])


def ngon_area(radius: float, sections: int) -> float:
    """Area of the regular ``sections``-gon inscribed in a circle of ``radius``."""
    return 0.5 * sections * radius * radius * math.sin(2.0 * math.pi / sections)


def slice_vertex_count(polygons: tuple[shapely.Polygon, ...]) -> tuple[int, int, int]:
    """(polygons, holes, ring vertices without closing points), as in SOURCES.md."""
    holes = sum(len(p.interiors) for p in polygons)
    vertices = sum(
        len(p.exterior.coords) - 1 + sum(len(r.coords) - 1 for r in p.interiors) for p in polygons
    )
    return len(polygons), holes, vertices
