"""Slices and coms of meshes with known answers, read back from real files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import trimesh
from parts_helpers import (
    L_BRACKET,
    box,
    l_bracket_boxes,
    l_bracket_extruded,
    ngon_area,
    settings,
    write_mesh,
)

import planner
from gripwatch.parts import slice_part


def _same_region(polygons: tuple[shapely.Polygon, ...], expected: shapely.Geometry) -> float:
    """Area of the symmetric difference between the slice and the expected region."""
    return float(shapely.symmetric_difference(shapely.MultiPolygon(list(polygons)), expected).area)


def _to_part(part_from_plane: np.ndarray, xy: np.ndarray) -> np.ndarray:
    homogeneous = np.column_stack([xy, np.zeros(len(xy)), np.ones(len(xy))])
    return (homogeneous @ part_from_plane.T)[:, :3]


def test_box_slice_com_frame_and_mass(tmp_path: Path) -> None:
    path = write_mesh(box((40.0, 20.0, 10.0), (3.0, -4.0, 7.0)), tmp_path / "block.stl")
    part = slice_part(path, settings(density=2.7e-6))  # aluminium, kg/mm^3
    assert part.com_source == "mass_properties"
    assert part.com3 == pytest.approx((3.0, -4.0, 7.0), abs=1e-12)
    assert part.com2 == pytest.approx((3.0, -4.0), abs=1e-12)
    assert part.mass_kg == pytest.approx(2.7e-6 * 8000.0, rel=1e-12)
    assert part.format == "stl" and part.units == "mm" and part.up_axis == "z"
    assert part.name == "block" and Path(part.path).is_absolute()
    assert part.warnings == ()
    assert _same_region(part.polygons, shapely.box(-17.0, -14.0, 23.0, 6.0)) < 1e-9
    # plane (x, y, 0) -> part: z is the com's height and x, y are unchanged
    ring = np.asarray(part.polygons[0].exterior.coords)
    back = _to_part(part.part_from_plane, ring)
    assert np.allclose(back[:, :2], ring) and np.allclose(back[:, 2], 7.0)
    assert part.vertices.dtype == np.float64 and part.vertices.shape == (8, 3)
    assert part.faces.dtype == np.int64 and part.faces.shape == (12, 3)


@pytest.mark.parametrize(
    ("up_axis", "expected"),
    [
        # box x in [-17, 23], y in [-14, 6], z in [2, 12]
        ("z", shapely.box(-17.0, -14.0, 23.0, 6.0)),  # plane (x, y) = part (x, y)
        ("y", shapely.box(-17.0, -12.0, 23.0, -2.0)),  # plane (x, y) = part (x, -z)
        ("x", shapely.box(-14.0, 2.0, 6.0, 12.0)),  # plane (x, y) = part (y, z)
    ],
)
def test_plane_frame_per_up_axis(tmp_path: Path, up_axis: str, expected: shapely.Polygon) -> None:
    path = write_mesh(box((40.0, 20.0, 10.0), (3.0, -4.0, 7.0)), tmp_path / "block.stl")
    part = slice_part(path, settings(up_axis=up_axis))
    assert _same_region(part.polygons, expected) < 1e-9
    rotation = part.part_from_plane[:3, :3]
    assert np.allclose(rotation.T @ rotation, np.eye(3)) and np.linalg.det(rotation) > 0
    normal = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}[up_axis]
    assert np.allclose(rotation[:, 2], normal)
    # the com maps back onto itself and the plane passes through it
    com_back = _to_part(part.part_from_plane, np.array([part.com2]))[0]
    assert np.allclose(com_back, part.com3)


@pytest.mark.parametrize("sections", [7, 32, 128])
def test_cylinder_slice_is_its_inscribed_polygon(tmp_path: Path, sections: int) -> None:
    mesh = trimesh.creation.cylinder(radius=12.5, height=30.0, sections=sections)
    mesh.apply_translation([100.0, 50.0, 15.0])
    path = write_mesh(mesh, tmp_path / "pin.off", digits=17)
    part = slice_part(path, settings())
    assert part.com3 == pytest.approx((100.0, 50.0, 15.0), abs=1e-9)
    assert len(part.polygons) == 1 and not part.polygons[0].interiors
    assert part.polygons[0].area == pytest.approx(ngon_area(12.5, sections), rel=1e-12)
    assert part.mass_kg is None  # density 0: unknown mass, no warning


def test_tube_has_one_hole(tmp_path: Path) -> None:
    mesh = trimesh.creation.annulus(r_min=4.0, r_max=10.0, height=8.0, sections=48)
    path = write_mesh(mesh, tmp_path / "tube.off", digits=17)
    part = slice_part(path, settings())
    assert part.com3 == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    (ring,) = part.polygons
    assert len(ring.interiors) == 1
    assert ring.area == pytest.approx(ngon_area(10.0, 48) - ngon_area(4.0, 48), rel=1e-12)


def _profile() -> shapely.Polygon:
    """A seeded star with two holes: concave, several rings."""
    rng = np.random.default_rng(7)
    angles = np.sort(rng.uniform(0, 2 * math.pi, 23))
    radii = np.where(np.arange(23) % 2 == 0, 30.0, 18.0) + rng.uniform(-2, 2, 23)
    shell = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    holes = [shapely.Point(-6, 0).buffer(4, 3).exterior, shapely.box(4, -3, 9, 5).exterior]
    return shapely.Polygon(shell, [h.coords for h in holes])


def test_extruded_polygon_slice_equals_the_profile(tmp_path: Path) -> None:
    profile = _profile()
    assert profile.is_valid
    mesh = trimesh.creation.extrude_polygon(profile, height=6.0)
    path = write_mesh(mesh, tmp_path / "star.off", digits=17)
    part = slice_part(path, settings(density=1e-6))
    cx, cy = profile.centroid.x, profile.centroid.y
    assert part.com3 == pytest.approx((cx, cy, 3.0), abs=1e-9)
    assert part.com2 == pytest.approx((cx, cy), abs=1e-9)
    assert _same_region(part.polygons, profile) < 1e-9 * profile.area
    assert part.mass_kg == pytest.approx(1e-6 * profile.area * 6.0, rel=1e-9)


@pytest.mark.parametrize("build", [l_bracket_extruded, l_bracket_boxes])
def test_l_bracket_com_outside_its_slice(tmp_path: Path, build: object) -> None:
    mesh = build()  # type: ignore[operator]
    path = write_mesh(mesh, tmp_path / "bracket.stl")
    part = slice_part(path, settings(density=1e-6))
    assert part.com_source == "mass_properties"
    assert part.com3 == pytest.approx(L_BRACKET["com"], abs=1e-9)
    assert part.mass_kg == pytest.approx(1e-6 * L_BRACKET["volume"], rel=1e-12)
    assert _same_region(part.polygons, L_BRACKET["z_slice"]) < 1e-9
    assert not shapely.MultiPolygon(list(part.polygons)).contains(shapely.Point(part.com2))


def test_slice_is_invariant_under_a_rigid_motion_in_the_plane(tmp_path: Path) -> None:
    profile = _profile()
    mesh = trimesh.creation.extrude_polygon(profile, height=6.0)
    rng = np.random.default_rng(3)
    for k in range(3):
        angle, shift = rng.uniform(0, 2 * math.pi), rng.uniform(-500, 500, 3)
        moved = mesh.copy()
        moved.apply_transform(trimesh.transformations.rotation_matrix(angle, [0, 0, 1]))
        moved.apply_translation(shift)
        part = slice_part(write_mesh(moved, tmp_path / f"m{k}.off", digits=17), settings())
        expected = shapely.affinity.rotate(profile, angle, origin=(0, 0), use_radians=True)
        expected = shapely.affinity.translate(expected, shift[0], shift[1])
        assert _same_region(part.polygons, expected) < 1e-8 * profile.area
        assert part.com3[2] == pytest.approx(shift[2] + 3.0, abs=1e-9)


def _grips(result: planner.PlanResult) -> list[tuple[object, ...]]:
    """Grips as unordered contact pairs (ring start and orientation may differ)."""
    out = []
    for g in result.grips:
        p, q = sorted(tuple(round(float(v), 9) for v in point) for point in (g.p, g.q))
        out.append((p, q, round(g.width, 9), round(g.mu_required, 9), round(g.delta, 9)))
    return sorted(out)


def test_grips_on_the_slice_equal_grips_on_the_analytic_polygon(tmp_path: Path) -> None:
    path = write_mesh(l_bracket_extruded(), tmp_path / "bracket.stl")
    part = slice_part(path, settings())
    params = planner.PlanParams(mu=0.3, epsilon=0.5, max_opening=100.0)
    from_mesh = planner.plan(
        shapely.MultiPolygon(list(part.polygons)), params=params, com=part.com2
    )
    analytic = planner.plan(L_BRACKET["z_slice"], params=params, com=(12.5, 10.0))
    assert _grips(from_mesh) and _grips(from_mesh) == _grips(analytic)
