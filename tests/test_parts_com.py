"""Center of mass: closed volumes, repairs that can be trusted and ones that cannot."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from parts_helpers import box, settings, write_mesh

from gripwatch.parts import slice_part


def _without(mesh: trimesh.Trimesh, faces: list[int]) -> trimesh.Trimesh:
    keep = np.ones(len(mesh.faces), dtype=bool)
    keep[faces] = False
    return trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False)


def test_faces_wound_against_their_neighbours_are_repaired(tmp_path: Path) -> None:
    mesh = box((4.0, 2.0, 1.0), (1.0, 2.0, 3.0))
    faces = mesh.faces.copy()
    faces[[1, 4, 7]] = faces[[1, 4, 7]][:, ::-1]
    bad = trimesh.Trimesh(mesh.vertices, faces, process=False)
    part = slice_part(write_mesh(bad, tmp_path / "wound.ply"), settings(density=1.0))
    assert part.com_source == "repaired"
    assert part.com3 == pytest.approx((1.0, 2.0, 3.0), abs=1e-6)
    assert part.mass_kg == pytest.approx(8.0, rel=1e-6)
    (note,) = part.warnings
    assert "re-oriented 3 faces" in note and "com is taken from the repaired mesh" in note


def test_inside_out_mesh_is_turned_outward(tmp_path: Path) -> None:
    mesh = box((4.0, 2.0, 1.0), (1.0, 2.0, 3.0))
    mesh.invert()
    part = slice_part(write_mesh(mesh, tmp_path / "inverted.off"), settings(density=1.0))
    assert part.com_source == "repaired"
    assert part.mass_kg == pytest.approx(8.0)
    assert part.com3 == pytest.approx((1.0, 2.0, 3.0), abs=1e-9)
    assert "turned 1 inside-out body outward" in part.warnings[0]


def test_a_hole_in_a_flat_face_is_filled_and_trusted(tmp_path: Path) -> None:
    mesh = trimesh.creation.cylinder(radius=10.0, height=4.0, sections=24)
    top = np.flatnonzero(mesh.face_normals[:, 2] > 0.99)
    part = slice_part(
        write_mesh(_without(mesh, [int(top[0])]), tmp_path / "dent.off", digits=17),
        settings(density=1.0),
    )
    assert part.com_source == "repaired"
    assert part.com3 == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert part.mass_kg == pytest.approx(mesh.volume, rel=1e-12)
    assert "filled 1 hole" in part.warnings[0]


def test_a_corner_filled_by_a_guess_is_not_trusted(tmp_path: Path) -> None:
    # trimesh's fill_holes closes this box with a diagonal patch (watertight, but the com
    # is 5 % of the diagonal off): the repair must not be used
    mesh = box((4.0, 2.0, 1.0), (0.0, 0.0, 0.0))
    broken = _without(mesh, [0, 1, 2, 3])
    filled = broken.copy()
    trimesh.repair.fill_holes(filled)
    assert filled.is_volume  # the trap: trimesh calls it a volume ...
    assert np.linalg.norm(filled.center_mass) > 0.04 * np.linalg.norm(mesh.extents)  # ... off
    part = slice_part(write_mesh(broken, tmp_path / "corner.off"), settings(density=1.0))
    assert part.com_source == "surface_centroid"
    assert part.mass_kg is None
    assert "repair is not reliable" in part.warnings[0]
    assert "area-weighted surface centroid" in part.warnings[0]
    assert part.warnings[-1].startswith("no mass")
    centroid = broken.triangles_center.T @ broken.area_faces / broken.area
    assert part.com3 == pytest.approx(tuple(centroid), abs=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_four_faces_removed_never_give_a_com_far_off(tmp_path: Path, seed: int) -> None:
    rng = np.random.default_rng(seed)
    meshes = [
        trimesh.creation.cylinder(radius=5.0, height=12.0, sections=16),
        trimesh.creation.icosphere(subdivisions=1, radius=5.0),
        trimesh.creation.box((8.0, 3.0, 5.0)),
    ]
    mesh = meshes[seed % 3]
    start = int(rng.integers(len(mesh.faces)))
    # a patch of 4 faces around a start face (breadth first over shared edges)
    patch = [start]
    for a, b in mesh.face_adjacency:
        if len(patch) >= 4:
            break
        if a in patch and b not in patch:
            patch.append(int(b))
        elif b in patch and a not in patch:
            patch.append(int(a))
    part = slice_part(
        write_mesh(_without(mesh, patch), tmp_path / "holed.off", digits=17), settings()
    )
    diag = float(np.linalg.norm(mesh.extents))
    if part.com_source == "repaired":
        assert np.linalg.norm(np.subtract(part.com3, mesh.center_mass)) <= 1e-3 * diag
    else:
        assert part.com_source == "surface_centroid"
        assert "surface centroid" in part.warnings[0]


def test_two_cubes_sharing_an_edge_are_a_closed_volume(shared_parts: Path) -> None:
    part = slice_part(shared_parts / "odd" / "shared.STL", settings(density=1.0))
    assert part.com_source == "mass_properties" and part.mass_kg == pytest.approx(2.0)
    areas = sorted(p.area for p in part.polygons)
    assert areas == pytest.approx([1.0, 1.0])
    assert part.polygons[0].intersection(part.polygons[1]).area == 0.0


def test_com_override_by_file_name(tmp_path: Path) -> None:
    path = write_mesh(box((10.0, 10.0, 10.0), (0.0, 0.0, 5.0)), tmp_path / "cube.stl")
    given = {"cube.stl": (1.0, 2.0, 8.5), "other.stl": (0.0, 0.0, 0.0)}
    part = slice_part(path, settings(com_override=given, density=1.0))
    assert part.com_source == "override" and part.com3 == (1.0, 2.0, 8.5)
    assert part.com2 == pytest.approx((1.0, 2.0))
    assert part.part_from_plane[2, 3] == pytest.approx(8.5)  # the plane is at the override
    assert part.mass_kg == pytest.approx(1000.0)  # the volume is still known
    assert part.warnings == ()


def test_com_override_on_an_open_mesh_says_the_volume_is_unknown(tmp_path: Path) -> None:
    broken = _without(box((4.0, 2.0, 1.0), (0.0, 0.0, 0.0)), [0, 1, 2, 3])
    path = write_mesh(broken, tmp_path / "open.off")
    part = slice_part(path, settings(com_override={"open.off": (0.1, 0.0, 0.0)}))
    assert part.com_source == "override" and part.com3 == (0.1, 0.0, 0.0)
    assert part.warnings[0].endswith("its volume is unknown")


def _hollow(cavity_center: tuple[float, float, float]) -> trimesh.Trimesh:
    """A 10 mm cube at the origin with a 4 mm cubic cavity (its wall wound inward)."""
    cavity = box((4.0, 4.0, 4.0), cavity_center)
    cavity.invert()
    return trimesh.util.concatenate([box((10.0, 10.0, 10.0), (0.0, 0.0, 0.0)), cavity])


def test_a_hollow_part_keeps_its_cavity(tmp_path: Path) -> None:
    """A cavity is a body wound inward inside another: it was taken for a body exported
    inside out and turned outward, which gave the mass of 1000 + 64 mm^3, not 1000 - 64,
    a com off by the cavity's moment, a slice without the hole, and '2 separate
    bodies'. Cavity 2 mm right of centre: com x = -(64 * 2) / 936."""
    part = slice_part(write_mesh(_hollow((2.0, 0.0, 0.0)), tmp_path / "hollow.stl"),
                      settings(density=1e-6))
    assert part.com_source == "mass_properties" and part.warnings == ()
    assert part.mass_kg == pytest.approx(936e-6, rel=1e-9)
    assert part.com3 == pytest.approx((-128.0 / 936.0, 0.0, 0.0), abs=1e-9)
    (slab,) = part.polygons
    assert slab.area == pytest.approx(100.0 - 16.0)
    (hole,) = slab.interiors
    # the plane's frame keeps the part's x and y here (z is up, the com on the z axis)
    assert part.com2 == pytest.approx((-128.0 / 936.0, 0.0), abs=1e-9)
    assert hole.bounds == pytest.approx((0.0, -2.0, 4.0, 2.0))
    assert slab.exterior.bounds == pytest.approx((-5.0, -5.0, 5.0, 5.0))


