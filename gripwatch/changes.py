"""What changed between two revisions of a part: the design feedback a reviewer reads.

Pure functions over two plan results (docs/result-format.md). Used by the terminal view,
the rerun summary and ``gripwatch history``, so all three say the same thing.

Two grips are "the same grip" across revisions when their contacts lie within
``match_tol`` of each other (in either order). ``match_tol`` is ``max(2 * epsilon,
1 % of the slice's bounding-box diagonal)``: a flat nudged by a fraction of a millimetre
keeps its grip, a flat removed loses it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from gripwatch.numbers import tidy

__all__ = ["Bests", "RevisionChange", "bests", "compare", "match_tolerance"]


@dataclass(frozen=True, slots=True)
class Bests:
    """Headline values of one plan; None where the plan has no grip."""

    grippable: bool
    grips: int
    mu_required: float | None
    delta: float | None
    friction_use: float | None


@dataclass(frozen=True, slots=True)
class RevisionChange:
    """The difference from ``previous`` to ``current``; ``first`` when there was none.

    ``before`` and ``after`` are tidied (rounding noise is 0), as the sentence a person reads
    compares them; ``before_exact`` and ``after_exact`` are the same values as computed, for
    ``to_json``.
    """

    first: bool
    before: Bests | None
    after: Bests
    gained: int
    lost: int
    before_exact: Bests | None
    after_exact: Bests

    def summary(self) -> str:
        """One line, e.g. ``lost 3 grips; best mu_required 0.21 → 0.34 (worse)``."""
        if self.first or self.before is None:
            return "first revision"
        parts: list[str] = []
        if self.before.grippable != self.after.grippable:
            parts.append("now grippable" if self.after.grippable else "no longer grippable")
        if self.gained:
            parts.append(f"gained {self.gained} grip{'s' if self.gained != 1 else ''}")
        if self.lost:
            parts.append(f"lost {self.lost} grip{'s' if self.lost != 1 else ''}")
        for key in ("mu_required", "delta"):
            b, a = getattr(self.before, key), getattr(self.after, key)
            if b is None or a is None or math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12):
                continue
            verdict = "better" if a < b else "worse"
            parts.append(f"best {key} {b:.3g} → {a:.3g} ({verdict})")
        return "; ".join(parts) if parts else "no change in grips"

    def to_json(self) -> dict[str, Any]:
        def b(x: Bests | None) -> dict[str, Any] | None:
            if x is None:
                return None
            return {
                "grippable": x.grippable,
                "grips": x.grips,
                "mu_required": x.mu_required,
                "delta": x.delta,
                "friction_use": x.friction_use,
            }

        return {
            "first": self.first,
            "before": b(self.before_exact),
            "after": b(self.after_exact),
            "gained": self.gained,
            "lost": self.lost,
            "summary": self.summary(),
        }


def _min(grips: list[dict[str, Any]], key: str, *, tidied: bool) -> float | None:
    values = [
        tidy(float(g[key]), float(g.get("width") or 0.0)) if tidied else float(g[key])
        for g in grips
        if g.get(key) is not None
    ]
    return min(values) if values else None


def bests(result: dict[str, Any], *, tidied: bool = True) -> Bests:
    """The headline values of one plan result; ``tidied=False``: exactly as computed."""
    grips = list(result.get("grips", []))
    return Bests(
        grippable=bool(grips),
        grips=len(grips),
        mu_required=_min(grips, "mu_required", tidied=tidied),
        delta=_min(grips, "delta", tidied=tidied),
        friction_use=_min(grips, "friction_use", tidied=tidied),
    )


def match_tolerance(result: dict[str, Any]) -> float:
    """Contact distance under which two grips of two revisions count as the same grip."""
    # the outer rings span the slice: its holes lie inside them (half the points to read)
    rings = result.get("slice", {}).get("rings", [])
    points = [pt for ring in rings if ring.get("kind") != "hole" for pt in ring["points"]]
    diag = 0.0
    if points:
        xs = [p[0] for p in points]
        ys = [p[1] for p in points]
        diag = math.hypot(max(xs) - min(xs), max(ys) - min(ys))
    eps = float(result.get("params", {}).get("epsilon", 0.0))
    return max(2.0 * eps, 0.01 * diag, 1e-9)


def _same(g: dict[str, Any], h: dict[str, Any], tol: float) -> bool:
    def d(a: list[float], b: list[float]) -> float:
        return math.hypot(a[0] - b[0], a[1] - b[1])

    straight = max(d(g["p"], h["p"]), d(g["q"], h["q"]))
    crossed = max(d(g["p"], h["q"]), d(g["q"], h["p"]))
    return min(straight, crossed) <= tol


def _unmatched(src: list[dict[str, Any]], dst: list[dict[str, Any]], tol: float) -> int:
    free = list(dst)
    count = 0
    for g in src:
        for i, h in enumerate(free):
            if _same(g, h, tol):
                del free[i]
                break
        else:
            count += 1
    return count


def compare(previous: dict[str, Any] | None, current: dict[str, Any]) -> RevisionChange:
    """Compare two plan results of the same part (``previous`` None: first revision)."""
    after = bests(current)
    after_exact = bests(current, tidied=False)
    if previous is None:
        return RevisionChange(
            first=True,
            before=None,
            after=after,
            gained=0,
            lost=0,
            before_exact=None,
            after_exact=after_exact,
        )
    tol = max(match_tolerance(previous), match_tolerance(current))
    prev_grips = list(previous.get("grips", []))
    cur_grips = list(current.get("grips", []))
    return RevisionChange(
        first=False,
        before=bests(previous),
        after=after,
        gained=_unmatched(cur_grips, prev_grips, tol),
        lost=_unmatched(prev_grips, cur_grips, tol),
        before_exact=bests(previous, tidied=False),
        after_exact=after_exact,
    )
