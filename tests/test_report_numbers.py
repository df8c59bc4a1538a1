"""Text for people shows rounding noise far below the part's size as 0; the JSON keeps it."""

from __future__ import annotations

from typing import Any

from gripwatch.commands.check import evaluate
from gripwatch.config import CheckSettings
from gripwatch.numbers import part_scale, tidy
from gripwatch.report import format_plan
from gripwatch.watch.live_view import best_grip_text


def _result(com: list[float], p: list[float], mu: float, delta: float) -> dict[str, Any]:
    grip = {"rank": 1, "features": ["r0e0", "r0e2"], "mode": "squeeze", "p": p,
            "q": [p[0], 40.0], "width": 40.0, "phi_deg": 0.0, "friction_use": 0.0,
            "mu_required": mu, "delta": delta, "torque": None, "objective": "both",
            "perturbed": False}
    square = [[-20.0, 0.0], [20.0, 0.0], [20.0, 40.0], [-20.0, 40.0]]
    return {"part": {"name": "square"}, "units": "mm", "warnings": [], "pairs": [],
            "counts": {"grips": 1, "pairs_total": 6, "pairs_friction_ok": 2},
            "slice": {"com": com, "com_in_material": True,
                      "rings": [{"id": 0, "polygon": 0, "kind": "outer", "points": square}]},
            "grips": [grip]}


def test_noise_next_to_the_part_reads_as_zero_and_real_values_do_not() -> None:
    noisy = format_plan(_result([4.056e-18, 20.0], [-2.449e-16, 0.0], 1.776e-15, 1.394e-17))
    assert "com (0, 20) mm" in noisy
    assert "(0, 0) " in noisy and "e-1" not in noisy
    # a value of 1e-9 on a 40 mm part is far more than noise: it stays
    real = format_plan(_result([1e-9, 20.0], [3e-9, 0.0], 0.0, 2e-9))
    assert "com (1e-09, 20) mm" in real and "(3e-09, 0)" in real and " 2e-09 " in real


def test_check_and_the_watch_line_say_zero_for_noise() -> None:
    result = _result([0.0, 20.0], [0.0, 0.0], 1.776e-15, 1.394e-17)
    verdict = evaluate(result, CheckSettings(max_mu_required=0.5))
    assert verdict.passed and "best mu_required 0, delta 0 mm" in verdict.reason
    assert best_grip_text(result) == "1 grip; rank 1 mu_required 0, width 40 mm, 0 mm from the com"


def test_the_rule() -> None:
    assert part_scale(_result([0.0, 0.0], [0.0, 0.0], 0.0, 0.0)) == 40.0
    assert tidy(3.9e-11, 40.0) == 0.0 and tidy(4.1e-11, 40.0) == 4.1e-11
    assert tidy(9e-13) == 0.0 and tidy(1.1e-12) == 1.1e-12 and tidy(-5e-13, 0.1) == 0.0


def test_coordinates_print_at_full_precision() -> None:
    # SPEC section 5: "Print coordinates at full precision." Every digit reads back exactly.
    x = 31.459459459459456
    text = format_plan(_result([x, 9.64864864864865], [x, 0.0], 0.0, 0.0))
    assert f"com ({x!r}, 9.64864864864865) mm" in text
    assert f"({x!r}, 0) " in text and f"({x!r}, 40) " in text
    assert float(repr(x)) == x


def test_no_row_shown_of_a_grippable_plan_is_not_a_verdict() -> None:
    # a table of 0 rows said "not grippable: no pair passes the friction test"
    result = _result([0.0, 20.0], [0.0, 0.0], 0.0, 0.0)
    lines = format_plan(result, top_n=0).splitlines()
    assert lines[1:] == ["  1 grip not shown (--all or --json for every grip)"]
    assert format_plan({**result, "grips": []}, top_n=0).splitlines()[1:] == [
        "  not grippable: no pair passes the friction test"
    ]


def test_torque_of_a_noise_delta_reads_as_zero_as_the_delta_does() -> None:
    # 1008_radial_480.ply's best grip read delta 0, torque 1.041e-22 N·m
    noisy = _result([0.0, 20.0], [0.0, 0.0], 0.0, 1.394e-17)
    noisy["grips"][0]["torque"] = 1.041e-22
    row = format_plan(noisy).splitlines()[-1].split()
    assert row[-3:] == ["0", "0", "both"]  # delta, torque N·m, objective
    real = _result([0.0, 20.0], [0.0, 0.0], 0.0, 2e-9)  # 2e-9 mm on 40 mm is no noise
    real["grips"][0]["torque"] = 1.5e-14
    assert format_plan(real).splitlines()[-1].split()[-3:] == ["2e-09", "1.5e-14", "both"]
