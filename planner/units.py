"""Length units the planner knows, for turning ``delta`` into a torque in N·m."""

from __future__ import annotations

from planner.errors import InvalidParameterError

__all__ = ["METRES_PER_UNIT", "metres_per_unit", "STANDARD_GRAVITY"]

STANDARD_GRAVITY = 9.80665  # m/s^2

METRES_PER_UNIT: dict[str, float] = {
    "m": 1.0,
    "cm": 1e-2,
    "mm": 1e-3,
    "um": 1e-6,
    "in": 0.0254,
    "inch": 0.0254,
    "inches": 0.0254,
    "ft": 0.3048,
}


def metres_per_unit(units: str) -> float:
    """Metres in one ``units``; raises InvalidParameterError for an unknown unit."""
    try:
        return METRES_PER_UNIT[units.lower()]
    except KeyError:
        known = ", ".join(sorted(METRES_PER_UNIT))
        raise InvalidParameterError("units", units, f"must be one of {known}") from None
