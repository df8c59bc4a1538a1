"""Declared units: the factor from a file's own unit to ``part.units``, and its note.

Meshes (3MF, glTF, STEP) and GeoJSON slices declare units the same way, so they are
converted, refused and reported with the same words.
"""

from __future__ import annotations

import math
from pathlib import Path

import trimesh

from gripwatch.errors import PartError

__all__ = ["unit_scale", "conversion_note"]


def unit_scale(path: str | Path, declared: str, units: str, *, where: str = "") -> float:
    """The factor that turns lengths in ``declared`` into lengths in ``units``.

    Parameters
    ----------
    path : the part file (for messages)
    declared : the unit the file declares
    units : the unit to convert to (config ``part.units``, already validated)
    where : where the file declares it, for the message (" (properties.units)"), or ""

    Raises
    ------
    PartError (stage "load")
        For a unit trimesh's table cannot convert.
    """
    try:
        factor = trimesh.units.unit_conversion(declared, units)
    except Exception as exc:  # trimesh raises a bare ValueError/KeyError for unknown names
        raise PartError(
            path,
            f"declares units {declared!r}{where} that cannot be converted to {units!r}",
            stage="load",
        ) from exc
    return _tidied(float(factor))


def _tidied(factor: float) -> float:
    """1000.0, not 999.9999999999999: a factor within a few ulps of a 12-digit number is
    that number; any other (1/2.54 for cm to in) keeps every digit."""
    nice = float(f"{factor:.12g}")
    return nice if abs(nice - factor) <= 4 * math.ulp(factor) else factor


def conversion_note(declared: str, units: str, factor: float) -> str:
    """The warning a conversion gives: the usual reason a part looks 1000 times off."""
    return f"the file declares {declared}; converted to {units} (x{factor:g})"
