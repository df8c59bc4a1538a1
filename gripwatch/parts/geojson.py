"""GeoJSON slices: a 2D part, read into polygons and a com in ``part.units``.

The planner parses the document (:func:`planner.slice_from_geojson`) and takes
``properties.units`` as it stands, as the label of the numbers it is given; it does no
file I/O and converts nothing. Converting belongs here, with the meshes' declared units,
so that a slice drawn in inches plans in ``part.units`` like an inch 3MF part does
(docs/parts.md, "GeoJSON slices").
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import shapely
from shapely.geometry import MultiPolygon

import planner
from gripwatch.config import PartSettings
from gripwatch.errors import GripwatchError, PartError
from gripwatch.parts.units import conversion_note, unit_scale

__all__ = ["GeoJsonSlice", "read_geojson_slice"]


@dataclass(frozen=True, slots=True)
class GeoJsonSlice:
    """A GeoJSON slice ready to plan.

    Attributes
    ----------
    polygons : the slice, plane coordinates in ``units``
    com : the com to plan with (plane coordinates in ``units``), or None for the area
        centroid
    com_source : "override" (``part.com_override``), "given" (``properties.com``) or
        "area_centroid"
    units : config ``part.units``: every length above is in it
    warnings : user-visible notes (a unit conversion, an unused override coordinate, a
        density that gives no mass)
    """

    polygons: MultiPolygon
    com: tuple[float, float] | None
    com_source: str
    units: str
    warnings: tuple[str, ...]


def _document(path: str | Path, data: bytes) -> Any:
    try:
        return json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PartError(path, f"not valid JSON: {exc}", stage="read") from exc


def _override(
    path: str | Path, settings: PartSettings, notes: list[str]
) -> tuple[float, float] | None:
    """The com ``part.com_override`` gives this file, in plane coordinates, or None.

    The override is a 3-vector for every part; a slice is the plane itself, so its x and
    y are the com and a z has nowhere to go. A z other than 0 is said, not refused: the
    user's com is used either way.
    """
    xyz = settings.com_override.get(Path(path).name)
    if xyz is None:
        return None
    x, y, z = xyz
    if z != 0.0:
        notes.append(
            f"part.com_override's third number ({z:g}) is not used: a GeoJSON slice is 2D, "
            f"its com is ({x:g}, {y:g})"
        )
    return (x, y)


def read_geojson_slice(path: str | Path, data: bytes, settings: PartSettings) -> GeoJsonSlice:
    """Parse the content of a GeoJSON file and convert its declared units.

    Parameters
    ----------
    path : the file (for messages)
    data : its content
    settings : ``part`` settings (``units``, ``com_override``, ``density``)

    Raises
    ------
    PartError
        "read" for text that is not JSON, "load" for units that cannot be converted,
        "plan" for a document the planner refuses (not a Polygon, a bad ring or com).
    """
    doc = _document(path, data)  # its own PartError, stage "read"
    try:
        polygons, com, declared = planner.slice_from_geojson(doc)
    except GripwatchError as exc:
        raise PartError(path, str(exc), stage="plan") from exc
    notes: list[str] = []
    if declared:  # an empty string declares nothing, as for meshes
        factor = unit_scale(path, declared, settings.units, where=" (properties.units)")
        if factor != 1.0:
            polygons = shapely.transform(polygons, lambda xy: xy * factor)
            com = None if com is None else (com[0] * factor, com[1] * factor)
            notes.append(conversion_note(declared, settings.units, factor))
    source = "given" if com is not None else "area_centroid"
    # in part.units like the converted slice, and it wins over properties.com, as it wins
    # over a mesh's own com
    override = _override(path, settings, notes)
    if override is not None:
        com, source = override, "override"
    if settings.density > 0:  # a mesh says so when its volume is unknown; a slice has none
        notes.append("no mass: a GeoJSON slice has no volume, so part.density is unused")
    return GeoJsonSlice(polygons, com, source, settings.units, tuple(notes))
