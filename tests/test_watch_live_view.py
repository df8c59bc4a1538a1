"""The terminal view: plain lines without a terminal, a redrawn table on one."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from gripwatch.changes import compare
from gripwatch.watch.live_view import LiveView, best_grip_text, error_text
from gripwatch.watch.records import ErrorRecord, EventRecord, NoteRecord, PlanRecord


def grip(p: list[float], q: list[float], mu: float, delta: float, width: float) -> dict[str, Any]:
    return {"p": p, "q": q, "mu_required": mu, "delta": delta, "width": width}


def result(grips: list[dict[str, Any]]) -> dict[str, Any]:
    return {"units": "mm", "params": {"epsilon": 0.5}, "warnings": [],
            "slice": {"rings": [{"points": [[0, 0], [100, 0], [100, 50], [0, 50]]}]},
            "grips": grips, "part": {"name": "bracket"}}


BEFORE = result([
    grip([10, 0], [10, 50], 0.21, 1.0, 50.0), grip([30, 0], [30, 50], 0.3, 2.0, 50.0),
    grip([50, 0], [50, 50], 0.4, 3.0, 50.0), grip([0, 10], [100, 10], 0.5, 4.0, 100.0),
])
AFTER = result([grip([0, 10], [100, 10], 0.34, 0.0, 100.0)])


def plan_record(revision: int, res: dict[str, Any], prev: dict[str, Any] | None) -> PlanRecord:
    return PlanRecord("bracket.stl", "bracket", Path("/x/bracket.stl"), revision, "h", 10, 0,
                      res, None, prev, compare(prev, res), 0.01)


def test_plain_lines_say_revision_best_grip_and_change() -> None:
    out = io.StringIO()
    view = LiveView(out, tty=False)
    view.plan(plan_record(1, BEFORE, None))
    view.plan(plan_record(2, AFTER, BEFORE))
    view.error(ErrorRecord("bracket.stl", "bracket", Path("/x/bracket.stl"), 3, 0, "load",
                           "not an STL file"))
    view.event(EventRecord("bracket.stl", "bracket", Path("/x/bracket.stl"), "unchanged", "h", 1))
    view.note(NoteRecord("a.stl", "ignored a.stl: it links to /elsewhere"))
    view.close()
    lines = out.getvalue().splitlines()
    assert lines[0] == ("bracket r1: 4 grips; rank 1 mu_required 0.21, width 50 mm, 1 mm from the "
                        "com; first revision")
    assert lines[1].startswith("bracket r2: 1 grip; rank 1 mu_required 0.34")
    assert lines[1].endswith("lost 3 grips; best mu_required 0.21 → 0.34 (worse); "
                             "best delta 1 → 0 (better)")
    assert lines[2] == ("bracket r3: error: could not load the part: not an STL file "
                        "(/x/bracket.stl)")
    assert lines[3] == "bracket: saved again, content unchanged (bracket.stl)"
    assert lines[4] == "ignored a.stl: it links to /elsewhere"
    assert "\x1b" not in out.getvalue()


def test_the_terminal_table_is_redrawn_in_place() -> None:
    out = io.StringIO()
    view = LiveView(out, tty=True, redraw_s=0.0, size=(300, 40))
    view.plan(plan_record(1, BEFORE, None))
    first = out.getvalue()
    view.plan(plan_record(2, AFTER, BEFORE))
    view.close()
    second = out.getvalue()[len(first):]
    assert first.splitlines()[0].startswith("PART")
    assert "\x1b[" not in first.split("\n")[0][:4]  # the first draw does not move up
    drawn = first.count("\n")
    assert second.startswith(f"\x1b[{drawn}F")  # the next one overwrites it
    row = next(line for line in second.split("\n") if line.startswith("bracket "))
    assert row.split()[:3] == ["bracket", "r2", "planned"]
    assert "1: mu 0.34, w 100, d 0 mm" in row and "lost 3 grips" in row


def test_words_for_results_and_errors() -> None:
    assert best_grip_text(result([])) == "no grip (no pair passes the friction test)"
    # the line said only "no grip", where plan and check say why
    blocked = {"grips": [], "pairs": [{"reason": r} for r in ["accessibility", "epsilon"] * 2]}
    blocked["pairs"].append({"reason": "accessibility", "grips": []})
    assert best_grip_text(blocked) == "no grip (pairs ruled out 3 by accessibility, 2 by epsilon)"
    assert error_text("timeout", "") == "planning took too long"
    assert error_text("unknown-stage", "x") == "unknown-stage: x"


def test_a_newline_or_escape_in_a_name_or_message_stays_on_its_line() -> None:
    # A file may be named "a\nb.stl", and a loader's message may hold a newline: each
    # happening used to break into two lines (a terminal escape would redraw the screen).
    odd = Path("/x/a\nb.stl")
    plain = io.StringIO()
    view = LiveView(plain, tty=False)
    view.error(ErrorRecord("a\nb.stl", "a\nb", odd, 1, 0, "load", "bad\nheader \x1b[2J"))
    view.close()
    assert plain.getvalue() == ("a\\nb r1: error: could not load the part: bad\\nheader "
                                "\\x1b[2J (/x/a\\nb.stl)\n")
    table = io.StringIO()
    view = LiveView(table, tty=True, size=(100, 30))
    view.error(ErrorRecord("a\nb.stl", "a\nb", odd, 1, 0, "load", "bad\nheader"))
    view.close()
    drawn = table.getvalue()
    assert "a\\nb" in drawn and "\x1b[2J" not in drawn
    assert drawn.count("\n") == drawn.count("\x1b[K\n")  # every line break is the view's own
