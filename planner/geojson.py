"""GeoJSON slices (docs/parts.md, "GeoJSON slices"): a Polygon or MultiPolygon Feature.

``properties`` may hold ``com`` (``[x, y]``) and ``units``. Parsing only: the caller reads
the file. ``units`` is returned as the file spells it and nothing is converted: to the
planner a unit is the label of the numbers it is given (see ``plan``'s ``units``).
gripwatch converts a slice's declared units to ``part.units`` when it loads a file.
"""

from __future__ import annotations

import math
from typing import Any

from shapely.geometry import MultiPolygon, Polygon

from planner.errors import InvalidGeometryError

__all__ = ["slice_from_geojson"]


def _ring(coords: Any, where: str) -> list[tuple[float, float]]:
    if not isinstance(coords, list) or not coords:
        raise InvalidGeometryError("a ring must be a non-empty list of [x, y] positions", where)
    out = []
    for i, pos in enumerate(coords):
        if (
            not isinstance(pos, list | tuple)
            or len(pos) < 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in pos[:2])
        ):
            raise InvalidGeometryError(f"position {i} is not [x, y]: {pos!r}", where)
        x, y = float(pos[0]), float(pos[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InvalidGeometryError(f"position {i} is not finite: {pos!r}", where)
        out.append((x, y))
    return out


def _polygon(rings: Any, where: str) -> Polygon:
    if not isinstance(rings, list) or not rings:
        raise InvalidGeometryError("a Polygon needs at least one ring", where)
    shell = _ring(rings[0], f"{where}, ring 0")
    holes = [_ring(r, f"{where}, ring {k}") for k, r in enumerate(rings[1:], start=1)]
    for k, ring in enumerate([shell, *holes]):
        if len(set(ring)) < 3:
            raise InvalidGeometryError(
                f"a ring needs at least 3 distinct vertices, got {len(set(ring))}",
                f"{where}, ring {k}",
            )
    return Polygon(shell, holes)


def slice_from_geojson(
    feature: Any,
) -> tuple[MultiPolygon, tuple[float, float] | None, str | None]:
    """Parse a GeoJSON Feature (or bare geometry) into polygons, com and units.

    Returns
    -------
    (MultiPolygon, com or None, units or None)

    Raises
    ------
    InvalidGeometryError
        for anything that is not a Polygon/MultiPolygon Feature with finite coordinates,
        or a ``com`` that is not two finite numbers.
    """
    if not isinstance(feature, dict):
        raise InvalidGeometryError(f"expected a GeoJSON object, got {type(feature).__name__}")
    kind = feature.get("type")
    props: dict[str, Any] = {}
    geometry: Any = feature
    if kind == "FeatureCollection":
        feats = feature.get("features")
        if not isinstance(feats, list) or len(feats) != 1:
            raise InvalidGeometryError("a FeatureCollection must hold exactly one Feature")
        return slice_from_geojson(feats[0])
    if kind == "Feature":
        geometry = feature.get("geometry")
        raw_props = feature.get("properties") or {}
        if not isinstance(raw_props, dict):
            raise InvalidGeometryError("properties must be an object")
        props = raw_props
        if not isinstance(geometry, dict):
            raise InvalidGeometryError("the Feature has no geometry")
    gtype = geometry.get("type")
    coords = geometry.get("coordinates")
    if gtype == "Polygon":
        polys = [_polygon(coords, "polygon 0")]
    elif gtype == "MultiPolygon":
        if not isinstance(coords, list) or not coords:
            raise InvalidGeometryError("a MultiPolygon needs at least one polygon")
        polys = [_polygon(c, f"polygon {i}") for i, c in enumerate(coords)]
    else:
        raise InvalidGeometryError(f"geometry must be a Polygon or MultiPolygon, got {gtype!r}")
    com = props.get("com")
    com_xy: tuple[float, float] | None = None
    if com is not None:
        ok = (
            isinstance(com, list | tuple)
            and len(com) == 2
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in com)
        )
        if not ok or not all(math.isfinite(float(v)) for v in com):
            raise InvalidGeometryError(f"com must be two finite numbers, got {com!r}")
        com_xy = (float(com[0]), float(com[1]))
    units = props.get("units")
    if units is not None and not isinstance(units, str):
        raise InvalidGeometryError(f"units must be a string, got {units!r}")
    return MultiPolygon(polys), com_xy, units
