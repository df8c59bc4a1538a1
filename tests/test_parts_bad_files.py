"""Bad files and settings: each is refused with one clear line naming the file."""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np
import pytest
import trimesh
from parts_helpers import box, settings, write_mesh

from gripwatch.errors import InvalidParameterError, PartError
from gripwatch.parts import slice_part

GARBAGE = np.random.default_rng(11).bytes(5000)


def _refused(path: Path, stage: str, match: str, **kwargs: object) -> PartError:
    data = kwargs.pop("data", None)
    with pytest.raises(PartError, match=match) as info:
        slice_part(path, settings(**kwargs), data=data)  # type: ignore[arg-type]
    error = info.value
    assert error.stage == stage
    assert error.path == str(path) and str(error).startswith(f"{path}: ")
    assert "\n" not in str(error)
    return error


def test_missing_file(tmp_path: Path) -> None:
    _refused(tmp_path / "nothing.stl", "read", "file not found")


def test_directory(tmp_path: Path) -> None:
    folder = tmp_path / "folder.stl"
    folder.mkdir()
    _refused(folder, "read", "is a directory")


@pytest.mark.parametrize("name", ["empty.stl", "empty.obj", "empty.step", "empty.glb"])
def test_empty_file(tmp_path: Path, name: str) -> None:
    path = tmp_path / name
    path.write_bytes(b"")
    _refused(path, "read", r"file is empty \(0 bytes\)")


@pytest.mark.parametrize(
    ("suffix", "match"),
    [
        (".stl", "binary STL is truncated or not an STL"),
        (".obj", "contains no triangles"),
        (".ply", "not a PLY file"),
        (".off", "not an OFF file"),
        (".glb", "not a GLB file"),
        (".gltf", "not a glTF file"),
        (".3mf", "not a 3MF file"),
        (".step", "not a STEP file"),
        (".stp", "not a STEP file"),
    ],
)
def test_garbage_with_a_mesh_extension(tmp_path: Path, suffix: str, match: str) -> None:
    path = tmp_path / f"garbage{suffix}"
    path.write_bytes(GARBAGE)
    _refused(path, "load", match)


def test_text_that_is_not_a_mesh(tmp_path: Path) -> None:
    path = tmp_path / "notes.stl"
    path.write_text("shopping list: bolts, nuts\n")
    _refused(path, "load", "not an STL file")


def test_truncated_step(tmp_path: Path, shared_parts: Path) -> None:
    path = tmp_path / "cut.step"
    path.write_bytes((shared_parts / "featuretype.STEP").read_bytes()[:20000])
    _refused(path, "load", "cannot be read as STEP: OpenCASCADE could not convert it")


@pytest.mark.parametrize("header", ["OFF\n12 8 0\n", "OFF 12 8 0\n"])
def test_off_faces_of_more_than_four_corners_are_named(tmp_path: Path, header: str) -> None:
    # a valid OFF: an L plate whose two L faces are 6-gons; trimesh's reader fails on
    # faces past 4 corners with a numpy message
    profile = [(0, 0), (40, 0), (40, 10), (10, 10), (10, 40), (0, 40)]
    corners = [f"{x} {y} {z}" for y in (0, 10) for x, z in profile]
    faces = ["6 0 1 2 3 4 5", "6 11 10 9 8 7 6"]
    faces += [f"4 {i} {6 + i} {6 + (i + 1) % 6} {(i + 1) % 6}" for i in range(6)]
    path = tmp_path / "lplate.off"
    path.write_text(header + "# a comment\n" + "\n".join(corners + faces) + "\n")
    error = _refused(path, "load", "cannot be read as OFF")
    assert error.problem == (
        "cannot be read as OFF: 2 faces have more than 4 corners among faces of other "
        "sizes, which the OFF reader does not split: export triangles")


def test_truncated_binary_stl(tmp_path: Path) -> None:
    data = box((1.0, 2.0, 3.0), (0.0, 0.0, 0.0)).export(file_type="stl")
    path = tmp_path / "cut.stl"
    path.write_bytes(data[:-70])
    _refused(path, "load", r"truncated .*header declares 12 triangles \(684 bytes\).* 614 bytes")


def test_binary_stl_with_trailing_bytes(tmp_path: Path) -> None:
    data = box((1.0, 2.0, 3.0), (0.0, 0.0, 0.0)).export(file_type="stl")
    path = tmp_path / "long.stl"
    path.write_bytes(data + b"\0" * 30)
    _refused(path, "load", "30 bytes follow the 12 triangles")


def test_binary_stl_without_triangles(tmp_path: Path) -> None:
    path = tmp_path / "none.stl"
    path.write_bytes(b"\0" * 80 + struct.pack("<I", 0))
    _refused(path, "load", "contains no triangles")


def test_unknown_extension(tmp_path: Path) -> None:
    path = tmp_path / "part.xyz"
    path.write_bytes(GARBAGE)
    _refused(path, "read", r"unknown file type '\.xyz': expected one of \.stl")
    _refused(tmp_path / "README", "read", "unknown file type no extension")


