"""Readable text for people: the ranked table of one plan, and one-line errors."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from gripwatch.numbers import part_scale, tidy, tidy_point

__all__ = ["LEFT_OUT", "format_plan", "pair_reasons", "why_no_grip"]

# The key under which a light copy of a result (gripwatch.watch.payload) counts the pairs
# it left out: {"count": n, "reasons": {reason: n}}.
LEFT_OUT = "_pairs_left_out"


def _full(value: float) -> str:
    """A coordinate at full precision: the shortest text that reads back as the same float."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def _xy(v: list[float] | None, scale: float) -> str:
    """A point at full precision (the SPEC's rule), rounding noise next to the part as 0."""
    if v is None:
        return "-"
    return "(" + ", ".join(_full(c) for c in tidy_point(v, scale)) + ")"


def _tidy_torque(grip: Mapping[str, Any]) -> float:
    """The grip's torque, 0 when it is rounding noise.

    The torque is m * g * delta, so it is noise exactly when its lever arm is: tidied as
    the delta column is, a grip never reads delta 0 with torque 1e-22 N·m.
    """
    torque_nm = float(grip["torque"])
    return 0.0 if tidy(float(grip["delta"]), float(grip["width"])) == 0.0 else torque_nm


def _not_shown(count: int) -> str:
    return f"{count} grip{'s' if count != 1 else ''} not shown (--all or --json for every grip)"


def format_plan(result: dict[str, Any], *, top_n: int | None = None) -> str:
    """The plan as a header line, warnings and a ranked table of its grips."""
    part = result.get("part", {})
    name = part.get("path") or part.get("name") or "slice"
    counts = result["counts"]
    units = result["units"]
    scale = part_scale(result)
    lines = [
        f"{name}: {counts['grips']} grip{'s' if counts['grips'] != 1 else ''} "
        f"({counts['pairs_total']} feature pairs, {counts['pairs_friction_ok']} pass the "
        f"friction test); com {_xy(result['slice']['com'], scale)} {units}"
        + ("" if result["slice"]["com_in_material"] else " (outside the material)")
    ]
    for w in result.get("warnings", []):
        lines.append(f"  warning: {w}")
    if not result["grips"]:
        lines.append(f"  not grippable: {why_no_grip(result)}")
        return "\n".join(lines)
    grips = result["grips"] if top_n is None else result["grips"][:top_n]
    if not grips:
        lines.append(f"  {_not_shown(len(result['grips']))}")
        return "\n".join(lines)
    torque = any(g["torque"] is not None for g in grips)
    ps = [_xy(g["p"], scale) for g in grips]
    qs = [_xy(g["q"], scale) for g in grips]
    pw, qw = max(22, *map(len, ps)), max(22, *map(len, qs))
    head = (
        f"  {'rank':>4}  {'features':<13} {'mode':<7} {'p':<{pw}} {'q':<{qw}} {'width':>9} "
        f"{'phi°':>6} {'f_use':>6} {'mu_req':>7} {'delta':>9}"
        + (f" {'torque N·m':>10}" if torque else "")
        + "  objective"
    )
    lines.append(head)
    for g, p, q in zip(grips, ps, qs, strict=True):
        flag = g["objective"] + (", perturbed" if g["perturbed"] else "")
        row = (
            f"  {g['rank']:>4}  {'/'.join(g['features']):<13} {g['mode']:<7} "
            f"{p:<{pw}} {q:<{qw}} {g['width']:>9.4g} "
            f"{g['phi_deg']:>6.2f} {g['friction_use']:>6.3f} "
            f"{tidy(g['mu_required']):>7.3f} {tidy(g['delta'], g['width']):>9.4g}"
            + (f" {_tidy_torque(g):>10.4g}" if torque else "")
            + f"  {flag}"
        )
        lines.append(row)
    if top_n is not None and len(result["grips"]) > top_n:
        lines.append(f"  ... {len(result['grips']) - top_n} more (--all or --json for every grip)")
    return "\n".join(lines)


def pair_reasons(result: Mapping[str, Any]) -> dict[str, int]:
    """How many pairs have no grip for each reason (``{"epsilon": 274}``), from a whole
    result or from the watcher's light copy of one (``gripwatch.watch.payload``)."""
    reasons: dict[str, int] = dict(result.get(LEFT_OUT, {}).get("reasons", {}))
    for p in result.get("pairs", []):
        if p.get("reason"):
            reasons[p["reason"]] = reasons.get(p["reason"], 0) + 1
    return reasons


def why_no_grip(result: dict[str, Any]) -> str:
    """Why a plan has no grip, counted by the pairs' reasons: ``pairs ruled out 274 by
    epsilon``, or that no pair passes the friction test."""
    reasons = pair_reasons(result)
    if not reasons:
        return "no pair passes the friction test"
    return "pairs ruled out " + ", ".join(f"{n} by {r}" for r, n in sorted(reasons.items()))