def test_a_hollow_part_with_an_open_face_is_repaired_and_keeps_its_cavity(
    tmp_path: Path,
) -> None:
    """The repair path judges cavities as the closed path does: the outer wall's hole is
    filled and the cavity is left wound inward."""
    mesh = _hollow((0.0, 0.0, 0.0))
    top = np.flatnonzero(mesh.face_normals[:, 2] > 0.99)[:1]  # one triangle of the top
    part = slice_part(write_mesh(_without(mesh, top.tolist()), tmp_path / "open.off",
                                 digits=17), settings(density=1e-6))
    assert part.com_source == "repaired"
    assert part.mass_kg == pytest.approx(936e-6, rel=1e-9)
    assert part.com3 == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert "inside-out" not in part.warnings[0] and "separate bodies" not in str(part.warnings)
    (slab,) = part.polygons
    assert slab.area == pytest.approx(84.0) and len(slab.interiors) == 1


def test_a_ball_in_a_cavity_is_a_body_of_its_own_and_an_inside_out_one_is_turned(
    tmp_path: Path,
) -> None:
    """Outer cube 10, cavity 6, and in it a loose 2 mm cube (a rattle): 1000 - 216 + 8
    mm^3 in two solids. The same inner cube wound inward is a body inside out, since the
    walls around it (1 - 1) enclose nothing there: it is turned outward, as before."""
    cavity = box((6.0, 6.0, 6.0), (0.0, 0.0, 0.0))
    cavity.invert()
    ball = box((2.0, 2.0, 2.0), (1.0, 0.0, 0.0))
    shells = [box((10.0, 10.0, 10.0), (0.0, 0.0, 0.0)), cavity]
    rattle = trimesh.util.concatenate([*shells, ball])
    part = slice_part(write_mesh(rattle, tmp_path / "rattle.ply"), settings(density=1e-6))
    assert part.com_source == "mass_properties"
    assert part.mass_kg == pytest.approx(792e-6, rel=1e-9)
    assert part.com3 == pytest.approx((8.0 / 792.0, 0.0, 0.0), abs=1e-9)
    assert part.warnings == (
        "2 separate bodies are planned as one rigid part (com of them all)",)
    ball.invert()
    inverted = trimesh.util.concatenate([*shells, ball])
    part = slice_part(write_mesh(inverted, tmp_path / "inverted.ply"), settings(density=1e-6))
    assert part.com_source == "repaired"
    assert part.mass_kg == pytest.approx(792e-6, rel=1e-9)
    assert "turned 1 inside-out body outward" in part.warnings[-1]


