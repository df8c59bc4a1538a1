"""Slices of tessellated parts: the default simplification, its bound, thin holes, and
corners as single-precision exports round them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
import trimesh
from parts_helpers import settings, slice_vertex_count, write_mesh
from shapely.geometry.polygon import orient

import planner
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
    # the 128 section points are the 64 facets' corners and a seam point on each facet;
    # two of the seams lie 6e-18 rad off their facet's line, which is no corner either
    assert simple.warnings == (
        "slice simplified with tolerance 0.005 (64 -> 32 vertices); contacts lie on the "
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


def _turns_deg(ring: np.ndarray) -> np.ndarray:
    """Each vertex's turn, degrees, counter-clockwise positive (ring closed, CCW)."""
    pts = ring[:-1]
    d_in = pts - np.roll(pts, 1, axis=0)
    d_out = np.roll(pts, -1, axis=0) - pts
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    dot = (d_in * d_out).sum(axis=1)
    return np.degrees(np.arctan2(cross, dot))


def test_a_45_degree_chamfer_in_an_stl_is_a_corner_at_corner_angle_45(
    shared_parts: Path,
) -> None:
    """angle_block's chamfers turn by 45 degrees as designed, but its single-precision
    coordinates round the turns of two of them down by 5e-6 degrees: they must still be
    corners at corner_angle_deg = 45 (docs/grip-model.md), or contacts sit on them."""
    part = slice_part(shared_parts / "angle_block.STL", load_config().part)
    rings = [np.asarray(orient(p, 1.0).exterior.coords) for p in part.polygons]
    pts = np.concatenate([r[:-1] for r in rings])
    turns = np.concatenate([_turns_deg(r) for r in rings])
    near_45 = np.abs(turns - 45.0) < 1e-3
    assert near_45.sum() >= 2 and (turns[near_45] < 45.0).any()  # rounded below 45
    for angle in (44.0, 45.0):
        params = planner.PlanParams(mu=0.5, epsilon=0.02, corner_angle_deg=angle)
        res = planner.plan(part.polygons, params=params, com=tuple(part.com2))
        corners = {tuple(c) for c in np.round(res.model.corners, 9).tolist()}
        for x, y in pts[near_45]:
            assert (round(x, 9), round(y, 9)) in corners, (angle, x, y)


def test_seam_points_within_rounding_of_their_line_are_no_simplification(
    tmp_path: Path,
) -> None:
    # 64 facets of a 10 mm cylinder bulge 12 um from their chords: more than the 5 um
    # tolerance, so simplifying keeps every corner and changes nothing
    cylinder = trimesh.creation.cylinder(radius=10.0, height=40.0, sections=64)
    part = slice_part(write_mesh(cylinder, tmp_path / "cyl64.stl"), load_config().part)
    assert slice_vertex_count(part.polygons) == (1, 0, 64)
    assert part.warnings == ()


@pytest.mark.parametrize("ext", ["obj", "ply"])
def test_a_concave_polygon_face_split_into_a_fan_is_not_said_a_hole(
    tmp_path: Path, ext: str
) -> None:
    # an upright L plate (x-z profile, 10 thick in y) whose two L faces are 6-gons: the
    # fan from the back face's first corner folds outside the L, cancelled by its own
    # triangles wound the other way; the volume integrals are exact all the same
    profile = [(0, 0), (40, 0), (40, 10), (10, 10), (10, 40), (0, 40)]
    n = len(profile)
    vertices = [(x, 0.0, z) for x, z in profile] + [(x, 10.0, z) for x, z in profile]
    faces = [list(range(n)), [n + i for i in reversed(range(n))]]
    faces += [[i, n + i, n + (i + 1) % n, (i + 1) % n] for i in range(n)]
    path = tmp_path / f"lplate.{ext}"
    if ext == "obj":
        path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in vertices)
                        + "".join("f " + " ".join(str(i + 1) for i in f) + "\n" for f in faces))
    else:
        path.write_text(
            "ply\nformat ascii 1.0\n"
            f"element vertex {len(vertices)}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {len(faces)}\n"
            "property list uchar int vertex_indices\nend_header\n"
            + "".join(f"{x} {y} {z}\n" for x, y, z in vertices)
            + "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces))
    part = slice_part(path, settings(density=1.0))
    # bar 40 x 10 x 10 at z 0..10 and tower 10 x 10 x 30 above its left end: 7000 mm^3
    assert part.com_source == "mass_properties" and part.mass_kg == pytest.approx(7000.0)
    assert part.com3 == pytest.approx((95000 / 7000, 5.0, 95000 / 7000), abs=1e-12)
    assert sum(p.area for p in part.polygons) == pytest.approx(100.0, rel=1e-12)
    (note,) = part.warnings
    assert "that bound no material (the same on both sides): faces folded back" in note
    assert "holes" not in note


def test_rounding_where_the_plane_meets_vertices_drops_nothing_worth_a_warning(
    tmp_path: Path,
) -> None:
    # a dodecahedron of pentagons, which trimesh splits into fans: the com plane z = 0
    # passes through four vertices, and segments of 1e-16 that bound no material were
    # reported as faces folded back over each other
    g = (1 + 5**0.5) / 2
    corners = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    corners += [(0, s / g, t * g) for s in (-1, 1) for t in (-1, 1)]
    corners += [(s / g, t * g, 0) for s in (-1, 1) for t in (-1, 1)]
    corners += [(s * g, 0, t / g) for s in (-1, 1) for t in (-1, 1)]
    faces = ["0 12 1 17 16", "13 2 16 17 3", "9 1 12 14 5", "0 8 4 14 12", "4 8 10 6 18",
             "8 0 16 2 10", "14 4 18 19 5", "10 2 13 15 6", "6 15 7 19 18", "1 9 11 3 17",
             "9 5 19 7 11", "3 11 7 15 13"]
    path = tmp_path / "dodeca.off"
    path.write_text("OFF\n20 12 0\n" + "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in
                                             (map(float, c) for c in corners))
                    + "".join(f"5 {f}\n" for f in faces))
    part = slice_part(path, settings())
    assert part.com_source == "mass_properties" and part.warnings == ()
