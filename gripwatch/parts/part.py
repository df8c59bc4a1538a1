"""``slice_part``: a part file in, its slice through the center of mass out."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely

from gripwatch.config import PartSettings
from gripwatch.parts.com import center_of_mass
from gripwatch.parts.files import check_signature, format_of, read_part_file
from gripwatch.parts.loading import load_mesh
from gripwatch.parts.slicing import slice_mesh

__all__ = ["SlicedPart", "slice_part"]


@dataclass(frozen=True, slots=True)
class SlicedPart:
    """A part file, its center of mass and its slice.

    Attributes
    ----------
    name : file stem
    path : absolute path
    format : "stl", "obj", "ply", "off", "glb", "gltf", "3mf" or "step"
    units : units of every length below (config ``part.units``)
    vertices : (n, 3) float64, the mesh that was sliced, part coordinates
    faces : (m, 3) int64
    com3 : com, part coordinates
    com_source : "mass_properties" | "repaired" | "surface_centroid" | "override"
    mass_kg : density * volume when density > 0 and the volume is trustworthy, else None
    polygons : the slice in plane coordinates: valid, disjoint, with holes and islands,
        rings oriented either way
    com2 : com in plane coordinates
    part_from_plane : (4, 4) float64, plane (x, y, 0, 1) -> part coordinates
    up_axis : "x" | "y" | "z"
    simplify_tolerance : Douglas-Peucker tolerance applied to the slice (0 = none)
    warnings : what a user must know (fallback com, repairs, dropped segments, ...)
    """

    name: str
    path: str
    format: str
    units: str
    vertices: np.ndarray
    faces: np.ndarray
    com3: tuple[float, float, float]
    com_source: str
    mass_kg: float | None
    polygons: tuple[shapely.Polygon, ...]
    com2: tuple[float, float]
    part_from_plane: np.ndarray
    up_axis: str
    simplify_tolerance: float
    warnings: tuple[str, ...]


def _bodies_note(bodies: int, com_source: str, united: bool) -> list[str]:
    """A file is one part however many bodies it holds (docs/parts.md); a user must know
    when they are not connected, since a grip may then hold two of them across empty
    space, and the com is that of them all. Bodies that overlap are not separate: their
    own note says so."""
    if bodies < 2:
        return []
    com = "" if com_source == "override" else " (com of them all)"
    kind = "bodies, some of them overlapping," if united else "separate bodies"
    return [f"{bodies} {kind} are planned as one rigid part{com}"]


def slice_part(
    path: str | Path, settings: PartSettings, *, data: bytes | None = None
) -> SlicedPart:
    """Read a part file, find its center of mass and slice it there normal to ``up_axis``.

    Parameters
    ----------
    path : the part file; its extension names the format
    settings : ``part`` settings (up_axis, units, density, simplify_tolerance,
        max_file_mb, com_override keyed by file name); validated when they were made
    data : the file's content when the caller has read it already (it is not read again)

    Returns
    -------
    SlicedPart

    Raises
    ------
    PartError
        With ``stage`` "read" (missing, unreadable, empty, too big, unknown extension),
        "load" (not a valid file of its format, no triangles, NaN coordinates),
        "com" (flat mesh without volume) or "slice" (empty or degenerate slice).
    """
    fmt = format_of(path)
    content = read_part_file(path, max_file_mb=settings.max_file_mb, data=data)
    flavour = check_signature(path, content, fmt)
    loaded = load_mesh(path, content, fmt, units=settings.units, binary_stl=flavour == "stl-binary")
    override = settings.com_override.get(Path(path).name)
    mass = center_of_mass(path, loaded.vertices, loaded.faces, override=override)
    cut = slice_mesh(
        path,
        mass.vertices,
        mass.faces,
        com3=mass.com3,
        up_axis=settings.up_axis,
        closed=mass.closed,
        simplify_tolerance=settings.simplify_tolerance,
        united=mass.united,
    )
    notes = [*loaded.warnings, *_bodies_note(mass.bodies, mass.source, mass.united), *mass.warnings]
    notes += cut.warnings
    mass_kg = None
    if settings.density > 0:
        if mass.volume is None:
            notes.append("no mass: the part's volume is not reliable, so part.density is unused")
        else:
            mass_kg = settings.density * mass.volume
    return SlicedPart(
        name=Path(path).stem,
        path=str(Path(path).absolute()),
        format=fmt,
        units=settings.units,
        vertices=mass.vertices,
        faces=mass.faces,
        com3=(float(mass.com3[0]), float(mass.com3[1]), float(mass.com3[2])),
        com_source=mass.source,
        mass_kg=mass_kg,
        polygons=cut.polygons,
        com2=cut.com2,
        part_from_plane=cut.part_from_plane,
        up_axis=settings.up_axis,
        simplify_tolerance=cut.simplify_tolerance,
        warnings=tuple(notes),
    )