def test_the_winding_number_is_1_inside_0_outside_and_minus_1_inside_out() -> None:
    from gripwatch.parts.cavities import winding_number

    cube = box((2.0, 2.0, 2.0), (0.0, 0.0, 0.0))
    v, f = np.asarray(cube.vertices), np.asarray(cube.faces, dtype=np.int64)
    for point, expected in (((0.0, 0.0, 0.0), 1.0), ((0.9, -0.9, 0.5), 1.0),
                            ((3.0, 0.0, 0.0), 0.0), ((0.0, 0.0, -1.5), 0.0)):
        assert winding_number(np.array(point), v, f) == pytest.approx(expected, abs=1e-12)
        assert winding_number(np.array(point), v, f[:, ::-1]) == pytest.approx(
            -expected, abs=1e-12)


def test_a_hollow_cube_beside_an_inside_out_one(tmp_path: Path) -> None:
    """Both enclose negative volume in one place or another: the cavity of the first
    stays, the second (alone, inside out) is turned outward. 936 + 1000 mm^3."""
    flipped = box((10.0, 10.0, 10.0), (20.0, 0.0, 0.0))
    flipped.invert()
    both = trimesh.util.concatenate([_hollow((0.0, 0.0, 0.0)), flipped])
    part = slice_part(write_mesh(both, tmp_path / "both.ply"), settings(density=1e-6))
    assert part.com_source == "repaired"
    assert part.mass_kg == pytest.approx(1936e-6, rel=1e-9)
    assert part.com3 == pytest.approx((20.0 * 1000.0 / 1936.0, 0.0, 0.0), abs=1e-9)
    assert "turned 1 inside-out body outward" in part.warnings[-1]
    assert sorted(len(p.interiors) for p in part.polygons) == [0, 1]


