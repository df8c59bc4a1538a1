"""The array functions under slice_part: merging, topology, volume, section, regions."""

from __future__ import annotations

import doctest
import tempfile
from pathlib import Path

import numpy as np
import pytest
import shapely
import trimesh
from hypothesis import given
from hypothesis import settings as hyp_settings
from hypothesis import strategies as st
from parts_helpers import box, l_bracket_extruded, settings, write_mesh

import gripwatch.parts.gaps
import gripwatch.parts.regions
import gripwatch.parts.slicing
from gripwatch.parts import slice_part
from gripwatch.parts.mass import surface_centroid, volume_integrals
from gripwatch.parts.regions import regions_from_segments, winding_numbers
from gripwatch.parts.section import section_segments
from gripwatch.parts.topology import drop_degenerate_faces, edge_topology, merge_vertices

Z = np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize(
    "module", [gripwatch.parts.gaps, gripwatch.parts.regions, gripwatch.parts.slicing]
)
def test_docstring_examples(module: object) -> None:
    failures, tried = doctest.testmod(module, extraglobs={"np": np})  # type: ignore[arg-type]
    assert tried > 0 and failures == 0


def test_merge_joins_copies_and_noise_but_not_features() -> None:
    rng = np.random.default_rng(5)
    corners = rng.uniform(-50, 50, (40, 3))
    faces = rng.integers(0, 40, (60, 3))
    soup = corners[faces.reshape(-1)]  # one vertex per face corner, like STL
    soup[::7] += rng.uniform(-1e-12, 1e-12, soup[::7].shape)  # rounding noise
    soup[0] = [0.0, -0.0, 0.0]
    soup[1] = [-0.0, 0.0, -0.0]  # signed zeros are one point
    unique, new_faces = merge_vertices(soup, np.arange(len(soup)).reshape(-1, 3))
    assert len(unique) == len(np.unique(faces)) + 1  # the 40 corners (used) + the origin
    assert np.allclose(unique[new_faces.reshape(-1)], soup, atol=1e-9)
    apart = np.array([[0.0, 0.0, 0.0], [1e-6, 0.0, 0.0], [0.0, 0.0, 0.0]])
    unique, _ = merge_vertices(apart, np.array([[0, 1, 2]]))
    assert len(unique) == 2
    unique, _ = merge_vertices(apart, np.array([[0, 1, 2]]), cell=1e-5)  # a coarser grid
    assert len(unique) == 1
    with pytest.raises(ValueError, match="finer than"):
        merge_vertices(soup, np.arange(len(soup)).reshape(-1, 3), cell=1e-12)


@pytest.mark.parametrize("noise", [-8.5e-18, 8.5e-18, -1e-12])
def test_merge_joins_noise_at_the_middle_of_a_centred_part(noise: float) -> None:
    # a 100 mm part in metres centred on its origin: 0 is the middle of its bounding box,
    # which an odd number of grid steps put on a cell boundary, splitting 0.0 from -8.5e-18
    points = np.array([[-0.05, -0.005, -0.005], [0.05, 0.005, 0.005], [0, 0, 0], [noise] * 3])
    unique, faces = merge_vertices(points, np.array([[0, 1, 2], [0, 1, 3]]))
    assert len(unique) == 3 and faces[0, 2] == faces[1, 2]


def _closed_and_wound(mesh: trimesh.Trimesh) -> tuple[bool, bool, int]:
    faces = drop_degenerate_faces(np.asarray(mesh.faces, dtype=np.int64))
    topo = edge_topology(faces, len(mesh.vertices))
    return topo.closed, topo.manifold, topo.bodies


