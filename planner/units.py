"""Length units the planner knows, for turning ``delta`` into a torque in N·m."""

from __future__ import annotations

from planner.errors import InvalidParameterError

__all__ = ["METRES_PER_UNIT", "PLURAL_OF", "metres_per_unit", "STANDARD_GRAVITY"]

STANDARD_GRAVITY = 9.80665  # m/s^2

_SINGULAR: dict[str, float] = {
    "angstrom": 1e-10,
    "nanometer": 1e-9,
    "micron": 1e-6,
    "millimeter": 1e-3,
    "centimeter": 1e-2,
    "decimeter": 0.1,
    "meter": 1.0,
    "decameter": 10.0,
    "hectometer": 100.0,
    "kilometer": 1000.0,
    "microinch": 2.54e-8,
    "mil": 2.54e-5,
    "inch": 0.0254,
    "foot": 0.3048,
    "yard": 0.9144,
    "mile": 1609.344,
}
_IRREGULAR = {"inch": "inches", "foot": "feet", "microinch": "microinches"}
# the named units and their plurals, as gripwatch's ``part.units`` accepts them
PLURAL_OF: dict[str, str] = {name: _IRREGULAR.get(name, name + "s") for name in _SINGULAR}

# every unit a part's length may be given in (gripwatch's ``part.units``), exactly: a
# torque in N·m needs the metres of one unit
METRES_PER_UNIT: dict[str, float] = {
    "m": 1.0,
    "cm": 1e-2,
    "mm": 1e-3,
    "um": 1e-6,
    "in": 0.0254,
    "ft": 0.3048,
    **_SINGULAR,
    **{PLURAL_OF[name]: metres for name, metres in _SINGULAR.items()},
}


def metres_per_unit(units: str) -> float:
    """Metres in one ``units``; raises InvalidParameterError for an unknown unit."""
    try:
        return METRES_PER_UNIT[units.strip().lower()]
    except KeyError:
        known = ", ".join(sorted(METRES_PER_UNIT))
        raise InvalidParameterError("units", units, f"must be one of {known}") from None