def test_an_inside_out_plate_resting_on_a_block_is_no_cavity(tmp_path: Path) -> None:
    """The plate's largest face lies on the block's top: the winding number there is 0.5
    or 1 by rounding, which took the plate for a cavity (com on the wrong side, no
    warning). Judged just inside the plate, it is 0: the plate is turned outward.
    Block 10^3 at the origin, plate 6 x 6 x 1 centred at (1, 2, 5.5): 1036 mm^3."""
    plate = box((6.0, 6.0, 1.0), (1.0, 2.0, 5.5))
    plate.invert()
    mesh = trimesh.util.concatenate([box((10.0, 10.0, 10.0), (0.0, 0.0, 0.0)), plate])
    part = slice_part(write_mesh(mesh, tmp_path / "plate.stl"), settings(density=1e-6))
    assert part.com_source == "repaired"
    assert part.mass_kg == pytest.approx(1036e-6, rel=1e-6)
    assert part.com3 == pytest.approx((36.0 / 1036.0, 72.0 / 1036.0, 198.0 / 1036.0),
                                      abs=1e-6)
    assert "turned 1 inside-out body outward" in part.warnings[-1]


def test_a_hollow_part_exported_inside_out_is_turned_whole(tmp_path: Path) -> None:
    """A mirrored export winds the outer wall inward and the cavity's wall outward.
    Turning only the outer wall gave 1000 + 64 mm^3 and no hole; the whole mesh is
    turned, and the cavity stays one."""
    mesh = _hollow((2.0, 0.0, 0.0))
    mesh.invert()
    part = slice_part(write_mesh(mesh, tmp_path / "mirrored.stl"), settings(density=1e-6))
    assert part.com_source == "repaired"
    assert part.mass_kg == pytest.approx(936e-6, rel=1e-9)
    assert part.com3 == pytest.approx((-128.0 / 936.0, 0.0, 0.0), abs=1e-9)
    assert "turned 2 inside-out bodies outward" in part.warnings[-1]
    (slab,) = part.polygons
    assert slab.area == pytest.approx(84.0) and len(slab.interiors) == 1
    assert not any("separate bodies" in w for w in part.warnings)


def test_a_hollow_part_whose_repair_is_not_trusted_has_no_extra_body(
    tmp_path: Path,
) -> None:
    """A corner of the outer wall guessed by the repair: the com falls back to the
    surface centroid, but the cavity is still a cavity, not a second body, and the slice
    still has its hole."""
    outer = _without(box((10.0, 10.0, 10.0), (0.0, 0.0, 0.0)), [0, 1, 2, 3])
    cavity = box((4.0, 4.0, 4.0), (0.0, 0.0, 0.0))
    cavity.invert()
    mesh = trimesh.util.concatenate([outer, cavity])
    part = slice_part(write_mesh(mesh, tmp_path / "guessed.off"), settings())
    assert part.com_source == "surface_centroid"
    assert not any("separate bodies" in w for w in part.warnings)
    assert sorted(len(p.interiors) for p in part.polygons) == [1]


