"""What a glTF/GLB document asks of its reader, checked before trimesh reads it.

trimesh reads some valid glTF geometry wrongly and without a word: positions quantized
as normalized integers (``KHR_mesh_quantization``) come back unscaled, 32767 times too
large for shorts; triangle fans (mode 6) and line loops and strips (modes 2, 3) are
skipped; instanced meshes (``EXT_mesh_gpu_instancing``) are placed once; compressed
meshes it cannot decode come back as zeros; sparse accessors (core glTF) come back
without their sparse values. The glTF specification says a reader must
refuse a file that requires an extension it does not support, so this module refuses
every required extension except those that change no geometry, refuses geometry trimesh
would misread, and counts the line primitives it skips.
"""

from __future__ import annotations

import importlib.util
import json
import struct
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gripwatch.errors import PartError
from gripwatch.text import plural

__all__ = ["GltfNotes", "check_gltf_document"]

# Required extensions a mesh reader may ignore: they change materials, textures, lights,
# variants or metadata, never positions, indices or the node tree. KHR_mesh_quantization
# is read right except for normalized positions, refused below; Draco meshes are decoded
# when DracoPy is installed.
_HARMLESS_PREFIXES = (
    "KHR_materials_",
    "KHR_texture_",
    "EXT_texture_",
    "MSFT_texture_",
    "KHR_lights_",
    "EXT_lights_",
    "KHR_xmp",
)
_READ = {"KHR_mesh_quantization"}

_FAN, _LINE_LOOP, _LINE_STRIP = 6, 2, 3
_GLB_MAGIC = b"glTF"
_JSON_CHUNK = 0x4E4F534A


@dataclass(frozen=True, slots=True)
class GltfNotes:
    """What the check found that is worth a warning: primitives skipped as lines, and
    GPU instancing used but not required (each such mesh is then read once, at its node,
    as the specification's fallback)."""

    skipped_lines: int = 0
    instancing_fallback: bool = False

    def warnings(self) -> list[str]:
        out = []
        if self.skipped_lines:
            n = self.skipped_lines
            lines = plural(n, "glTF line loop or strip", "glTF line loops and strips")
            out.append(f"ignored {lines}: not triangle meshes")
        if self.instancing_fallback:
            out.append(
                "uses EXT_mesh_gpu_instancing without requiring it: each instanced mesh is "
                "read once, at its node, not at its instances"
            )
        return out


def _document(data: bytes, fmt: str) -> dict[str, Any] | None:
    """The JSON document of a .gltf or .glb, or None when it cannot be parsed (then
    trimesh's own reading reports the damage)."""
    try:
        if fmt == "glb":
            if data[:4] != _GLB_MAGIC or len(data) < 20:
                return None
            length, kind = struct.unpack_from("<II", data, 12)
            if kind != _JSON_CHUNK:
                return None
            text = data[20 : 20 + length]
        else:
            text = data
        doc = json.loads(text.decode("utf-8-sig"))
    except (ValueError, UnicodeDecodeError, struct.error):
        return None
    return doc if isinstance(doc, dict) else None


def _decodes_draco() -> bool:
    """Whether DracoPy, which trimesh decodes Draco meshes with, is installed."""
    return importlib.util.find_spec("DracoPy") is not None


def _unsupported(required: list[Any]) -> list[str]:
    read = _READ | ({"KHR_draco_mesh_compression"} if _decodes_draco() else set())
    return sorted(
        str(name)
        for name in required
        if not (str(name) in read or str(name).startswith(_HARMLESS_PREFIXES))
    )


def _primitives(doc: dict[str, Any]) -> list[dict[str, Any]]:
    meshes = doc.get("meshes")
    out: list[dict[str, Any]] = []
    for mesh in meshes if isinstance(meshes, list) else []:
        prims = mesh.get("primitives") if isinstance(mesh, dict) else None
        out.extend(p for p in (prims if isinstance(prims, list) else []) if isinstance(p, dict))
    return out


def _accessors(
    doc: dict[str, Any], prims: list[dict[str, Any]], *, indices: bool
) -> list[dict[str, Any]]:
    """The accessors of the primitives' positions, and of their indices too."""
    accessors = doc.get("accessors")
    if not isinstance(accessors, list):
        return []
    out: list[dict[str, Any]] = []
    for p in prims:
        attributes = p.get("attributes")
        wanted = [attributes.get("POSITION") if isinstance(attributes, dict) else None]
        if indices:
            wanted.append(p.get("indices"))
        for index in wanted:
            if isinstance(index, int) and 0 <= index < len(accessors):
                out.extend(a for a in accessors[index : index + 1] if isinstance(a, dict))
    return out


def check_gltf_document(path: str | Path, data: bytes, fmt: str) -> GltfNotes:
    """Refuse what would be misread; return what is worth a warning.

    Raises
    ------
    PartError (stage "load")
        A required extension that changes geometry, normalized integer positions, or
        triangle fans.
    """
    doc = _document(data, fmt)
    if doc is None:
        return GltfNotes()
    required = doc.get("extensionsRequired")
    unsupported = _unsupported(required if isinstance(required, list) else [])
    if unsupported:
        raise PartError(
            path,
            f"requires glTF extension {', '.join(unsupported)}, which cannot be read here: "
            "export without it (no mesh compression, no GPU instancing)",
            stage="load",
        )
    prims = _primitives(doc)
    normalized = sum(a.get("normalized") is True for a in _accessors(doc, prims, indices=False))
    if normalized:
        raise PartError(
            path,
            f"{plural(normalized, 'glTF primitive stores', 'glTF primitives store')} positions "
            "as normalized integers (KHR_mesh_quantization), which cannot be read here: "
            "export them as floats",
            stage="load",
        )
    # sparse accessors are core glTF, and trimesh reads them without their sparse values
    sparse = sum("sparse" in a for a in _accessors(doc, prims, indices=True))
    if sparse:
        raise PartError(
            path,
            f"{plural(sparse, 'position or index accessor is', 'position or index accessors are')}"
            " sparse, which cannot be read here: export them dense",
            stage="load",
        )
    modes = Counter(p.get("mode", 4) for p in prims)
    if modes[_FAN]:
        raise PartError(
            path,
            f"{plural(modes[_FAN], 'glTF primitive is', 'glTF primitives are')} drawn as "
            "triangle fans (mode 6), which cannot be read here: export triangles",
            stage="load",
        )
    used = doc.get("extensionsUsed")
    return GltfNotes(
        skipped_lines=modes[_LINE_LOOP] + modes[_LINE_STRIP],
        instancing_fallback=isinstance(used, list) and "EXT_mesh_gpu_instancing" in used,
    )
