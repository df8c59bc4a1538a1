"""``gripwatch bench``: speed and memory of every stage, against the targets."""

from __future__ import annotations

import argparse
import importlib
import json
from typing import Any

__all__ = ["add_arguments", "run", "verdicts", "SECTIONS"]

SECTIONS = ("planner", "parts", "rerun", "watcher")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--section",
        choices=[*SECTIONS, "all"],
        default="all",
        help="which benchmark to run (default: all)",
    )
    parser.add_argument("--quick", action="store_true", help="fewer sizes and repeats")
    parser.add_argument("--json", action="store_true", help="one JSON object per row")


# each target field and the measured field it bounds from above
_TARGET_OF = {"target_ms": "median_ms", "target_peak_mb": "peak_mb"}


def verdicts(row: dict[str, Any]) -> list[str]:
    """``met`` or ``NOT MET`` for each target of a row that has its measurement."""
    pairs = [(row.get(measured), row.get(t)) for t, measured in _TARGET_OF.items()]
    if "target" in row:
        measured = row.get("value", row.get("growth_exponent"))
        pairs.append((measured, row.get("target")))
    return [
        "met" if value <= target else "NOT MET"
        for value, target in pairs
        if isinstance(value, int | float) and isinstance(target, int | float)
    ]


def _fmt(row: dict[str, Any]) -> str:
    skip = {"section", "case"}
    parts = []
    for k, v in row.items():
        if k in skip or v is None:
            continue
        parts.append(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}")
    case = row["case"]
    # a long case name (a shared part's file name) gets a line of its own: the columns stay
    head = f"{row['section']:<8} {case:<28} "
    if len(case) > 28:
        head = f"{row['section']:<8} {case}\n{'':<37} "
    line = head + "  ".join(parts)
    found = verdicts(row)
    return line + ("  -> " + ", ".join(found) if found else "")


def _json(row: dict[str, Any]) -> str:
    """The row as one JSON line, with ``verdict`` ("met", "NOT MET", ...) when it has one."""
    found = verdicts(row)
    return json.dumps({**row, "verdict": ", ".join(found)} if found else row)


def run(args: argparse.Namespace) -> int:
    sections = SECTIONS if args.section == "all" else (args.section,)
    for name in sections:
        try:
            module = importlib.import_module(f"gripwatch.bench.{name}")
        except ModuleNotFoundError:
            print(f"{name:<8} (not available in this build)")
            continue
        for row in module.run(quick=args.quick):
            print(_json(row) if args.json else _fmt(row), flush=True)
    return 0
