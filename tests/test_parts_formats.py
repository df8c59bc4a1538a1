"""Every format, read from a real file; units, several bodies and instances, given bytes."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
import shapely
import trimesh
from parts_helpers import L_BRACKET, box, l_bracket_boxes, l_bracket_extruded, settings, write_mesh

from gripwatch.cli import main
from gripwatch.parts import slice_part


def _check_bracket(path: Path, *, scale: float = 1.0, **changes: object) -> None:
    part = slice_part(path, settings(**changes))
    assert part.com_source == "mass_properties"
    assert part.com3 == pytest.approx(np.multiply(L_BRACKET["com"], scale), abs=1e-9 * scale)
    expected = shapely.affinity.scale(L_BRACKET["z_slice"], scale, scale, origin=(0, 0))
    union = shapely.MultiPolygon(list(part.polygons))
    assert shapely.symmetric_difference(union, expected).area < 1e-9 * expected.area


@pytest.mark.parametrize(
    ("name", "export"),
    [
        ("bracket.stl", {}),  # binary
        ("bracket.stl", {"file_type": "stl_ascii"}),
        ("bracket.obj", {}),
        ("bracket.ply", {}),  # binary
        ("bracket.ply", {"encoding": "ascii"}),
        ("bracket.off", {}),
        ("bracket.3mf", {}),  # millimetres by the 3MF default
    ],
)
def test_formats_without_or_with_millimetre_units(tmp_path: Path, name: str, export: dict) -> None:
    mesh = l_bracket_extruded()
    file_type = export.pop("file_type", Path(name).suffix[1:])
    data = mesh.export(file_type=file_type, **export)
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    if file_type == "stl_ascii":
        assert path.read_bytes().startswith(b"solid")
    _check_bracket(path)
    assert slice_part(path, settings()).format == name.rsplit(".", 1)[1]


def test_upper_case_extension_and_stp(tmp_path: Path, shared_parts: Path) -> None:
    path = write_mesh(l_bracket_extruded(), tmp_path / "bracket.STL")
    _check_bracket(path)
    stp = tmp_path / "featuretype.stp"
    stp.write_bytes((shared_parts / "featuretype.STEP").read_bytes())
    assert slice_part(stp, settings()).format == "step"


def test_glb_is_metres_unless_it_says_otherwise(tmp_path: Path) -> None:
    mesh = l_bracket_extruded()
    plain = write_mesh(mesh, tmp_path / "plain.glb")  # glTF: metres by specification
    _check_bracket(plain, scale=1000.0)
    assert any("declares meters" in w for w in slice_part(plain, settings()).warnings)
    mesh.units = "mm"  # trimesh writes this into the mesh's extras
    tagged = write_mesh(mesh, tmp_path / "tagged.glb")
    _check_bracket(tagged)
    _check_bracket(tagged, scale=0.1, units="cm")


def test_gltf_with_external_buffers_from_path_and_from_bytes(tmp_path: Path) -> None:
    mesh = l_bracket_extruded()
    mesh.units = "mm"
    files = mesh.export(file_type="gltf")
    for name, blob in files.items():
        (tmp_path / name).write_bytes(blob)
    path = tmp_path / "model.gltf"
    assert len(files) > 1  # the geometry lives in .bin files next to the .gltf
    _check_bracket(path)
    from_bytes = slice_part(path, settings(), data=path.read_bytes())
    assert from_bytes.com3 == pytest.approx(L_BRACKET["com"], abs=1e-9)


def test_3mf_declared_inches_are_converted(tmp_path: Path) -> None:
    source = zipfile.ZipFile(io.BytesIO(l_bracket_extruded().export(file_type="3mf")))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as target:
        for item in source.namelist():
            blob = source.read(item)
            if item.endswith(".model"):
                blob = blob.replace(b'unit="millimeter"', b'unit="inch"')
                assert b'unit="inch"' in blob
            target.writestr(item, blob)
    path = tmp_path / "inch.3mf"
    path.write_bytes(out.getvalue())
    _check_bracket(path, scale=25.4)


def test_step_is_the_same_part_as_its_stl_in_inches(shared_parts: Path) -> None:
    # featuretype.STL holds inches without saying so (read as mm); the STEP says metres
    stl = slice_part(shared_parts / "featuretype.STL", settings())
    step = slice_part(shared_parts / "featuretype.STEP", settings())
    assert step.com_source == "mass_properties"  # closed once split normals are merged
    assert step.com3 == pytest.approx(np.multiply(stl.com3, 25.4), abs=0.05)
    area_stl = sum(p.area for p in stl.polygons) * 25.4**2
    area_step = sum(p.area for p in step.polygons)
    assert area_step == pytest.approx(area_stl, rel=2e-3)  # tessellations differ slightly


def test_scene_with_bodies_instances_and_a_mirror(tmp_path: Path) -> None:
    # a U: base 40 x 20 x 5 and two 5 x 20 x 30 walls; the right wall is the left one
    # mirrored about x = 20 (a transform with negative determinant)
    base = box((40.0, 20.0, 5.0), (20.0, 10.0, 2.5))
    wall = box((5.0, 20.0, 30.0), (2.5, 10.0, 20.0))
    scene = trimesh.Scene()
    scene.add_geometry(base, geom_name="base")
    scene.add_geometry(wall, geom_name="wall", node_name="left")
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    mirror[0, 3] = 40.0
    scene.add_geometry(wall, geom_name="wall", node_name="right", transform=mirror)
    path = tmp_path / "u.glb"
    for geometry in scene.geometry.values():
        geometry.units = "mm"
    path.write_bytes(scene.export(file_type="glb"))
    loaded = trimesh.load_scene(path)
    dets = [np.linalg.det(loaded.graph[n][0][:3, :3]) for n in loaded.graph.nodes_geometry]
    assert sorted(np.sign(dets)) == [-1.0, 1.0, 1.0]  # the file really holds a mirror
    part = slice_part(path, settings(density=1e-6))
    assert part.com_source == "mass_properties"
    # volume 4000 + 2 * 3000; com z = (4000 * 2.5 + 6000 * 20) / 10000 = 13
    assert part.mass_kg == pytest.approx(1e-6 * 10000.0, rel=1e-9)
    assert part.com3 == pytest.approx((20.0, 10.0, 13.0), abs=1e-9)
    expected = shapely.union(shapely.box(0, 0, 5, 20), shapely.box(35, 0, 40, 20))
    union = shapely.MultiPolygon(list(part.polygons))
    assert shapely.symmetric_difference(union, expected).area < 1e-9


def test_given_bytes_are_used_and_the_file_is_not_read(tmp_path: Path) -> None:
    path = write_mesh(box((10.0, 10.0, 10.0), (0.0, 0.0, 0.0)), tmp_path / "part.stl")
    other = box((4.0, 2.0, 2.0), (50.0, 0.0, 0.0)).export(file_type="stl")
    part = slice_part(path, settings(), data=other)
    assert part.com3 == pytest.approx((50.0, 0.0, 0.0), abs=1e-9)
    assert sum(p.area for p in part.polygons) == pytest.approx(8.0)
    gone = tmp_path / "deleted.stl"  # never existed: the bytes are enough
    assert slice_part(gone, settings(), data=other).com3 == part.com3


def test_touching_bodies_unite_in_the_slice(tmp_path: Path) -> None:
    path = write_mesh(l_bracket_boxes(), tmp_path / "two.stl")
    _check_bracket(path)


def test_separate_bodies_are_one_part_with_a_warning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # two 10 mm cubes 100 mm apart: one part, com halfway between them, and a warning in
    # the CLI and the JSON, since a grip may hold both across the empty space
    cubes = trimesh.util.concatenate(
        [box((10.0, 10.0, 10.0), (0.0, 0.0, 0.0)), box((10.0, 10.0, 10.0), (100.0, 0.0, 0.0))]
    )
    assert len(cubes.split(only_watertight=False)) == 2  # trimesh's count
    path = write_mesh(cubes, tmp_path / "two_cubes.stl")
    part = slice_part(path, settings())
    assert part.com3 == pytest.approx((50.0, 0.0, 0.0), abs=1e-12)
    note = "2 separate bodies are planned as one rigid part (com of them all)"
    assert part.warnings == (note,)
    assert main(["plan", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["warnings"][0] == note
    assert main(["plan", str(path)]) == 0
    assert capsys.readouterr().out.splitlines()[1] == f"  warning: {note}"
    given = slice_part(path, settings(com_override={"two_cubes.stl": (0.0, 0.0, 0.0)}))
    assert given.warnings == ("2 separate bodies are planned as one rigid part",)
    one = slice_part(write_mesh(cubes.split()[0], tmp_path / "one.stl"), settings())
    assert one.warnings == ()


def test_lines_and_points_in_an_obj_are_ignored_with_a_warning(tmp_path: Path) -> None:
    cube = box((10.0, 10.0, 10.0), (0.0, 0.0, 0.0)).export(file_type="obj")
    extra = cube + "v 20 0 0\nv 30 0 0\nl 9 10\n  p 9\nl 9 10 9\n"
    path = tmp_path / "cube_with_a_sketch.obj"
    path.write_text(extra)
    part = slice_part(path, settings())
    assert "ignored 3 line and point elements ('l', 'p'): not triangle meshes" in part.warnings
    assert sum(p.area for p in part.polygons) == pytest.approx(100.0)
    plain = tmp_path / "cube.obj"
    plain.write_text(cube)
    assert not any("line and point" in w for w in slice_part(plain, settings()).warnings)
