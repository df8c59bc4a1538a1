"""Numbers as people read them: rounding noise far below the part's size shows as 0.

An axis through the com computes as 1e-16 off it, a com on a symmetry axis as 4e-18;
the JSON keeps those values exactly as computed, the text a person reads says 0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["NOISE_REL", "part_scale", "tidy", "tidy_point"]

NOISE_REL = 1e-12  # below this fraction of the scale (and of 1) a value is rounding noise


def tidy(value: float, scale: float = 1.0) -> float:
    """``value``, or 0.0 when it is rounding noise next to ``scale`` (and to 1)."""
    return 0.0 if abs(value) < NOISE_REL * max(abs(scale), 1.0) else value


def tidy_point(point: Sequence[float], scale: float) -> list[float]:
    """Each coordinate of ``point`` tidied against ``scale``."""
    return [tidy(float(c), scale) for c in point]


def part_scale(result: Mapping[str, Any]) -> float:
    """The largest absolute coordinate of a plan result's slice (1.0 without rings)."""
    rings = (result.get("slice") or {}).get("rings") or []
    biggest = [abs(float(c)) for ring in rings for point in ring["points"] for c in point]
    return max(biggest, default=1.0) or 1.0
