"""Planner parameters (docs/grip-model.md) in one frozen, validated object."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Literal

from planner.errors import InvalidParameterError, OpeningsClashError

__all__ = ["PlanParams", "RankBy", "Mode", "MAX_ALPHA_RAD", "MU_CAP"]

# The friction half-angle of mu = 100 (89.43 degrees) caps every cone. A cone within
# 1e-3 rad of a half-plane (mu >= 1e3) holds axes that run within the touching slack of
# the contact's own edge, and the planner's slacks, made for positions, then decide them:
# a pair with no axis in its cones was said blocked or out of the stroke, and from
# mu ~ 1e6 a box had expand "grips" of width 0 at its corners (delta NaN). atan rounds to
# pi/2 itself from mu ~ 1e16 on. Up to 100 the planner agrees with the exhaustive
# search; no contact a gripper holds by friction has a larger mu, and the grips a larger
# cone adds axes within 0.57 degrees of sliding along a face.
MU_CAP = 100.0
MAX_ALPHA_RAD = math.atan(MU_CAP)

RankBy = Literal["friction", "torque"]
Mode = Literal["squeeze", "expand", "both"]


def _finite(name: str, value: float, *, allow_inf: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidParameterError(name, value, "must be a number")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise InvalidParameterError(name, value, "must be a finite number")
    return v


@dataclass(frozen=True, slots=True)
class PlanParams:
    """Every parameter of one plan.

    Parameters
    ----------
    mu : friction coefficient, >= 0; the friction half-angle is ``alpha = atan(mu)``.
    epsilon : stay-out radius around every corner, >= 0, in the part's length units.
    max_opening : jaw stroke: the largest allowed ``|q - p|`` (may be ``inf``).
    min_opening : the smallest allowed ``|q - p|``, ``0 <= min_opening <= max_opening``.
    corner_angle_deg : convex vertices turning at least this much are corners, in [0, 180).
    rank_by : ``"friction"`` or ``"torque"``.
    mode : ``"squeeze"``, ``"expand"`` or ``"both"``.
    collinear_tol : adjacent edges turning less than this (radians) are merged.

    Raises
    ------
    InvalidParameterError
        For any value outside its domain; nothing is clamped.
    """

    mu: float = 0.5
    epsilon: float = 0.5
    max_opening: float = 150.0
    min_opening: float = 0.0
    corner_angle_deg: float = 20.0
    rank_by: RankBy = "friction"
    mode: Mode = "squeeze"
    collinear_tol: float = 1e-9

    def __post_init__(self) -> None:
        for name in ("mu", "epsilon", "min_opening", "corner_angle_deg", "collinear_tol"):
            v = _finite(name, getattr(self, name))
            if v < 0:
                raise InvalidParameterError(name, getattr(self, name), "must be >= 0")
        max_opening = _finite("max_opening", self.max_opening, allow_inf=True)
        if max_opening <= 0:
            raise InvalidParameterError("max_opening", self.max_opening, "must be > 0")
        if self.min_opening > max_opening:
            raise OpeningsClashError(self.min_opening, max_opening)
        if self.corner_angle_deg >= 180:
            raise InvalidParameterError(
                "corner_angle_deg", self.corner_angle_deg, "must be below 180"
            )
        if self.rank_by not in ("friction", "torque"):
            raise InvalidParameterError("rank_by", self.rank_by, 'must be "friction" or "torque"')
        if self.mode not in ("squeeze", "expand", "both"):
            raise InvalidParameterError("mode", self.mode, 'must be "squeeze", "expand" or "both"')

    @property
    def alpha_rad(self) -> float:
        """Friction half-angle ``atan(mu)`` in radians, at most ``MAX_ALPHA_RAD``."""
        return min(math.atan(self.mu), MAX_ALPHA_RAD)

    def to_json(self) -> dict[str, Any]:
        """The parameters as a JSON-ready dict (``params`` of docs/result-format.md).

        An unlimited ``max_opening`` (``inf``) is written as null: JSON has no infinity.
        """
        out = asdict(self)
        if math.isinf(self.max_opening):
            out["max_opening"] = None
        return out
