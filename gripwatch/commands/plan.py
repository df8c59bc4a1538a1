"""``gripwatch plan PART...``: plan parts and print a ranked table or the result JSON."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from gripwatch.errors import ConfigError, GripwatchError, PartError

__all__ = ["add_arguments", "run", "add_planner_arguments", "planner_overrides"]

RESULT_SCHEMA_VERSION = "1"


def add_planner_arguments(parser: argparse.ArgumentParser) -> None:
    """The planner flags shared by plan and check; each overrides the config file."""
    g = parser.add_argument_group("planner parameters (override the config)")
    g.add_argument("--config", metavar="FILE", help="TOML config (default: packaged defaults)")
    g.add_argument("--mu", type=float, help="friction coefficient")
    g.add_argument("--epsilon", type=float, help="stay-out radius around corners (length)")
    g.add_argument("--max-opening", type=float, help="jaw stroke (length)")
    g.add_argument("--min-opening", type=float, help="smallest contact distance (length)")
    g.add_argument(
        "--corner-angle",
        type=float,
        dest="corner_angle_deg",
        help="convex turns at least this many degrees are corners",
    )
    g.add_argument("--rank-by", choices=["friction", "torque"])
    g.add_argument("--mode", choices=["squeeze", "expand", "both"])


def planner_overrides(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "mu": args.mu,
        "epsilon": args.epsilon,
        "max_opening": args.max_opening,
        "min_opening": args.min_opening,
        "corner_angle_deg": args.corner_angle_deg,
        "rank_by": args.rank_by,
        "mode": args.mode,
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "parts",
        nargs="+",
        metavar="PART",
        help="part files: GeoJSON slices or meshes (STL, OBJ, PLY, OFF, glTF/GLB, 3MF, STEP)",
    )
    parser.add_argument(
        "--json", action="store_true", help="print the result JSON (a list for several parts)"
    )
    parser.add_argument("--all", action="store_true", help="list every grip, not only the top ones")
    add_planner_arguments(parser)


def error_object(path: str, stage: str, message: str) -> dict[str, Any]:
    return {
        "schema_version": RESULT_SCHEMA_VERSION,
        "error": {"path": path, "stage": stage, "message": message},
    }


def run(args: argparse.Namespace) -> int:
    from gripwatch.config import load_config
    from gripwatch.pipeline import plan_part
    from gripwatch.report import format_plan

    config = load_config(args.config).with_planner(**planner_overrides(args))
    outputs: list[dict[str, Any]] = []
    failed = False
    for part in args.parts:
        path = Path(part)
        try:
            out = plan_part(path, config)
        except (PartError, ConfigError) as exc:
            failed = True
            stage = getattr(exc, "stage", "config")
            if args.json:
                outputs.append(error_object(str(path), stage, getattr(exc, "problem", str(exc))))
            else:
                print(f"gripwatch: {exc}", file=sys.stderr)
            continue
        except GripwatchError as exc:
            failed = True
            outputs.append(error_object(str(path), "plan", str(exc)))
            if not args.json:
                print(f"gripwatch: {path}: {exc}", file=sys.stderr)
            continue
        outputs.append(out.result)
        if not args.json:
            top = None if args.all else config.rerun.top_n * 2
            print(format_plan(out.result, top_n=top))
    if args.json:
        doc: Any = outputs[0] if len(outputs) == 1 else outputs
        print(json.dumps(doc, indent=1, allow_nan=False))
    return 2 if failed else 0
