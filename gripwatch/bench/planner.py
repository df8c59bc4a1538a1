"""Planner speed: the paper's Table 1 sizes, then larger parts and the growth exponent.

Each case is planned in a fresh subprocess (so peak memory is the case's own) a few times,
with the planner's default thread count (reported as ``threads``);
the median wall time is reported with the counts. Peak memory is the planning's: it is read
before anything else is done with the result (rendering a large plan as JSON, with one
entry per pair, takes more memory than the planning). Cases whose predicted time exceeds the
budget are not run and say so.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from typing import Any

__all__ = ["run", "PAPER_TABLE_1", "TARGETS"]

# vertices -> (ms on a Pentium Pro/200, grips), from the paper's Table 1
PAPER_TABLE_1 = {8: (220, 7), 19: (490, 11), 23: (1270, 22), 35: (2970, 7), 71: (3890, 14)}
TARGETS = {"71_ms": 5.0, "1024_ms": 1000.0, "growth_exponent": 2.5, "4096_peak_mb": 1024.0}

_CHILD = r"""
import json, resource, statistics, sys, time
import planner
from gripwatch.bench import shapes
from planner.chunks import resolve_threads
kind, n, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
poly = getattr(shapes, kind)(n)
times = []
for _ in range(repeats):
    t = time.perf_counter()
    res = planner.plan(poly, params=planner.PlanParams(mu=0.5, epsilon=0.5, max_opening=150.0))
    times.append((time.perf_counter() - t) * 1000.0)
peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({
    "vertices": len(poly.exterior.coords) - 1, "features": len(res.model.feat_ids),
    "pairs": res.pairs_total, "friction_ok": len(res.pairs),
    "grips": len(res.grips), "median_ms": statistics.median(times), "peak_mb": peak_mb,
    "threads": resolve_threads(None),
}))
"""


def _case(kind: str, n: int, repeats: int, timeout_s: float) -> dict[str, Any] | None:
    try:
        out = subprocess.run(
            [sys.executable, "-c", _CHILD, kind, str(n), str(repeats)],
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=True,
        )
    except subprocess.TimeoutExpired:
        return None
    row: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    return row


def _growth(points: list[tuple[int, float]]) -> float:
    """The exponent between the last two measured sizes, kept within [2, 3]; 3 without."""
    if len(points) < 2:
        return 3.0
    (n0, t0), (n1, t1) = points[-2], points[-1]
    return min(3.0, max(2.0, math.log(t1 / t0) / math.log(n1 / n0)))


def run(*, quick: bool = False, budget_s: float = 600.0) -> list[dict[str, Any]]:
    """Rows of the planner benchmark (see module docstring)."""
    rows: list[dict[str, Any]] = []
    paper_sizes = [8, 19, 23, 35, 71]
    for n in paper_sizes:
        r = _case("star", n, 3 if quick else 5, budget_s)
        if r is None:
            continue
        ms, grips = PAPER_TABLE_1[n]
        rows.append(
            {
                "section": "planner",
                "case": f"star-{n}",
                **r,
                "paper_ms": ms,
                "paper_grips": grips,
                "target_ms": TARGETS["71_ms"] if n == 71 else None,
            }
        )
    large = [256] if quick else [256, 1024, 4096]
    fit: dict[str, list[tuple[int, float]]] = {}
    for kind in ("star", "gear", "random_polygon"):
        prev: tuple[int, float] | None = None
        for n in large:
            if prev is not None:
                # predict from the previous size with the growth measured so far (n^3
                # before there is any), and skip what cannot finish in time
                predicted_s = prev[1] / 1000.0 * (n / prev[0]) ** _growth(fit.get(kind, []))
                if predicted_s > budget_s:
                    rows.append(
                        {
                            "section": "planner",
                            "case": f"{kind}-{n}",
                            "vertices": n,
                            "note": f"not run: predicted {predicted_s:.0f} s"
                            f" > budget {budget_s:.0f} s",
                        }
                    )
                    continue
            r = _case(kind, n, 1, budget_s)
            if r is None:
                rows.append(
                    {
                        "section": "planner",
                        "case": f"{kind}-{n}",
                        "vertices": n,
                        "note": f"timed out after {budget_s:.0f} s",
                    }
                )
                continue
            prev = (n, float(r["median_ms"]))
            fit.setdefault(kind, []).append(prev)
            target = TARGETS["1024_ms"] if n == 1024 else None
            peak_target = TARGETS["4096_peak_mb"] if n == 4096 else None
            rows.append(
                {
                    "section": "planner",
                    "case": f"{kind}-{n}",
                    **r,
                    "target_ms": target,
                    "target_peak_mb": peak_target,
                }
            )
    for kind, pts in fit.items():
        if len(pts) >= 2:
            (n0, t0), (n1, t1) = pts[0], pts[-1]
            expo = math.log(t1 / t0) / math.log(n1 / n0)
            rows.append(
                {
                    "section": "planner",
                    "case": f"{kind} growth {n0}->{n1}",
                    "growth_exponent": round(expo, 2),
                    "target": TARGETS["growth_exponent"],
                }
            )
    return rows


if __name__ == "__main__":  # pragma: no cover
    for row in run(quick="--quick" in sys.argv):
        print(json.dumps(row))
