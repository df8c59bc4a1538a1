"""glTF geometry that trimesh would misread is refused, or warned about, by the document
check; the same box written plainly is read with its true size (the control)."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh

from gripwatch import plan_file
from gripwatch.cli import main
from gripwatch.errors import PartError

SIDE_M = 0.02  # a 20 mm cube, in the glTF's metres


def _box_gltf(*, quantized: bool = False, cap_mode: int | None = None) -> dict[str, Any]:
    """A 20 mm cube as one triangle primitive; ``quantized``: positions as normalized
    shorts with the node's scale putting them back; ``cap_mode``: the top two triangles
    moved into a primitive of their own drawn in that mode."""
    box = trimesh.creation.box(extents=(SIDE_M,) * 3)
    faces = np.asarray(box.faces, dtype=np.uint32)
    top = np.flatnonzero(np.isclose(box.triangles_center[:, 2], SIDE_M / 2))
    rest = np.setdiff1d(np.arange(len(faces)), top) if cap_mode is not None else np.arange(12)
    node: dict[str, Any] = {"mesh": 0}
    if quantized:
        q = np.zeros((len(box.vertices), 4), np.int16)
        q[:, :3] = np.round(box.vertices / (SIDE_M / 2) * 32767)
        positions, stride, ctype = q.tobytes(), 8, 5122
        node["scale"] = [SIDE_M / 2] * 3
        lo, hi = [-32767] * 3, [32767] * 3
    else:
        v = np.asarray(box.vertices, np.float32)
        positions, stride, ctype = v.tobytes(), 12, 5126
        lo, hi = v.min(axis=0).tolist(), v.max(axis=0).tolist()
    blob = positions
    accessors: list[dict[str, Any]] = [
        {"bufferView": 0, "componentType": ctype, "count": len(box.vertices), "type": "VEC3",
         "min": lo, "max": hi, **({"normalized": True} if quantized else {})}]
    views: list[dict[str, Any]] = [
        {"buffer": 0, "byteOffset": 0, "byteLength": len(positions), "byteStride": stride}]
    prims = []
    groups = [(rest, 4)] + ([] if cap_mode is None else [(top, cap_mode)])
    for faces_in, mode in groups:
        index = faces[faces_in].ravel()
        if mode == 3:  # a line strip through the cap's corners
            index = np.unique(index)
        data = index.tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
        accessors.append({"bufferView": len(views) - 1, "componentType": 5125,
                          "count": len(index), "type": "SCALAR"})
        prims.append({"attributes": {"POSITION": 0}, "indices": len(accessors) - 1,
                      "mode": mode})
        blob += data
    uri = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    return {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [node],
        "meshes": [{"primitives": prims}], "accessors": accessors, "bufferViews": views,
        "buffers": [{"byteLength": len(blob), "uri": uri}],
    }


def _write(tmp_path: Path, doc: dict[str, Any], name: str = "box.gltf") -> Path:
    path = tmp_path / name
    text = json.dumps(doc).encode()
    if name.endswith(".glb"):  # the same document in a GLB container (JSON chunk only)
        text += b" " * (-len(text) % 4)
        body = struct.pack("<II", len(text), 0x4E4F534A) + text
        path.write_bytes(b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body)
    else:
        path.write_bytes(text)
    return path


@pytest.mark.parametrize("name", ["box.gltf", "box.glb"])
def test_a_plain_box_is_read_at_its_size(tmp_path: Path, name: str) -> None:
    result = plan_file(_write(tmp_path, _box_gltf(), name))
    assert result["slice"]["area"] == pytest.approx(400.0, rel=1e-6)
    assert result["part"]["com_source"] == "mass_properties"


def test_a_required_extension_that_changes_no_geometry_is_read(tmp_path: Path) -> None:
    doc = _box_gltf()
    doc["extensionsUsed"] = doc["extensionsRequired"] = ["KHR_materials_unlit"]
    assert plan_file(_write(tmp_path, doc))["slice"]["area"] == pytest.approx(400.0, rel=1e-6)


@pytest.mark.parametrize("name", ["box.gltf", "box.glb"])
@pytest.mark.parametrize(
    "extension", ["KHR_draco_mesh_compression", "EXT_meshopt_compression",
                  "EXT_mesh_gpu_instancing"])
def test_a_required_extension_that_would_be_misread_is_refused(
    tmp_path: Path, name: str, extension: str
) -> None:
    doc = _box_gltf()
    doc["extensionsUsed"] = doc["extensionsRequired"] = [extension, "KHR_materials_unlit"]
    with pytest.raises(PartError) as err:
        plan_file(_write(tmp_path, doc, name))
    assert err.value.problem == (
        f"requires glTF extension {extension}, which cannot be read here: "
        "export without it (no mesh compression, no GPU instancing)")


def test_normalized_integer_positions_are_refused_not_read_32767_times_too_large(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = _box_gltf(quantized=True)
    doc["extensionsUsed"] = doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    path = _write(tmp_path, doc)
    assert main(["plan", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == (
        f"gripwatch: {path}: 1 glTF primitive stores positions as normalized integers "
        "(KHR_mesh_quantization), which cannot be read here: export them as floats\n")


def test_triangle_fans_are_refused(tmp_path: Path) -> None:
    with pytest.raises(PartError, match=r"1 glTF primitive is drawn as triangle fans"):
        plan_file(_write(tmp_path, _box_gltf(cap_mode=6)))


def test_line_strips_are_said_ignored(tmp_path: Path) -> None:
    doc = _box_gltf()
    doc["meshes"][0]["primitives"].append({"attributes": {"POSITION": 0}, "mode": 3})
    result = plan_file(_write(tmp_path, doc))
    assert "ignored 1 glTF line loop or strip: not triangle meshes" in result["warnings"]
    assert result["slice"]["area"] == pytest.approx(400.0, rel=1e-6)


def test_instancing_used_but_not_required_is_read_once_with_a_warning(tmp_path: Path) -> None:
    doc = _box_gltf()
    doc["extensionsUsed"] = ["EXT_mesh_gpu_instancing"]
    result = plan_file(_write(tmp_path, doc))
    assert result["slice"]["area"] == pytest.approx(400.0, rel=1e-6)
    assert ("uses EXT_mesh_gpu_instancing without requiring it: each instanced mesh is read "
            "once, at its node, not at its instances") in result["warnings"]


def test_sparse_positions_are_refused_not_read_without_their_sparse_values(
    tmp_path: Path,
) -> None:
    # the sparse values lift the top four corners to z = 0.03: trimesh read the dense
    # base only, a box half as tall, without a word
    doc = _box_gltf()
    box = trimesh.creation.box(extents=(SIDE_M,) * 3)
    top = np.flatnonzero(np.isclose(box.vertices[:, 2], SIDE_M / 2)).astype(np.uint32)
    lifted = np.asarray(box.vertices[top], np.float32)
    lifted[:, 2] = 0.03
    blob = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
    extra = top.tobytes() + lifted.tobytes()
    doc["bufferViews"] += [
        {"buffer": 0, "byteOffset": len(blob), "byteLength": len(top) * 4},
        {"buffer": 0, "byteOffset": len(blob) + len(top) * 4, "byteLength": lifted.nbytes}]
    blob += extra
    doc["buffers"][0] = {"byteLength": len(blob), "uri": "data:application/octet-stream;"
                         "base64," + base64.b64encode(blob).decode()}
    views = len(doc["bufferViews"])
    doc["accessors"][0]["sparse"] = {
        "count": len(top), "indices": {"bufferView": views - 2, "componentType": 5125},
        "values": {"bufferView": views - 1}}
    doc["accessors"][0]["max"][2] = 0.03
    with pytest.raises(PartError) as err:
        plan_file(_write(tmp_path, doc))
    assert err.value.problem == ("1 position or index accessor is sparse, which cannot be "
                                 "read here: export them dense")


def test_two_primitives_of_fans_are_said_in_the_plural(tmp_path: Path) -> None:
    doc = _box_gltf(cap_mode=6)
    doc["meshes"][0]["primitives"].append(dict(doc["meshes"][0]["primitives"][1]))
    with pytest.raises(PartError) as err:
        plan_file(_write(tmp_path, doc))
    assert err.value.problem == ("2 glTF primitives are drawn as triangle fans (mode 6), "
                                 "which cannot be read here: export triangles")
