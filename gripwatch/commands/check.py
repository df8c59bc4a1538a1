"""``gripwatch check PART...``: a CI gate that fails when a part has no good enough grip.

A grip is *within the thresholds* when its ``mu_required`` is at most
``--max-mu-required`` and its ``delta`` (distance from the com to the grip axis) at most
``--max-delta``; a part passes when at least ``--min-grips`` of its grips are, counting
every pair's grips and near-duplicates of one another once. Each
threshold comes from its flag, else from the config's ``[check]`` section.

Exit status: 0 when every part passes, 1 when some part fails, 2 when some part could
not be planned at all (that wins over 1). One line per part says why.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from gripwatch.config import CheckSettings
from gripwatch.numbers import tidy

__all__ = ["add_arguments", "run", "Verdict", "evaluate", "thresholds_from"]


@dataclass(frozen=True, slots=True)
class Verdict:
    """How one plan result fares against the thresholds."""

    passed: bool
    within: int  # grips within the thresholds
    grips: int  # grips in the plan
    best_mu_required: float | None
    best_delta: float | None
    reason: str  # one line for the user

    def to_json(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "within": self.within,
            "grips": self.grips,
            "best_mu_required": self.best_mu_required,
            "best_delta": self.best_delta,
            "reason": self.reason,
        }


def _fmt(x: float, scale: float = 1.0) -> str:
    return "inf" if math.isinf(x) else f"{tidy(x, scale):.4g}"


def _every_grip(result: dict[str, Any]) -> list[dict[str, Any]]:
    """The grips of every pair: the ranked list leaves out those near a better-ranked
    grip, which may be within the thresholds where the better one is not. The ranked
    list itself when the result has no pairs."""
    pairs = result.get("pairs")
    if not pairs:
        return list(result.get("grips") or [])
    return [g for pair in pairs for g in pair.get("grips") or []]


def _distinct(grips: list[dict[str, Any]], result: dict[str, Any]) -> list[dict[str, Any]]:
    """``grips`` in rank order without their near-duplicates, as the planner ranks and
    thins its list (SPEC section 5), among these grips only."""
    if not grips:
        return []
    import numpy as np

    from planner.ranking import rank_rows
    from planner.slice_model import REL_TOL

    params = result.get("params") or {}
    p = np.array([g["p"] for g in grips], dtype=np.float64)
    q = np.array([g["q"] for g in grips], dtype=np.float64)
    span = np.ptp(np.concatenate([p, q]), axis=0)
    ranks = rank_rows(
        p,
        q,
        np.array([float(g["friction_use"]) for g in grips]),
        np.array([float(g["delta"]) for g in grips]),
        rank_by=str(params.get("rank_by") or "friction"),
        epsilon=float(params.get("epsilon") or 0.0),
        delta_tie=REL_TOL * float(np.hypot(*span)),
    )
    kept = sorted((r, i) for i, r in enumerate(ranks) if r is not None)
    return [grips[i] for _, i in kept]


def _why_none_within(best_mu: float, best_delta: float, limits: CheckSettings, units: str) -> str:
    """Which threshold no grip meets, or that grips meet each but none both."""
    if best_mu > limits.max_mu_required:
        return f"the least friction any grip needs is mu_required {_fmt(best_mu)}"
    if best_delta > limits.max_delta:
        return f"the least delta of any grip is {_fmt(best_delta)} {units}".rstrip()
    return (
        f"some grips need little enough friction (mu_required {_fmt(best_mu)}) and some "
        f"pass close enough to the com (delta {_fmt(best_delta)} {units}), but none does both"
    ).replace(" )", ")")


def evaluate(result: dict[str, Any], limits: CheckSettings) -> Verdict:
    """Check a plan result (docs/result-format.md) against ``limits``.

    Every grip of every pair counts, near-duplicates of one another once: a grip the
    ranked list dropped as near a better-ranked one still holds the part, and that one
    may be outside the thresholds.
    """
    ranked = list(result.get("grips") or [])
    every = _every_grip(result)
    units = result.get("units") or ""
    ok = _distinct(
        [
            g
            for g in every
            if float(g["mu_required"]) <= limits.max_mu_required
            and float(g["delta"]) <= limits.max_delta
        ],
        result,
    )
    best_mu = min((float(g["mu_required"]) for g in every), default=None)
    best_delta = min((float(g["delta"]) for g in every), default=None)
    wanted = f"mu_required <= {_fmt(limits.max_mu_required)}" + (
        f" and delta <= {_fmt(limits.max_delta)} {units}".rstrip()
        if math.isfinite(limits.max_delta)
        else ""
    )
    if len(ok) >= limits.min_grips:
        best = min(ok, key=lambda g: float(g["mu_required"]))
        reason = (
            f"{len(ok)} grip{'s' if len(ok) != 1 else ''} with {wanted} (best mu_required "
            f"{_fmt(float(best['mu_required']))}, delta "
            f"{_fmt(float(best['delta']), float(best.get('width') or 1.0))} {units}; "
            f"{len(ranked)} grip{'s' if len(ranked) != 1 else ''} ranked)"
        )
        return Verdict(True, len(ok), len(ranked), best_mu, best_delta, reason)
    if best_mu is None or best_delta is None:
        from gripwatch.report import why_no_grip

        reason = f"no valid grip at all: {why_no_grip(result)}"
    elif not ok:
        reason = f"no grip with {wanted}; " + _why_none_within(best_mu, best_delta, limits, units)
    else:
        reason = f"only {len(ok)} grip(s) with {wanted}, {limits.min_grips} required"
    return Verdict(False, len(ok), len(ranked), best_mu, best_delta, reason)


def thresholds_from(args: argparse.Namespace, settings: CheckSettings) -> CheckSettings:
    """``[check]`` with the flags given on the command line applied (and validated)."""
    from gripwatch.commands.plan import as_typed
    from gripwatch.errors import ConfigError, InvalidParameterError

    given = {
        k: v
        for k, v in (
            ("max_mu_required", args.max_mu_required),
            ("max_delta", args.max_delta),
            ("min_grips", args.min_grips),
        )
        if v is not None
    }
    try:
        plain: dict[str, Any] = {k: v if isinstance(v, int) else float(v) for k, v in given.items()}
        return replace(settings, **plain)
    except InvalidParameterError as exc:
        typed = as_typed(given.get(exc.name, exc.value))
        raise ConfigError(
            "command line", f"--{exc.name.replace('_', '-')}", f"{typed}: {exc.requirement}"
        ) from exc


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from gripwatch.commands.plan import add_planner_arguments, number

    parser.add_argument(
        "parts", nargs="+", type=Path, metavar="PART", help="part files (meshes or GeoJSON slices)"
    )
    parser.add_argument(
        "--max-mu-required",
        type=number,
        default=None,
        metavar="X",
        help="friction a grip may need at most (default: [check].max_mu_required)",
    )
    parser.add_argument(
        "--max-delta",
        type=number,
        default=None,
        metavar="LENGTH",
        help="largest com-to-axis distance (default: [check].max_delta)",
    )
    parser.add_argument(
        "--min-grips",
        type=int,
        default=None,
        metavar="N",
        help="grips needed within the thresholds (default: [check].min_grips)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead")
    add_planner_arguments(parser)


def _judged(path: Path, config: Any, limits: CheckSettings) -> Verdict:
    """The part planned with ``config``, and planned again with ``mu`` lowered to
    ``max_mu_required`` when that finds too few grips: a pair reports only its
    least-friction and its least-delta grip, and one in between may meet both
    thresholds. With the lower mu every grip found needs at most ``max_mu_required``, and
    each pair's least-delta grip is the least delta of all its grips that do, so no grip
    within both thresholds is missed."""
    from gripwatch.pipeline import plan_part

    verdict = evaluate(plan_part(path, config).result, limits)
    if verdict.passed or limits.max_mu_required >= config.planner.mu:
        return verdict
    tight = config.with_planner(mu=limits.max_mu_required)
    again = evaluate(plan_part(path, tight).result, limits)
    if not (again.passed or again.within > verdict.within):
        return verdict
    return replace(again, reason=f"{again.reason}; planned with mu lowered to "
                   f"{_fmt(limits.max_mu_required)}")


def run(args: argparse.Namespace) -> int:
    from gripwatch.commands.plan import configured
    from gripwatch.errors import GripwatchError

    config = configured(args)
    limits = thresholds_from(args, config.check)
    status = 0
    report: list[dict[str, Any]] = []
    for path in args.parts:
        try:
            verdict = _judged(path, config, limits)
        except GripwatchError as exc:
            problem = getattr(exc, "problem", str(exc))
            report.append(
                {"part": str(path), "error": problem, "stage": getattr(exc, "stage", None)}
            )
            if not args.json:
                print(f"ERROR {path}: {problem}", flush=True)
            status = 2
            continue
        report.append({"part": str(path), **verdict.to_json()})
        if not args.json:
            print(f"{'pass ' if verdict.passed else 'FAIL '} {path}: {verdict.reason}", flush=True)
        if not verdict.passed and status == 0:
            status = 1
    if args.json:
        print(
            json.dumps(
                {
                    "thresholds": {
                        "max_mu_required": limits.max_mu_required,
                        "max_delta": str(limits.max_delta)
                        if math.isinf(limits.max_delta)
                        else limits.max_delta,
                        "min_grips": limits.min_grips,
                    },
                    "parts": report,
                    "status": status,
                },
                indent=2,
            )
        )
    return status