def test_topology_agrees_with_trimesh() -> None:
    cube = box((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
    assert _closed_and_wound(cube) == (True, True, 1)
    holed = trimesh.Trimesh(cube.vertices, cube.faces[1:], process=False)
    assert not holed.is_watertight and _closed_and_wound(holed)[:2] == (False, False)
    flipped = cube.faces.copy()
    flipped[0] = flipped[0, ::-1]
    wound = trimesh.Trimesh(cube.vertices, flipped, process=False)
    assert not wound.is_winding_consistent and _closed_and_wound(wound)[:2] == (False, True)
    two = trimesh.util.concatenate([cube, box((1.0, 1.0, 1.0), (5.0, 0.0, 0.0))])
    assert _closed_and_wound(two) == (True, True, 2) and len(two.split()) == 2


def test_volume_and_com_match_trimesh_and_ignore_the_origin() -> None:
    mesh = trimesh.creation.torus(major_radius=10.0, minor_radius=3.0)
    mesh.apply_transform(
        trimesh.transformations.random_rotation_matrix(np.random.default_rng(1).random(3))
    )
    for shift in ([0.0, 0.0, 0.0], [1e4, -2e4, 3e4]):
        moved = mesh.copy()
        moved.apply_translation(shift)
        v, f = np.asarray(moved.vertices), np.asarray(moved.faces, dtype=np.int64)
        integrals = volume_integrals(v, f)
        assert integrals.volume == pytest.approx(mesh.volume, rel=1e-9)
        assert integrals.center == pytest.approx(moved.center_mass, abs=1e-8)
        centroid, area = surface_centroid(v, f)
        assert area == pytest.approx(moved.area) and centroid == pytest.approx(moved.centroid)


def test_section_is_closed_and_oriented_material_left() -> None:
    mesh = trimesh.creation.annulus(r_min=2.0, r_max=5.0, height=3.0, sections=40)
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces, dtype=np.int64)
    section = section_segments(v, f, plane_origin=np.zeros(3), plane_normal=Z)
    assert section.open_ends == 0 and section.unbalanced_points == 0
    a = section.points[section.segments[:, 0], :2]
    b = section.points[section.segments[:, 1], :2]
    signed_area = 0.5 * float(np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]))  # shoelace
    # the annulus: outer loop counter-clockwise, hole clockwise, so the signed sum is the area
    assert signed_area == pytest.approx(0.5 * 40 * (25 - 4) * np.sin(2 * np.pi / 40), rel=1e-12)


def test_a_plane_through_a_face_is_the_limit_from_below(tmp_path: Path) -> None:
    # the L-bracket's base plate top is the plane z = 5; faces lying in it are not cut and
    # the slice is the one just below: the whole 40 x 20 plate
    path = write_mesh(l_bracket_extruded(), tmp_path / "l.stl")
    at_top = slice_part(path, settings(com_override={"l.stl": (12.5, 10.0, 5.0)}))
    assert sum(p.area for p in at_top.polygons) == pytest.approx(800.0)
    at_top_of_all = slice_part(path, settings(com_override={"l.stl": (2.0, 10.0, 35.0)}))
    assert sum(p.area for p in at_top_of_all.polygons) == pytest.approx(100.0)


def test_stacked_bodies_touching_at_the_plane(tmp_path: Path) -> None:
    stack = trimesh.util.concatenate(
        [box((4.0, 4.0, 1.0), (0.0, 0.0, 0.5)), box((2.0, 2.0, 1.0), (0.0, 0.0, 1.5))]
    )
    path = write_mesh(stack, tmp_path / "stack.stl")
    part = slice_part(path, settings(com_override={"stack.stl": (0.0, 0.0, 1.0)}))
    assert sum(p.area for p in part.polygons) == pytest.approx(16.0)


def test_overlapping_bodies_unite_and_are_flagged(tmp_path: Path) -> None:
    both = trimesh.util.concatenate(
        [box((4.0, 2.0, 2.0), (0.0, 0.0, 0.0)), box((2.0, 4.0, 2.0), (1.0, 1.0, 0.0))]
    )
    part = slice_part(write_mesh(both, tmp_path / "cross.stl"), settings())
    expected = shapely.union(shapely.box(-2, -1, 2, 1), shapely.box(0, -1, 2, 3))
    union = shapely.MultiPolygon(list(part.polygons))
    assert shapely.symmetric_difference(union, expected).area < 1e-9
    assert any("bodies overlap" in w for w in part.warnings)