@pytest.mark.parametrize("suffix", [".stl", ".obj"])
def test_nan_vertices(tmp_path: Path, suffix: str) -> None:
    mesh = box((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
    path = tmp_path / f"nan{suffix}"
    file_type = "stl_ascii" if suffix == ".stl" else "obj"
    text = mesh.export(file_type=file_type)
    text = text if isinstance(text, str) else text.decode()
    first = re.search(r"-?0\.5\d*", text)
    assert first is not None
    path.write_text(text[: first.start()] + "nan" + text[first.end() :])
    _refused(path, "load", "vertices have NaN or infinite coordinates")


def test_single_plane_has_no_volume(tmp_path: Path) -> None:
    sheet = trimesh.Trimesh(
        vertices=[[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0]], faces=[[0, 1, 2], [0, 2, 3]]
    )
    path = write_mesh(sheet, tmp_path / "sheet.stl")
    _refused(path, "com", "has no volume: all its vertices lie in one plane")
    tilted = sheet.copy()
    tilted.apply_transform(trimesh.transformations.rotation_matrix(0.7, [1, 2, 3]))
    _refused(write_mesh(tilted, tmp_path / "tilted.ply"), "com", "has no volume")


def test_file_over_the_size_limit_is_not_read(tmp_path: Path) -> None:
    path = write_mesh(box((1.0, 1.0, 1.0), (0.0, 0.0, 0.0)), tmp_path / "big.stl")
    size_mb = path.stat().st_size / 1e6  # 684 bytes: it must not read as 0.0 MB
    _refused(path, "read", rf"file is {size_mb:.4g} MB, over the 0\.0001 MB limit",
             max_file_mb=1e-4)
    assert f"{size_mb:.4g}" == "0.000684"
    path.chmod(0)  # unreadable: the size check must come first, before any read
    try:
        _refused(path, "read", "over the 0.0001 MB limit", max_file_mb=1e-4)
    finally:
        path.chmod(0o644)
    _refused(path, "read", "over the", max_file_mb=1e-4, data=path.read_bytes())


def test_empty_slice_when_the_plane_misses_the_part(tmp_path: Path) -> None:
    path = write_mesh(box((2.0, 2.0, 2.0), (0.0, 0.0, 0.0)), tmp_path / "cube.stl")
    above = {"cube.stl": (0.0, 0.0, 5.0)}
    _refused(path, "slice", "is empty: the plane does not cut the part", com_override=above)


def test_degenerate_slice(tmp_path: Path) -> None:
    # a needle: thick enough to be a solid, its slice is 1.6e-11 of the squared diagonal
    path = write_mesh(box((4e-6, 4e-6, 1.0), (0.0, 0.0, 0.0)), tmp_path / "needle.stl")
    _refused(
        path,
        "slice",
        r"encloses no area \(1 piece of area below 1e-10 of the squared bounding-box "
        r"diagonal dropped\)$",
    )


def test_an_open_sheet_slices_into_open_segments_only(tmp_path: Path) -> None:
    # half a 16-facet tube, no caps: its surface centroid is at mid-height, where the
    # plane cuts each of the 8 facets' two triangles once: 16 segments in an open arc
    tube = trimesh.creation.cylinder(radius=10.0, height=20.0, sections=16)
    half = (np.abs(tube.face_normals[:, 2]) < 0.5) & (tube.triangles_center[:, 0] > 0)
    sheet = trimesh.Trimesh(tube.vertices, tube.faces[half], process=False)
    path = write_mesh(sheet, tmp_path / "half_tube.stl")
    _refused(path, "slice", r"encloses no area \(16 open segments dropped\)$")


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("up_axis", "w"),
        ("density", -1.0),
        ("simplify_tolerance", -0.1),
        ("max_file_mb", 0.0),
        ("max_file_mb", -5.0),
        ("units", "furlong"),
    ],
)
def test_settings_out_of_range(key: str, value: object) -> None:
    # refused when made, so no part is read with them (tests/test_config.py: in a file)
    with pytest.raises(InvalidParameterError) as info:
        settings(**{key: value})
    assert info.value.name == key


def test_vertices_too_far_out_for_the_mass_properties(tmp_path: Path) -> None:
    # at 1e77 trimesh's moments overflowed: warnings, then "the plane does not cut the part"
    path = tmp_path / "far.obj"
    corners = [(x, y, z) for x in (-1e77, 1e77) for y in (-1e77, 1e77) for z in (-1e77, 1e77)]
    faces = [(1, 3, 2), (2, 3, 4), (5, 6, 7), (6, 8, 7), (1, 2, 5), (2, 6, 5),
             (3, 7, 4), (4, 7, 8), (1, 5, 3), (3, 5, 7), (2, 4, 6), (4, 8, 6)]
    path.write_text("".join(f"v {x:g} {y:g} {z:g}\n" for x, y, z in corners)
                    + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))
    _refused(path, "load", "8 of 8 vertices have coordinates beyond ±1e\\+30")


def test_faces_that_each_have_a_twin_wound_the_other_way_are_refused_cleanly(
    tmp_path: Path,
) -> None:
    # two triangles, each written once each way: closed, no volume; the repair drops them
    # all, and its next step met an empty mesh with a traceback
    tri = np.array([[0.0, 0.0, 0.0], [10, 0, 0], [0, 10, 0]])
    other = tri + [0.0, 0.0, 5.0]
    other[2, 2] += 3.0  # not parallel to the first
    faces = np.array([[0, 1, 2], [0, 2, 1], [3, 4, 5], [3, 5, 4]])
    mesh = trimesh.Trimesh(np.vstack([tri, other]), faces, process=False)
    path = tmp_path / "pillows.stl"
    mesh.export(path)
    _refused(path, "slice", "the slice through the com")
