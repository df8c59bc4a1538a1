"""Every real part file in ../shared/parts loads and slices; odd/ fails as documented.

The expected slice statistics are the ones SOURCES.md lists, computed there with trimesh
(``section`` + ``polygons_full``) at trimesh's com: an independent check of the section,
the fill rule and the frame for every part whose com both methods agree on.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import trimesh
from parts_helpers import settings, slice_vertex_count

from gripwatch.errors import PartError
from gripwatch.parts import slice_part

# file: (com source, z slice polygons/holes/vertices from SOURCES.md)
CLOSED = {
    "origin_inside.STL": (1, 0, 8),
    "cylinder.stl": (1, 0, 128),
    "angle_block.STL": (2, 0, 94),
    "plate_holes.STL": (1, 5, 300),
    "featuretype.STL": (2, 8, 653),
    "featuretype.STEP": (2, 8, 1077),
    "pyramids.3mf": (9, 0, 90),
    "counterXP.3MF": (6, 25, 2670),
    "1008_radial_480.ply": (2, 0, 99),
    "robotiq_arg2f_coupling.stl": (1, 12, 708),
    "PNutO5T3P0.5.stl": (1, 1, 895),
}


@pytest.mark.parametrize("name", sorted(CLOSED))
def test_closed_parts_slice_as_sources_md_says(shared_parts: Path, name: str) -> None:
    part = slice_part(shared_parts / name, settings())
    assert part.com_source == "mass_properties"
    polygons, holes, vertices = slice_vertex_count(part.polygons)
    want_polygons, want_holes, want_vertices = CLOSED[name]
    assert (polygons, holes) == (want_polygons, want_holes)
    # trimesh drops a few collinear points where the plane meets a vertex; the planner
    # merges collinear points anyway
    assert want_vertices <= vertices <= want_vertices * 1.01
    assert all(p.is_valid and p.area > 0 for p in part.polygons)


@pytest.mark.parametrize(
    ("name", "source", "counts", "warnings"),
    [
        # not watertight: repair incomplete, surface-centroid com; slice as in SOURCES.md
        ("1013_vmount.ply", "surface_centroid", (5, 0, 69), ["repair is not reliable"]),
        # watertight but wound inconsistently: re-oriented, com from the repaired mesh; its
        # thread self-intersects, which the slice shows as overlapping material
        (
            "94035A202_shoulder_94035A202.ply",
            "repaired",
            None,
            ["re-oriented 105 faces", "bodies overlap"],
        ),
        # 100+ bodies meeting along 242 shared edges: closed, so mass properties hold;
        # pins overlap the disc, and the slice shows the union. Faces joined through
        # edges make 112 bodies (SOURCES.md's 100 joins them through vertices too)
        (
            "cycloidal.ply",
            "mass_properties",
            None,
            ["112 bodies, some of them overlapping, are planned as one rigid part (com of "
             "them all)",
             "bodies overlap, sharing 1.7 % of their volume: the volume, the mass and the "
             "com are those of their union",
             "bodies overlap in the slice: it shows their union, as the com does"],
        ),
    ],
)
def test_open_or_odd_parts(
    shared_parts: Path, name: str, source: str, counts: object, warnings: list[str]
) -> None:
    part = slice_part(shared_parts / name, settings())
    assert part.com_source == source
    if counts is not None:
        assert slice_vertex_count(part.polygons) == counts
    assert len(part.warnings) == len(warnings)
    for note, expected in zip(part.warnings, warnings, strict=True):
        assert expected in note
    assert all(p.is_valid for p in part.polygons)
    assert sum(p.area for p in part.polygons) > 0


def test_a_file_of_separate_objects_says_so(shared_parts: Path) -> None:
    # pyramids.3mf: 6 objects that trimesh splits into 12 disconnected bodies
    path = shared_parts / "pyramids.3mf"
    bodies = trimesh.load_mesh(path).split(only_watertight=False)
    assert len(bodies) == 12
    part = slice_part(path, settings())
    assert part.warnings == ("12 separate bodies are planned as one rigid part (com of them all)",)


@pytest.mark.parametrize("up_axis", ["x", "y"])
def test_every_part_slices_along_other_axes(shared_parts: Path, up_axis: str) -> None:
    for path in sorted(shared_parts.glob("*.*")):
        if path.suffix == ".md" or path.name == "cycloidal.ply":  # 1 MB: once is enough
            continue
        part = slice_part(path, settings(up_axis=up_axis))
        assert part.polygons and all(p.is_valid for p in part.polygons), path.name


def test_y_slices_of_y_up_parts(shared_parts: Path) -> None:
    # SOURCES.md "Y slice": the kinematic plates are y-up; a y slice is their face
    part = slice_part(shared_parts / "1008_radial_480.ply", settings(up_axis="y"))
    assert slice_vertex_count(part.polygons)[:2] == (1, 53)


def test_odd_empty_stl_has_no_triangles(shared_parts: Path) -> None:
    with pytest.raises(PartError, match="empty.stl: contains no triangles") as info:
        slice_part(shared_parts / "odd" / "empty.stl", settings())
    assert info.value.stage == "load"


def test_odd_soup_has_no_slice(shared_parts: Path) -> None:
    # SOURCES.md: 72 open segments. The repair closes each triangle with its back face,
    # so every segment comes twice, once each way; that is still one segment dropped
    path = shared_parts / "odd" / "soup.stl"
    with pytest.raises(PartError) as info:
        slice_part(path, settings())
    assert info.value.stage == "slice"
    assert str(info.value) == (
        f"{path}: the slice through the com normal to z encloses no area "
        "(72 open segments dropped)"
    )


def test_odd_shared_edge_gives_two_squares_touching_at_a_corner(shared_parts: Path) -> None:
    part = slice_part(shared_parts / "odd" / "shared.STL", settings())
    assert sorted(p.area for p in part.polygons) == pytest.approx([1.0, 1.0])
    first, second = part.polygons
    assert first.touches(second) and first.intersection(second).geom_type == "Point"