def test_winding_numbers_of_squares() -> None:
    ccw = np.array([[[0, 0], [2, 0]], [[2, 0], [2, 2]], [[2, 2], [0, 2]], [[0, 2], [0, 0]]], float)
    points = np.array([[1.0, 1.0], [3.0, 1.0], [1.0, 0.0 + 1e-3]])
    winding, crossings = winding_numbers(ccw, points)
    assert winding.tolist() == [1, 0, 1] and crossings.tolist() == [1, 0, 1]
    cw = ccw[::-1, ::-1]
    assert winding_numbers(cw, points)[0].tolist() == [-1, 0, -1]


def test_even_odd_rule_makes_nested_loops_holes() -> None:
    outer = shapely.box(0, 0, 10, 10).exterior.coords
    inner = shapely.box(3, 3, 6, 6).exterior.coords  # same orientation: a wrong-wound hole
    points = np.array([*outer[:-1], *inner[:-1]], dtype=float)
    segments = np.array(
        [[i, (i + 1) % 4] for i in range(4)] + [[4 + i, 4 + (i + 1) % 4] for i in range(4)]
    )
    nonzero = regions_from_segments(points, segments, rule="nonzero", area_floor=0.0)
    evenodd = regions_from_segments(points, segments, rule="evenodd", area_floor=0.0)
    assert sum(p.area for p in nonzero.polygons) == pytest.approx(100.0) and nonzero.overlap
    assert sum(p.area for p in evenodd.polygons) == pytest.approx(91.0)


def test_a_slit_in_an_open_mesh_is_bridged(tmp_path: Path) -> None:
    mesh = trimesh.creation.cylinder(radius=5.0, height=12.0, sections=16)
    side = np.flatnonzero(np.abs(mesh.face_normals[:, 2]) < 0.5)
    normals = mesh.face_normals[side]
    slit = side[normals[:, 0] > 0.9]  # the side quads facing +x: a vertical slit
    keep = np.ones(len(mesh.faces), dtype=bool)
    keep[slit] = False
    broken = trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False)
    path = write_mesh(broken, tmp_path / "slit.off", digits=17)
    part = slice_part(path, settings(com_override={"slit.off": (0.0, 0.0, 0.0)}))
    assert len(slit) == 4 and any(w.startswith("closed 1 gap in the slice") for w in part.warnings)
    # two flat quads are missing: the bridge is the chord over their two edges, so the
    # slice is the 16-gon less the triangle of three consecutive corners
    theta = 2 * np.pi / 16
    triangle = 0.5 * 25 * (2 * np.sin(theta) - np.sin(2 * theta))
    assert sum(p.area for p in part.polygons) == pytest.approx(
        0.5 * 16 * 25 * np.sin(theta) - triangle, rel=1e-9
    )


@given(seed=st.integers(0, 2**32 - 1), up_axis=st.sampled_from(["x", "y", "z"]))
@hyp_settings(max_examples=20, deadline=None, derandomize=True)
def test_slice_does_not_depend_on_vertex_or_face_order(seed: int, up_axis: str) -> None:
    mesh = l_bracket_extruded()
    rng = np.random.default_rng(seed)
    vertex_order = rng.permutation(len(mesh.vertices))
    rename = np.argsort(vertex_order)
    faces = rename[mesh.faces][rng.permutation(len(mesh.faces))]
    faces = np.roll(faces, int(rng.integers(3)), axis=1)  # same winding, other first corner
    shuffled = trimesh.Trimesh(mesh.vertices[vertex_order], faces, process=False)
    with tempfile.TemporaryDirectory() as folder:
        ref = slice_part(write_mesh(mesh, Path(folder) / "a.ply"), settings(up_axis=up_axis))
        got = slice_part(write_mesh(shuffled, Path(folder) / "b.ply"), settings(up_axis=up_axis))
    assert got.com3 == pytest.approx(ref.com3, abs=1e-9)
    a = shapely.MultiPolygon(list(ref.polygons))
    b = shapely.MultiPolygon(list(got.polygons))
    assert shapely.symmetric_difference(a, b).area < 1e-9 * a.area
