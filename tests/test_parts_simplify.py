"""Simplification of the slice: the default tolerance, its bound, thin holes."""

from __future__ import annotations

from pathlib import Path

import pytest
import shapely
import trimesh
from parts_helpers import settings, slice_vertex_count, write_mesh

from gripwatch.config import load_config
from gripwatch.parts import slice_part


def test_default_tolerance_on_a_tessellated_cylinder(shared_parts: Path) -> None:
    defaults = load_config().part
    assert defaults.simplify_tolerance == 0.005
    exact = slice_part(shared_parts / "cylinder.stl", settings())
    simple = slice_part(shared_parts / "cylinder.stl", defaults)
    assert slice_vertex_count(exact.polygons) == (1, 0, 128)
    assert slice_vertex_count(simple.polygons) == (1, 0, 32)
    assert simple.simplify_tolerance == 0.005 and exact.simplify_tolerance == 0.0
    assert simple.warnings == (
        "slice simplified with tolerance 0.005 (66 -> 32 vertices); contacts lie on the "
        "simplified outline",
    )
    distance = shapely.hausdorff_distance(exact.polygons[0].exterior, simple.polygons[0].exterior)
    assert 0 < distance <= 0.005


def test_holes_thinner_than_the_tolerance_are_removed(tmp_path: Path) -> None:
    plate = shapely.box(0, 0, 40, 20)
    slit = shapely.box(5, 5, 15, 5.003)  # 3 um wide: a gap between bodies, not a feature
    bore = shapely.Point(30, 10).buffer(3, 16)
    profile = shapely.Polygon(plate.exterior, [slit.exterior.coords, bore.exterior.coords])
    mesh = trimesh.creation.extrude_polygon(profile, height=5.0)
    path = write_mesh(mesh, tmp_path / "plate.off", digits=17)
    exact = slice_part(path, settings())
    assert slice_vertex_count(exact.polygons)[1] == 2
    simple = slice_part(path, settings(simplify_tolerance=0.005))
    (polygon,) = simple.polygons
    assert len(polygon.interiors) == 1
    assert shapely.Polygon(polygon.interiors[0]).area == pytest.approx(bore.area, rel=1e-3)
    assert "1 hole or island thinner than that removed" in simple.warnings[0]
