"""Every ranked grip of a revision as typed columns, so the recording holds all of them.

The views draw the top N; ``/<part>/grips`` holds one row per revision whose columns are
arrays indexed by rank order (``rank[i]``, ``p[i]``, ``mu_required[i]``, ...). Columns are
typed explicitly so a revision without grips logs empty arrays (and clears the previous
revision's values) instead of being dropped as untyped.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pyarrow as pa  # type: ignore[import-untyped]

from gripwatch.drawing import ResultFormatError
from gripwatch.rerun_env import rr

__all__ = ["GRIP_COLUMNS", "grips_values", "plan_values"]

_F64 = pa.float64()
GRIP_COLUMNS: dict[str, pa.DataType] = {
    "rank": pa.int64(),
    "p": pa.list_(_F64, 2),
    "q": pa.list_(_F64, 2),
    "p3": pa.list_(_F64, 3),  # null for 2D parts
    "q3": pa.list_(_F64, 3),
    "features": pa.list_(pa.string(), 2),
    "mode": pa.string(),
    "objective": pa.string(),
    "perturbed": pa.bool_(),
    "theta_deg": _F64,
    "phi_deg": _F64,
    "friction_use": _F64,
    "mu_required": _F64,
    "delta": _F64,
    "torque": _F64,  # null without a mass
    "width": _F64,
}


def grips_values(result: Mapping[str, Any]) -> rr.AnyValues:
    """All ranked grips of ``result`` as one row of typed array columns.

    Raises
    ------
    ResultFormatError
        when a grip value does not fit its column (e.g. ``p`` with three numbers).
    """
    grips = list(result.get("grips", []))
    columns: dict[str, pa.Array] = {}
    for key, dtype in GRIP_COLUMNS.items():
        values = [g.get(key) for g in grips]
        try:
            columns[key] = pa.array(values, type=dtype)
        except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, ValueError) as exc:
            raise ResultFormatError(f"grips[].{key}", f"does not fit {dtype}: {exc}") from exc
    return rr.AnyValues(**columns)


def plan_values(result: Mapping[str, Any]) -> rr.AnyValues:
    """Headline facts of the plan (one value each): grippable, counts, units, file."""
    counts = result.get("counts") or {}
    part = result.get("part") or {}

    def count(key: str) -> pa.Array:
        value = counts.get(key)
        return pa.array([value if isinstance(value, int) else None], type=pa.int64())

    def text(value: Any) -> pa.Array:
        return pa.array([None if value is None else str(value)], type=pa.string())

    return rr.AnyValues(
        grippable=pa.array([bool(result.get("grippable", bool(result.get("grips"))))]),
        grips=pa.array([len(result.get("grips", []))], type=pa.int64()),
        pairs_total=count("pairs_total"),
        pairs_friction_ok=count("pairs_friction_ok"),
        units=text(result.get("units")),
        schema_version=text(result.get("schema_version")),
        path=text(part.get("path")),
        sha256=text(part.get("sha256")),
    )
