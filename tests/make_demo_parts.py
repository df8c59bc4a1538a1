"""The demo's bundled parts: 2D outlines extruded into small binary STL files.

Run ``python tests/make_demo_parts.py`` from the repository root to rewrite
``gripwatch/demo_parts/*.stl``; ``tests/test_demo.py`` checks the files against these
outlines.
"""

from __future__ import annotations

import math
from pathlib import Path

import shapely
import trimesh
from shapely.geometry import Point, Polygon, box

THICKNESS_MM = 10.0
OUT = Path(__file__).resolve().parents[1] / "gripwatch" / "demo_parts"


def _circle(cx: float, cy: float, r: float, n: int) -> Polygon:
    return Polygon([(cx + r * math.cos(2 * math.pi * i / n), cy + r * math.sin(2 * math.pi * i / n))
                    for i in range(n)])


def outlines() -> dict[str, Polygon]:
    """Each revision's outline in mm (plane x, y), by file name."""
    foot = Polygon([(0, 0), (60, 0), (60, 12), (12, 12), (12, 50), (0, 50)])
    pocket = foot.difference(box(30, 6, 42, 12))  # r2: a pocket cut into the foot
    rounded_end = box(54, 0, 60, 12)  # r3: the foot's end flat becomes a half round
    arc = Point(54, 6).buffer(6, quad_segs=6).intersection(box(54, 0, 61, 12))
    no_flat = pocket.difference(rounded_end).union(arc)
    hole = no_flat.difference(_circle(6, 38, 3, 16))  # r4: a hole in the upright
    hexagon = Polygon([(15 * math.cos(math.pi / 3 * i), 15 * math.sin(math.pi / 3 * i))
                       for i in range(6)])
    spacer_hole = hexagon.difference(_circle(0, 0, 5, 16))
    return {
        "bracket_r1.stl": foot,
        "bracket_r2.stl": shapely.normalize(pocket),
        "bracket_r3.stl": shapely.normalize(no_flat),
        "bracket_r4.stl": shapely.normalize(hole),
        "spacer_r1.stl": hexagon,
        "spacer_r2.stl": shapely.normalize(spacer_hole),
    }


def mesh_of(outline: Polygon) -> trimesh.Trimesh:
    """The outline extruded from z = 0 to THICKNESS_MM."""
    return trimesh.creation.extrude_polygon(outline, THICKNESS_MM)


def write_all(folder: Path = OUT) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, outline in outlines().items():
        path = folder / name
        path.write_bytes(mesh_of(outline).export(file_type="stl"))
        paths.append(path)
    return paths


if __name__ == "__main__":
    for p in write_all():
        print(p, p.stat().st_size)
