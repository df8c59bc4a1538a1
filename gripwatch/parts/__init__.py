"""Parts from CAD exports: read a mesh file, find its center of mass, slice it there.

The one entry point is :func:`slice_part`; see ``docs/parts.md`` for what it does with
formats, units, several bodies, open meshes and the slicing plane. GeoJSON slices, 2D
parts with no mesh, are read by :func:`gripwatch.parts.geojson.read_geojson_slice`.
"""

from __future__ import annotations

from gripwatch.parts.part import SlicedPart, slice_part

__all__ = ["SlicedPart", "slice_part"]
