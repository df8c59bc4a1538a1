"""``gripwatch check``: a CI gate over real part files and analytic expectations."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from gripwatch.cli import main
from gripwatch.commands.check import evaluate
from gripwatch.config import CheckSettings

TAN_30 = math.tan(math.radians(30))


def feature(ring: list[list[float]]) -> str:
    return json.dumps({"type": "Feature", "properties": {},
                       "geometry": {"type": "Polygon", "coordinates": [ring + [ring[0]]]}})


@pytest.fixture
def parts(tmp_path: Path) -> dict[str, Path]:
    """A 40 x 20 rectangle (grips needing no friction) and an equilateral triangle of
    side 30 (its best grip needs mu_required = tan 30 deg, docs/grip-model.md)."""
    h = 30 * math.sqrt(3) / 2
    files = {
        "rect": feature([[0, 0], [40, 0], [40, 20], [0, 20]]),
        "tri": feature([[0, 0], [30, 0], [15, h]]),
    }
    out = {}
    for name, text in files.items():
        out[name] = tmp_path / f"{name}.geojson"
        out[name].write_text(text)
    (tmp_path / "grippy.toml").write_text("[planner]\nmu = 0.7\n[check]\nmax_mu_required = 0.6\n")
    out["grippy"] = tmp_path / "grippy.toml"
    return out


def check(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = main(["check", *argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_a_rectangle_passes_a_strict_gate(parts: dict[str, Path],
                                          capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = check(capsys, str(parts["rect"]), "--max-mu-required", "0.01")
    assert status == 0
    assert out.startswith("pass ") and "rect.geojson" in out
    assert "best mu_required 0," in out


def test_a_triangle_fails_below_tan_30_and_passes_above(
    parts: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    # default mu = 0.5 < tan 30: the planner finds no grip at all
    status, out, _ = check(capsys, str(parts["tri"]))
    assert status == 1 and "FAIL" in out
    assert out.rstrip().endswith(": no valid grip at all: no pair passes the friction test")
    # the planner flags work here too: --mu 0.7 gives grips needing tan 30 deg = 0.5774
    status, out, _ = check(capsys, str(parts["tri"]), "--mu", "0.7", "--max-mu-required", "0.58")
    assert status == 0 and "best mu_required 0.5774" in out
    # with mu = 0.7 there are grips, each needing tan 30 deg = 0.5774
    cfg = str(parts["grippy"])
    status, out, _ = check(capsys, str(parts["tri"]), "--config", cfg, "--max-mu-required", "0.5")
    assert status == 1
    assert "no grip with mu_required <= 0.5" in out and "0.5774" in out
    status, out, _ = check(capsys, str(parts["tri"]), "--config", cfg)  # [check] says 0.6
    assert status == 0 and out.startswith("pass ")


def test_one_failing_part_fails_the_run_and_json_says_which(
    parts: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    status, out, _ = check(capsys, str(parts["rect"]), str(parts["tri"]), "--json")
    assert status == 1
    data = json.loads(out)
    verdicts = {Path(p["part"]).stem: p for p in data["parts"]}
    assert verdicts["rect"]["passed"] is True and verdicts["tri"]["passed"] is False
    assert verdicts["tri"]["grips"] == 0 and data["status"] == 1


def test_a_part_that_cannot_be_planned_exits_2_after_checking_the_others(
    parts: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "broken.geojson"
    bad.write_text("{not json")
    status, out, _ = check(capsys, str(bad), str(parts["rect"]))
    assert status == 2
    lines = out.splitlines()
    assert lines[0].startswith("ERROR") and "broken.geojson" in lines[0]
    assert lines[1].startswith("pass ")


def test_min_grips_and_max_delta_are_applied(
    parts: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    status, out, _ = check(capsys, str(parts["rect"]), "--min-grips", "50")
    assert status == 1 and "50 required" in out
    # the rectangle's com is its center; an axis through it has delta 0
    status, out, _ = check(capsys, str(parts["rect"]), "--max-delta", "0")
    assert status == 0


def test_a_bad_threshold_is_a_one_line_error(parts: dict[str, Path],
                                             capsys: pytest.CaptureFixture[str]) -> None:
    status, _, err = check(capsys, str(parts["rect"]), "--max-mu-required", "-1")
    assert status == 2
    assert err.strip().count("\n") == 0 and "--max-mu-required" in err


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        # NaN was told "must be >= 0", which it is not less than either
        (["--max-delta", "nan"], "--max-delta: nan: must be a number (not NaN)"),
        (["--max-mu-required", "NaN"], "--max-mu-required: NaN: must be a number (not NaN)"),
        (["--max-delta=-inf"], "--max-delta: -inf: must be >= 0"),
        (["--min-grips", "0"], "--min-grips: 0: must be at least 1"),
    ],
)
def test_a_threshold_out_of_range_is_named_as_typed(
    parts: dict[str, Path], capsys: pytest.CaptureFixture[str], flags: list[str], message: str
) -> None:
    status, out, err = check(capsys, str(parts["rect"]), *flags)
    assert (status, out, err) == (2, "", f"gripwatch: command line: {message}\n")


def grip(mu: float, delta: float, p: tuple[float, float], rank: int | None = 1) -> dict[str, Any]:
    """A grip of a result as far as check reads it: its measures and contacts."""
    return {"mu_required": mu, "friction_use": mu, "delta": delta, "width": 10.0,
            "p": list(p), "q": [p[0] + 10.0, p[1]], "rank": rank}


def test_evaluate_counts_grips_within_both_thresholds() -> None:
    grips = [grip(0.1, 5.0, (0, 0)), grip(0.3, 0.5, (0, 20)), grip(0.9, 0.0, (0, 40))]
    result = {"units": "mm", "grips": grips, "params": {"epsilon": 0.5}}
    v = evaluate(result, CheckSettings(max_mu_required=0.3, max_delta=1.0, min_grips=1))
    assert (v.passed, v.within, v.grips, v.best_mu_required, v.best_delta) == (
        True, 1, 3, 0.1, 0.0)
    assert v.reason.startswith("1 grip with mu_required <= 0.3 and delta <= 1 mm")
    v = evaluate(result, CheckSettings(max_mu_required=0.05, max_delta=1.0, min_grips=1))
    assert not v.passed and v.within == 0
    assert v.reason.endswith("the least friction any grip needs is mu_required 0.1")
    v = evaluate(result, CheckSettings(max_mu_required=1.0, max_delta=0.0, min_grips=1))
    assert (v.passed, v.within) == (True, 1)
    # each threshold is met by some grip, none meets both: say so, not "friction"
    v = evaluate(result, CheckSettings(max_mu_required=0.1, max_delta=0.1, min_grips=1))
    assert not v.passed and v.reason == (
        "no grip with mu_required <= 0.1 and delta <= 0.1 mm; some grips need little "
        "enough friction (mu_required 0.1) and some pass close enough to the com (delta "
        "0 mm), but none does both")
    v = evaluate(result, CheckSettings(max_mu_required=1.0, max_delta=1e-3, min_grips=1))
    assert (v.passed, v.within) == (True, 1)
    v = evaluate({"grips": []}, CheckSettings())
    assert not v.passed and v.reason == "no valid grip at all: no pair passes the friction test"


def test_a_grip_the_ranked_list_dropped_as_a_near_duplicate_counts() -> None:
    """Rank 1 needs mu 0.5; 0.1 mm beside it (within epsilon of both its contacts) the
    same pair holds a grip needing 0.04, dropped from the ranked list as its
    near-duplicate. It is within the thresholds, so the part passes; and two such grips
    near one another count once."""
    rank_1 = grip(0.5, 0.6, (0.0, 0.0))
    near = grip(0.04, 0.0, (0.1, 0.0), rank=None)
    near_too = grip(0.05, 0.0, (0.2, 0.0), rank=None)
    result = {"units": "mm", "grips": [rank_1], "params": {"epsilon": 0.5},
              "pairs": [{"grips": [rank_1, near]}, {"grips": [near_too]}]}
    limits = CheckSettings(max_mu_required=0.1, max_delta=0.1, min_grips=1)
    v = evaluate(result, limits)
    assert (v.passed, v.within, v.grips, v.best_mu_required) == (True, 1, 1, 0.04)
    v = evaluate(result, replace(limits, min_grips=2))
    assert not v.passed and v.reason.startswith("only 1 grip(s)")
    # farther apart than epsilon: two grips
    result["pairs"][1]["grips"] = [grip(0.05, 0.0, (3.0, 0.0), rank=None)]
    assert evaluate(result, replace(limits, min_grips=2)).within == 2


def test_the_bracket_in_expand_mode_passes_on_a_dropped_near_duplicate(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The real case: no ranked grip of the bracket in expand mode has delta <= 0.1 and
    mu_required <= 0.1, but a pair's grip dropped as a near-duplicate does."""
    bracket = str(Path(__file__).resolve().parents[1] / "examples" / "bracket.geojson")
    assert main(["plan", bracket, "--mode", "expand", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    within = [g for pair in doc["pairs"] for g in pair["grips"]
              if g["mu_required"] <= 0.1 and g["delta"] <= 0.1]
    assert within and all(g["rank"] is None for g in within)
    assert not [g for g in doc["grips"] if g["mu_required"] <= 0.1 and g["delta"] <= 0.1]
    status, out, _ = check(capsys, bracket, "--mode", "expand", "--max-delta", "0.1",
                           "--max-mu-required", "0.1")
    assert status == 0 and out.startswith("pass ") and "1 grip with" in out


def test_a_grip_between_a_pairs_two_extremes_is_found(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A pair reports its least-friction and its least-delta grip only. On this
    triangle (com given outside it) at mu = 0.5 neither meets mu_required <= 0.2 and
    delta <= 30.5 together, but a grip between them does: planned with mu = 0.2, the
    pair's least-delta grip is it."""
    tri = tmp_path / "tri.geojson"
    tri.write_text(json.dumps({
        "type": "Feature", "properties": {"com": [-30, 5]},
        "geometry": {"type": "Polygon",
                     "coordinates": [[[0, 0], [100, 0], [0, 17.632698070846498], [0, 0]]]}}))
    limits = CheckSettings(max_mu_required=0.2, max_delta=30.5, min_grips=1)
    assert main(["plan", str(tri), "--json"]) == 0
    assert not evaluate(json.loads(capsys.readouterr().out), limits).passed
    assert main(["plan", str(tri), "--json", "--mu", "0.2"]) == 0
    tight = json.loads(capsys.readouterr().out)
    found = [g for p in tight["pairs"] for g in p["grips"]
             if g["mu_required"] <= 0.2 and g["delta"] <= 30.5]
    assert found
    status, out, _ = check(capsys, str(tri), "--max-mu-required", "0.2", "--max-delta", "30.5")
    assert status == 0 and out.startswith("pass ")
    assert out.rstrip().endswith("; planned with mu lowered to 0.2")
