"""The rerun benchmark measures what it says: a 100k-face part, logged and flushed."""

from __future__ import annotations

import math

from gripwatch.bench.rerun import TARGET_MS, run, tube_case


def test_case_is_a_100k_face_part_with_a_realistic_plan() -> None:
    result, (vertices, faces) = tube_case()
    assert faces.shape == (100_000, 3) and vertices.shape == (50_000, 3)
    rings = result["slice"]["rings"]
    assert [r["kind"] for r in rings] == ["outer", "hole"]
    assert len(result["features"]) == sum(len(r["points"]) for r in rings)
    ids = {f["id"] for f in result["features"]}
    for grip in result["grips"]:
        assert set(grip["features"]) <= ids
        # Diametral grips of the tube: through the com, as wide as the outer diameter.
        assert math.isclose(grip["width"], 60.0, rel_tol=1e-6)
        assert abs(grip["p"][0] * grip["q"][1] - grip["p"][1] * grip["q"][0]) < 1e-6


def test_run_reports_one_row() -> None:
    rows = run(quick=True)
    assert len(rows) == 1
    row = rows[0]
    assert set(row) == {"section", "case", "metric", "value", "target"}
    assert row["section"] == "rerun" and row["metric"] == "median_ms"
    assert row["target"] == TARGET_MS == 50.0
    assert math.isfinite(row["value"]) and row["value"] > 0
    assert "100,000-face" in row["case"]
