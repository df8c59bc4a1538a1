"""Read a part file into one triangle mesh in the configured units.

* Every format is read by trimesh (cascadio for STEP, lxml for 3MF) without its
  post-processing, so nothing is merged or dropped behind gripwatch's back; binary STL,
  a fixed record layout, is read directly with numpy (several times faster on a
  million faces).
* A file with several bodies, objects, meshes or instances is one part: every mesh
  instance of the file's scene is placed by its scene transform and all are
  concatenated into one mesh. Bodies that touch or overlap are kept as they are; the
  slice unites them (see :mod:`gripwatch.parts.regions`), and so does the com where
  they overlap (:mod:`gripwatch.parts.overlap`). Bodies that are not connected
  are planned as one rigid part with a warning (:mod:`gripwatch.parts.part`). Lines and
  point clouds in the file are ignored with a warning.
* Units: a file that declares its units is converted to ``settings.units``: 3MF (its
  ``unit`` attribute, millimetres by the 3MF specification when absent), glTF/GLB
  (metres by the glTF specification, unless the mesh's ``extras.units`` says
  otherwise), STEP (cascadio hands over metres, whatever the STEP file's own unit).
  STL, OBJ, PLY and OFF carry no units and are taken to be in ``settings.units``.
* Corners repeated per face or per normal are merged (see
  :func:`~gripwatch.parts.topology.merge_vertices`) on a grid of 2**21 points per axis
  of the bounding box, so copies of one point and rounding noise merge, features do not.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np
import trimesh
from numpy.typing import NDArray

from gripwatch.errors import PartError
from gripwatch.parts.gltf_document import check_gltf_document
from gripwatch.parts.topology import (
    diagonal,
    drop_degenerate_faces,
    drop_unreferenced_vertices,
    merge_vertices,
)
from gripwatch.parts.units import conversion_note, unit_scale
from gripwatch.text import plural

__all__ = ["LoadedMesh", "load_mesh"]


@dataclass(frozen=True, slots=True)
class LoadedMesh:
    """One part as a merged triangle mesh.

    Attributes
    ----------
    vertices : (n, 3) float64, part coordinates in the requested units
    faces : (m, 3) int64, no face repeats a vertex
    declared_units : the units the file declared (one per distinct name), or ()
    instances : number of mesh instances concatenated
    warnings : user-visible notes (unit conversion, ignored geometry)
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    declared_units: tuple[str, ...]
    instances: int
    warnings: tuple[str, ...]


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    line = text[0] if text else type(exc).__name__
    return line if len(line) <= 160 else line[:157] + "..."


@contextlib.contextmanager
def _native_output_captured() -> Iterator[IO[bytes]]:
    """Send what native code writes to file descriptors 1 and 2 into a temporary file.

    OpenCASCADE prints its parse errors straight to the process's stdout; a refused file
    must give one line, so the conversion runs with both descriptors redirected. Parts
    are sliced one per process or thread at a time, so nothing else is silenced.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    saved = (os.dup(1), os.dup(2))
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            yield sink
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def _native_error(sink: IO[bytes]) -> str:
    """The first error line OpenCASCADE printed, without colour codes ("" if none)."""
    sink.seek(0)
    text = re.sub(r"\x1b\[[0-9;]*m", "", sink.read().decode("utf-8", "replace"))
    for line in text.splitlines():
        line = line.strip(" *")
        if "ERR" in line or line.startswith("Error"):
            return line if len(line) <= 160 else line[:157] + "..."
    return ""


def _scene(path: str | Path, data: bytes, fmt: str) -> trimesh.Scene:
    resolver = trimesh.resolvers.FilePathResolver(str(path))
    native = _native_output_captured() if fmt == "step" else contextlib.nullcontext(None)
    with native as sink:
        try:
            # trimesh's own warnings (numpy on odd input, deprecations) are not the user's
            # concern: every outcome that matters is checked below
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return trimesh.load_scene(
                    io.BytesIO(data), file_type=fmt, resolver=resolver, process=False
                )
        except PartError:
            raise
        except Exception as exc:  # a third-party parser may raise anything on a bad file
            if sink is None:
                why = _first_line(exc)
            else:  # cascadio reports a failure only by not writing its output file
                detail = _native_error(sink)
                why = "OpenCASCADE could not convert it" + (f" ({detail})" if detail else "")
            problem = f"cannot be read as {fmt.upper()}: {why}"
            # trimesh's OFF reader splits faces of more than 4 corners only when every face
            # has as many; mixed with others, it fails with a numpy message about a ufunc
            polygons = _off_polygon_faces(data) if fmt == "off" and "ufunc" in why else 0
            if polygons:
                problem = (
                    f"cannot be read as OFF: {plural(polygons, 'face has', 'faces have')} "
                    "more than 4 corners among faces of other sizes, which the OFF reader "
                    "does not split: export triangles"
                )
            raise PartError(path, problem, stage="load") from exc


def _off_polygon_faces(data: bytes) -> int:
    """How many faces of an OFF file have more than 4 corners (0 when it cannot tell)."""
    try:
        lines = [ln.split(b"#")[0].split() for ln in data.splitlines()]
        words = [w for w in lines if w]
        head = 1 if words[0][0].upper().endswith(b"OFF") and len(words[0]) == 1 else 0
        counts = words[head][1:] if head == 0 else words[head]
        n_vertices, n_faces = int(counts[0]), int(counts[1])
        first = head + 1 + n_vertices
        return sum(int(w[0]) > 4 for w in words[first : first + n_faces])
    except (IndexError, ValueError):
        return 0


_OBJ_LINES_POINTS = re.compile(rb"^[ \t]*[lp][ \t]", re.MULTILINE)
_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attr", "<u2")])


def _binary_stl(data: bytes) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Corners and faces of a binary STL whose size matches its header (already checked)."""
    corners = np.frombuffer(data, dtype=_STL_RECORD, offset=84)["corners"]
    vertices = corners.reshape(-1, 3).astype(np.float64)
    return vertices, np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)