def test_duplicate_faces_reduce_to_their_net_winding() -> None:
    from gripwatch.parts.topology import drop_duplicate_faces

    faces = np.array([[0, 1, 2], [3, 4, 5], [1, 2, 0], [6, 7, 8], [8, 7, 6], [4, 5, 3],
                      [5, 4, 3], [9, 10, 11]])
    # 0-1-2 twice alike: one kept; 6-7-8 once each way: both go; 3-4-5 twice one way and
    # once the other: one kept, wound as the two
    assert drop_duplicate_faces(faces).tolist() == [[0, 1, 2], [3, 4, 5], [9, 10, 11]]
    alone = np.array([[0, 1, 2], [0, 2, 3]])
    assert drop_duplicate_faces(alone) is alone


def test_a_face_written_twice_is_dropped_once_and_the_com_is_exact(tmp_path: Path) -> None:
    from parts_helpers import L_BRACKET, l_bracket_extruded

    mesh = l_bracket_extruded()
    twice = trimesh.Trimesh(mesh.vertices, np.vstack([mesh.faces, mesh.faces[:1]]),
                            process=False)
    part = slice_part(write_mesh(twice, tmp_path / "twice.stl"), settings(density=1.0))
    assert part.com_source == "repaired"
    assert part.com3 == pytest.approx(L_BRACKET["com"], abs=1e-9)
    assert part.mass_kg == pytest.approx(L_BRACKET["volume"], rel=1e-12)
    (note,) = part.warnings
    assert "repaired (dropped 1 duplicate face)" in note


def test_a_t_junction_is_split_and_the_com_is_exact(tmp_path: Path) -> None:
    # a box whose top face has a vertex in the middle of its front edge that the front
    # face does not share: closed as a surface, open edge to edge
    mesh = box((4.0, 2.0, 1.0), (1.0, 2.0, 3.0))
    v = np.asarray(mesh.vertices)
    top = [i for i, f in enumerate(mesh.faces) if np.allclose(v[f][:, 2], 3.5)]
    front_top = [(a, b) for i in top for a, b in zip(mesh.faces[i], np.roll(mesh.faces[i], -1),
                                                      strict=True)
                 if np.allclose(v[[a, b]][:, 1], 1.0)]
    ((a, b),) = front_top
    (i,) = [i for i in top if a in mesh.faces[i] and b in mesh.faces[i]]
    c = next(int(x) for x in mesh.faces[i] if x not in (a, b))
    mid = len(v)
    faces = [f.tolist() for k, f in enumerate(mesh.faces) if k != i]
    faces += [[a, mid, c], [mid, b, c]]
    split = trimesh.Trimesh(np.vstack([v, (v[a] + v[b]) / 2]), np.array(faces), process=False)
    part = slice_part(write_mesh(split, tmp_path / "tee.stl"), settings(density=1.0))
    assert part.com_source == "repaired"
    assert part.com3 == pytest.approx((1.0, 2.0, 3.0), abs=1e-12)
    assert part.mass_kg == pytest.approx(8.0, rel=1e-12)
    (note,) = part.warnings
    assert "repaired (split 1 edge at vertices lying on them (T-junctions))" in note


@pytest.mark.parametrize(("sunk", "note"), [(6.0, True), (0.0, False)])
def test_overlapping_bodies_count_their_union(tmp_path: Path, sunk: float, note: bool) -> None:
    # a 40 mm cube with a 10 x 10 x 12 boss on its top corner, sunk 6 mm into it (or
    # standing on it): the solid is the cube plus the boss's 10 x 10 x 6 above the top,
    # whatever the plane (z = com) cuts
    cube = trimesh.creation.box(bounds=[[0, 0, 0], [40, 40, 40]])
    boss = trimesh.creation.box(bounds=[[0, 0, 40 - sunk], [10, 10, 52 - sunk]])
    path = write_mesh(trimesh.util.concatenate([cube, boss]), tmp_path / "boss.stl")
    part = slice_part(path, settings(density=1.0))
    above = 10 * 10 * (12 - sunk)
    volume = 64000 + above
    top = 40 + (12 - sunk) / 2
    want = ((64000 * 20 + above * 5) / volume, (64000 * 20 + above * 5) / volume,
            (64000 * 20 + above * top) / volume)
    assert part.com_source == "mass_properties"
    # the union is computed in single precision about the part's centre
    assert part.com3 == pytest.approx(want, abs=1e-5)
    assert part.mass_kg == pytest.approx(volume, rel=1e-6)
    overlap = [w for w in part.warnings if w.startswith("bodies overlap")]
    if note:
        assert overlap == ["bodies overlap, sharing 0.92 % of their volume: the volume, the "
                           "mass and the com are those of their union"]
    else:
        assert overlap == [] and part.com3 == pytest.approx(want, abs=1e-12)


