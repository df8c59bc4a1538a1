"""The markdown summary of one revision, as the viewer's summary panel shows it.

Pure text from a plan result: grippable or not, what changed since the previous revision
(:func:`gripwatch.changes.compare`, the same sentence the terminal and the history print),
the ranked table, the warnings, and the parameters that produced it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from datetime import UTC, datetime
from typing import Any

from gripwatch.changes import compare
from gripwatch.numbers import tidy
from gripwatch.report import pair_reasons

__all__ = ["TABLE_ROWS", "error_markdown", "saved_at_text", "summary_markdown"]

TABLE_ROWS = 25  # the ranked table stops here; every grip stays in /<part>/grips


def saved_at_text(saved_at_ns: int) -> str:
    """``2024-05-01 12:00:00.123 UTC``."""
    when = datetime.fromtimestamp(saved_at_ns / 1e9, tz=UTC)
    return when.strftime("%Y-%m-%d %H:%M:%S.") + f"{when.microsecond // 1000:03d} UTC"


def _note(note: str) -> list[str]:
    return [note, ""] if note else []


def _num(value: Any, digits: int = 4, scale: float = 1.0) -> str:
    if value is None:
        return "–"
    v = tidy(float(value), scale)
    if math.isinf(v):
        return "∞"
    return f"{v:.{digits}g}"


def _table(result: Mapping[str, Any], units: str, top_n: int) -> list[str]:
    grips = list(result.get("grips", []))
    if not grips:
        return []
    unit = f" ({units})" if units else ""
    torque = any(g.get("torque") is not None for g in grips)
    head = ["rank", "mu_required", "friction_use", f"delta{unit}", f"width{unit}"]
    head += ["torque (N·m)"] if torque else []
    head += ["objective", "perturbed", "shown"]
    lines = [
        "| " + " | ".join(head) + " |",
        "|" + "---:|" * 5 + ("---:|" if torque else "") + ":---|:---|:---|",
    ]
    for g in grips[:TABLE_ROWS]:
        row = [
            str(g.get("rank")),
            _num(g.get("mu_required")),
            _num(g.get("friction_use")),
            _num(g.get("delta"), scale=float(g.get("width") or 1.0)),
            _num(g.get("width")),
        ]
        row += [_num(g.get("torque"))] if torque else []
        row += [
            str(g.get("objective", "")),
            "yes" if g.get("perturbed") else "no",
            "yes" if int(g.get("rank", 0)) <= top_n else "",
        ]
        lines.append("| " + " | ".join(row) + " |")
    if len(grips) > TABLE_ROWS:
        lines.append(
            f"\n… and {len(grips) - TABLE_ROWS} more grips (all are in the recording "
            "under `grips`)."
        )
    return lines


def _facts(result: Mapping[str, Any]) -> list[str]:
    part = result.get("part") or {}
    sl = result.get("slice") or {}
    params = result.get("params") or {}
    counts = result.get("counts") or {}
    facts: list[str] = []
    if part.get("path"):
        facts.append(
            f"- file: `{part['path']}` ({part.get('format', '?')}, "
            f"up axis {part.get('up_axis', '?')})"
        )
    com_where = "in the material" if sl.get("com_in_material", True) else "outside the material"
    facts.append(f"- com: {com_where}; source: {part.get('com_source', 'given')}")
    facts.append(
        f"- pairs: {counts.get('pairs_total', '?')} in total, "
        f"{counts.get('pairs_friction_ok', '?')} pass the friction test"
    )
    reasons = pair_reasons(result)
    if reasons:
        facts.append(
            "- pairs without a grip: "
            + ", ".join(f"{n} by {why}" for why, n in sorted(reasons.items()))
        )
    shown = ", ".join(
        f"{k} {_num(params[k], 6)}"
        for k in (
            "mu",
            "epsilon",
            "min_opening",
            "max_opening",
            "corner_angle_deg",
            "simplify_tolerance",
        )
        if k in params
    )
    modes = ", ".join(f"{k} {params[k]}" for k in ("rank_by", "mode") if k in params)
    facts.append(f"- parameters: {shown}; {modes}")
    return facts


def summary_markdown(
    result: Mapping[str, Any],
    *,
    revision: int,
    saved_at_ns: int,
    previous: Mapping[str, Any] | None = None,
    top_n: int = 5,
    note: str = "",
) -> str:
    """The summary of one revision (markdown). ``result`` is only read; ``note``, if
    any, is a line under the title (a replay: the revision's number in its session)."""
    name = str((result.get("part") or {}).get("name") or "part")
    units = str(result.get("units", ""))
    grips = list(result.get("grips", []))
    change = compare(dict(previous) if previous is not None else None, dict(result))
    lines = [f"# {name} · revision {revision}", "", *_note(note)]
    lines += [f"saved {saved_at_text(saved_at_ns)}", ""]
    if grips:
        shown = min(top_n, len(grips))
        lines.append(
            f"**Grippable**: {len(grips)} grip{'s' if len(grips) != 1 else ''} "
            f"({shown} shown in the views)."
        )
    else:
        lines.append("**Not grippable**: no parallel-jaw grip satisfies the constraints.")
    lines += ["", f"**Since the previous revision**: {change.summary()}", ""]
    lines += _table(result, units, top_n)
    warnings = [str(w) for w in result.get("warnings", [])]
    lines += ["", "## Warnings", ""]
    lines += [f"- {w}" for w in warnings] if warnings else ["none"]
    lines += ["", "## Plan", ""] + _facts(result)
    return "\n".join(lines) + "\n"


def error_markdown(
    *,
    part_name: str,
    path: str,
    stage: str,
    message: str,
    revision: int,
    saved_at_ns: int,
    last_good: tuple[int, str] | None,
    note: str = "",
) -> str:
    """The summary of a revision that failed; ``last_good`` = (revision, its summary)."""
    lines = [
        f"# {part_name} · revision {revision} failed",
        "",
        *_note(note),
        f"saved {saved_at_text(saved_at_ns)}",
        "",
        f"**Error** while `{stage}`: {message}",
        "",
        f"file: `{path}`",
        "",
    ]
    if last_good is None:
        lines.append("No revision of this part has been planned yet.")
    else:
        good_revision, good_summary = last_good
        lines += [
            f"The views still show revision {good_revision}, the last good one:",
            "",
            "---",
            "",
            good_summary,
        ]
    return "\n".join(lines) + "\n"