def load_mesh(
    path: str | Path, data: bytes, fmt: str, *, units: str, binary_stl: bool = False
) -> LoadedMesh:
    """Parse ``data`` (the content of ``path``) as ``fmt`` into one merged mesh.

    Parameters
    ----------
    path : the part file (for messages and for glTF's external buffers)
    data : the file content
    fmt : trimesh file type ("stl", "obj", "ply", "off", "glb", "gltf", "3mf", "step")
    units : the units to return coordinates in (config ``part.units``)
    binary_stl : ``data`` is a binary STL whose size matches its header

    Returns
    -------
    LoadedMesh

    Raises
    ------
    PartError (stage "load")
        Unparseable content, no triangles, non-finite coordinates, unknown units.
    """
    if binary_stl:
        vertices, faces = _binary_stl(data)
        if len(faces) == 0:
            raise PartError(path, "contains no triangles", stage="load")
        _check_finite(path, vertices)
        return _merged(path, vertices, faces, set(), 1, units, [])
    # checked before trimesh reads it: trimesh misreads some valid glTF without a word
    gltf = check_gltf_document(path, data, fmt) if fmt in ("gltf", "glb") else None
    scene = _scene(path, data, fmt)
    chunks_v: list[NDArray[np.float64]] = []
    chunks_f: list[NDArray[np.int64]] = []
    declared: set[str] = set()
    notes: list[str] = []
    ignored = 0
    offset = 0
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geometry = scene.geometry.get(name)
        if not isinstance(geometry, trimesh.Trimesh):
            ignored += 1
            continue
        if len(geometry.faces) == 0:
            continue
        v = np.asarray(geometry.vertices, dtype=np.float64)
        f = np.asarray(geometry.faces, dtype=np.int64)
        if f.min() < 0 or f.max() >= len(v):
            raise PartError(path, "a face refers to a vertex that does not exist", stage="load")
        v = v @ transform[:3, :3].T + transform[:3, 3]
        if np.linalg.det(transform[:3, :3]) < 0:  # a mirrored instance: keep faces outward
            f = f[:, ::-1]
        if geometry.units:
            declared.add(str(geometry.units))
            v = v * unit_scale(path, str(geometry.units), units)
        chunks_v.append(v)
        chunks_f.append(f + offset)
        offset += len(v)
    if ignored:
        notes.append(f"ignored {ignored} geometries that are not triangle meshes (lines, points)")
    if gltf is not None:
        notes.extend(gltf.warnings())
    if fmt == "obj":  # trimesh drops an OBJ's line and point elements without a word
        elements = len(_OBJ_LINES_POINTS.findall(data))
        if elements:
            notes.append(
                f"ignored {elements} line and point elements ('l', 'p'): not triangle meshes"
            )
    if not chunks_f:
        raise PartError(path, "contains no triangles", stage="load")
    vertices = np.concatenate(chunks_v)
    faces = np.concatenate(chunks_f)
    _check_finite(path, vertices)
    return _merged(path, vertices, faces, declared, len(chunks_f), units, notes)


# The largest vertex coordinate loaded, in the file's units. The mass properties take
# fourth powers of coordinates: from about 1e77 they overflowed, with numpy warnings, and
# the part was refused as "the plane does not cut the part". 1e30 leaves room for any unit
# conversion, and no part in any unit comes near it.
MAX_VERTEX_COORDINATE = 1e30


def _check_finite(path: str | Path, vertices: NDArray[np.float64]) -> None:
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise PartError(
            path,
            f"{int(bad.sum())} of {len(vertices)} vertices have NaN or infinite coordinates",
            stage="load",
        )
    far = (np.abs(vertices) > MAX_VERTEX_COORDINATE).any(axis=1)
    if far.any():
        raise PartError(
            path,
            f"{int(far.sum())} of {len(vertices)} vertices have coordinates beyond "
            f"±{MAX_VERTEX_COORDINATE:g} (its mass properties would overflow)",
            stage="load",
        )


def _merged(
    path: str | Path,
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    declared: set[str],
    instances: int,
    units: str,
    notes: list[str],
) -> LoadedMesh:
    diag = diagonal(vertices)
    if diag == 0.0:
        raise PartError(path, "all vertices are at one point: the part has no size", stage="load")
    merged_v, merged_f = merge_vertices(vertices, faces)
    kept_f = drop_degenerate_faces(merged_f)
    if len(kept_f) == 0:
        raise PartError(path, "contains no triangles with three distinct corners", stage="load")
    # triangles whose corners merged into fewer than three are zero-area slivers: dropping
    # them changes neither volume, com nor slice, so it is not worth a warning
    merged_v, kept_f = drop_unreferenced_vertices(merged_v, kept_f)
    for name in sorted(declared):
        factor = unit_scale(path, name, units)
        if factor != 1.0:
            notes.append(conversion_note(name, units, factor))
    return LoadedMesh(
        vertices=merged_v,
        faces=kept_f,
        declared_units=tuple(sorted(declared)),
        instances=instances,
        warnings=tuple(notes),
    )