def _open_at_top(mesh: trimesh.Trimesh, z: float) -> trimesh.Trimesh:
    """The mesh without the faces whose corners all lie at height ``z`` or above."""
    keep = ~np.all(np.asarray(mesh.vertices)[mesh.faces][:, :, 2] >= z - 1e-9, axis=1)
    return trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False)


def test_a_missing_end_face_of_many_edges_is_filled_flat(tmp_path: Path) -> None:
    # fill_holes closes holes of 3 and 4 edges: a 64-gon cap stayed open and the com
    # fell to the surface centroid, 2.2 mm low
    cylinder = trimesh.creation.cylinder(radius=10.0, height=40.0, sections=64)
    cylinder.apply_translation([0.0, 0.0, 20.0])  # z 0..40
    sides = 64
    volume = 0.5 * sides * 10.0**2 * math.sin(2 * math.pi / sides) * 40.0
    part = slice_part(write_mesh(_open_at_top(cylinder, 40.0), tmp_path / "cup.stl"),
                      settings(density=1.0))
    assert part.com_source == "repaired"
    assert part.com3 == pytest.approx((0.0, 0.0, 20.0), abs=1e-6)
    assert part.mass_kg == pytest.approx(volume, rel=1e-6)  # corners in single precision
    (note,) = part.warnings
    assert "repaired (filled 1 flat hole in its plane)" in note


def test_a_planar_rim_of_a_curved_surface_is_not_filled_flat(tmp_path: Path) -> None:
    # a ball with its top cap cut off: the rim is a circle, but the missing surface is a
    # dome, not the disc; filling it flat would drop the dome, so the com stays untrusted
    ball = trimesh.creation.uv_sphere(radius=10.0, count=[16, 32])
    top = float(np.sort(np.unique(np.round(ball.vertices[:, 2], 9)))[-3])
    part = slice_part(write_mesh(_open_at_top(ball, top), tmp_path / "bowl.stl"),
                      settings(density=1.0))
    assert part.com_source == "surface_centroid" and part.mass_kg is None


@pytest.mark.parametrize("seed", range(4))
def test_the_box_sweep_finds_exactly_the_overlapping_boxes(seed: int) -> None:
    from gripwatch.parts.overlap import _in_overlapping_boxes

    rng = np.random.default_rng(seed)
    low = np.round(rng.uniform(0, 10, (300, 3)), 1)  # rounded: ties in x, touching faces
    high = low + np.round(rng.uniform(0, 2, (300, 3)), 1)
    want = [any(np.all(np.minimum(high[i], high[j]) - np.maximum(low[i], low[j]) > 1e-6)
                for j in range(300) if j != i) for i in range(300)]
    assert _in_overlapping_boxes(low, high, 1e-6).tolist() == want


def test_an_override_keeps_its_com_and_the_overlap_note_says_so(tmp_path: Path) -> None:
    from gripwatch.parts.part import slice_part as slice_with

    cube = trimesh.creation.box(bounds=[[0, 0, 0], [40, 40, 40]])
    boss = trimesh.creation.box(bounds=[[0, 0, 34], [10, 10, 46]])
    path = write_mesh(trimesh.util.concatenate([cube, boss]), tmp_path / "boss.stl")
    part = slice_with(path, settings(density=1.0, com_override={"boss.stl": (1.0, 2.0, 3.0)}))
    assert part.com3 == (1.0, 2.0, 3.0) and part.mass_kg == pytest.approx(64600, rel=1e-6)
    assert ("bodies overlap, sharing 0.92 % of their volume: the volume and the mass are "
            "those of their union") in part.warnings
