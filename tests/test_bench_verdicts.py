"""The bench's verdict beside each target: measured against the bound it names."""

from __future__ import annotations

import json

from gripwatch.commands.bench import _fmt, _json, verdicts


def test_each_target_is_judged_against_its_own_measurement() -> None:
    row = {"section": "planner", "case": "gear-4096", "median_ms": 48000.0, "peak_mb": 778.0,
           "target_ms": None, "target_peak_mb": 1024.0}
    assert verdicts(row) == ["met"]
    row = {**row, "case": "gear-1024", "median_ms": 4200.0, "target_ms": 1000.0,
           "target_peak_mb": None}
    assert verdicts(row) == ["NOT MET"]
    both = {**row, "peak_mb": 2000.0, "target_peak_mb": 1024.0, "median_ms": 1000.0}
    assert verdicts(both) == ["met", "NOT MET"]  # at the target is met


def test_value_rows_growth_rows_and_rows_without_a_measurement() -> None:
    assert verdicts({"metric": "median_ms", "value": 189.0, "target": 500.0}) == ["met"]
    assert verdicts({"metric": "median_ms", "value": 1110.0, "target": 300}) == ["NOT MET"]
    assert verdicts({"growth_exponent": 1.54, "target": 2.5}) == ["met"]
    assert verdicts({"growth_exponent": 2.6, "target": 2.5}) == ["NOT MET"]
    assert verdicts({"metric": "median_ms", "value": None, "target": None}) == []
    assert verdicts({"metric": "median_ms", "value": 12.0, "target": None}) == []


def test_the_text_row_ends_with_its_verdicts() -> None:
    row = {"section": "planner", "case": "star-71", "median_ms": 92.0, "target_ms": 5.0}
    assert _fmt(row).endswith("median_ms=92  target_ms=5  -> NOT MET")
    assert "->" not in _fmt({"section": "parts", "case": "x", "value": 3.0, "target": None})


def test_a_long_case_name_keeps_the_columns() -> None:
    short = _fmt({"section": "parts", "case": "gear-100k", "value": 3.0})
    long = _fmt({"section": "parts", "case": "94035A202_shoulder_screw.STEP", "value": 3.0})
    first, second = long.splitlines()
    assert first == "parts    94035A202_shoulder_screw.STEP"
    assert second.index("value=3") == short.index("value=3")


def test_json_rows_carry_their_verdict() -> None:
    row = {"section": "planner", "case": "gear-1024", "median_ms": 4200.0, "target_ms": 1000.0,
           "peak_mb": 300.0, "target_peak_mb": 1024.0}
    assert json.loads(_json(row)) == {**row, "verdict": "NOT MET, met"}
    plain = {"section": "parts", "case": "x", "value": 3.0, "target": None}
    assert json.loads(_json(plain)) == plain
