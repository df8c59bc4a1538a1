"""The terminal view: per part its revision, status, best grip and what changed.

On a terminal it is a table redrawn in place (the most recently changed parts first)
with the last messages below it. Anywhere else (a pipe, a CI log, a file) every
happening is one plain line, the same words as the table.
"""

from __future__ import annotations

import shutil
import sys
import time
from dataclasses import dataclass
from typing import Any, TextIO

from gripwatch.numbers import tidy
from gripwatch.report import why_no_grip
from gripwatch.text import one_line
from gripwatch.watch.records import (
    STAGE_WORDS,
    WHOLE_MESSAGE_STAGES,
    ErrorRecord,
    EventRecord,
    NoteRecord,
    Output,
    PlanRecord,
)

__all__ = ["LiveView", "best_grip_text", "error_text"]


def _num(x: float) -> str:
    return f"{x:.3g}"


def best_grip_text(result: dict[str, Any]) -> str:
    """The rank-1 grip in a few words, e.g. ``4 grips; rank 1 mu_required 0.21, width
    15 mm, 0.3 mm from the com``, or why there is none."""
    grips = result.get("grips") or []
    if not grips:
        return f"no grip ({why_no_grip(result)})"
    units = result.get("units") or ""
    g = grips[0]
    n = len(grips)
    width = f", width {_num(float(g['width']))} {units}".rstrip()
    delta_mm = tidy(float(g["delta"]), float(g.get("width") or 0.0))
    delta = f", {_num(delta_mm)} {units} from the com".rstrip()
    return (
        f"{n} grip{'s' if n != 1 else ''}; rank 1 mu_required "
        f"{_num(tidy(float(g['mu_required'])))}"
        f"{width}{delta}"
    )


def _best_short(result: dict[str, Any]) -> str:
    grips = result.get("grips") or []
    if not grips:
        return "no grip"
    g, units = grips[0], result.get("units") or ""
    width = float(g["width"])
    return (
        f"{len(grips)}: mu {_num(tidy(float(g['mu_required'])))}, "
        f"w {_num(width)}, d {_num(tidy(float(g['delta']), width))} {units}"
    ).rstrip()


def error_text(stage: str, message: str) -> str:
    """An error in plain words: what failed, then the detail."""
    words = STAGE_WORDS.get(stage, stage)
    if not message:
        return words
    return message if stage in WHOLE_MESSAGE_STAGES else f"{words}: {message}"


@dataclass(slots=True)
class _Row:
    name: str
    revision: int = 0
    status: str = ""
    best: str = ""
    change: str = ""
    updated: float = 0.0


class LiveView(Output):
    """Writes the view to ``out``; ``tty`` None means ask ``out.isatty()``.

    ``redraw_s`` is the shortest time between two redraws of the table; ``size`` the
    table's (columns, lines), by default the terminal's.
    """

    def __init__(
        self,
        out: TextIO | None = None,
        *,
        tty: bool | None = None,
        redraw_s: float = 0.1,
        size: tuple[int, int] | None = None,
    ) -> None:
        self._out = out if out is not None else sys.stdout
        self._tty = bool(self._out.isatty()) if tty is None else tty
        self._rows: dict[str, _Row] = {}
        self._messages: list[str] = []
        self._drawn_lines = 0
        self._dirty = False
        self._last_draw = 0.0
        self._redraw_s = redraw_s
        self._size = size  # (columns, lines); None: the terminal's

    # -- records ----------------------------------------------------------------------

    def plan(self, rec: PlanRecord) -> None:
        row = self._row(rec.name)
        row.revision, row.status = rec.revision, "planned"
        row.best = _best_short(rec.result)
        row.change = rec.change.summary()
        warnings = rec.result.get("warnings") or []
        self._say(
            f"{rec.name} r{rec.revision}: {best_grip_text(rec.result)}; {row.change}"
            + "".join(f" [warning: {w}]" for w in warnings),
            row,
        )

    def error(self, rec: ErrorRecord) -> None:
        row = self._row(rec.name)
        row.revision, row.status = rec.revision, "error"
        row.change = error_text(rec.stage, rec.message)
        self._say(f"{rec.name} r{rec.revision}: error: {row.change} ({rec.path})", row)

    def event(self, rec: EventRecord) -> None:
        row = self._row(rec.name)
        if rec.kind == "unchanged":
            row.status = "unchanged"
            self._say(f"{rec.name}: saved again, content unchanged ({rec.path.name})", row)
        elif rec.kind == "deleted":
            row.status = "deleted"
            self._say(f"{rec.name}: deleted ({rec.path})", row)
        elif rec.kind == "moved":
            row.status = f"renamed to {rec.dest_name}"
            self._say(
                f"{rec.name}: renamed to {rec.dest_name} ({rec.path} -> {rec.dest_path})", row
            )
        else:
            self._touch(row)

    def note(self, rec: NoteRecord) -> None:
        self._say(rec.text)

    def status(self, key: str, name: str, status: str) -> None:
        row = self._row(name)
        row.status = status
        self._touch(row)

    def tick(self, now: float) -> None:
        if self._tty and self._dirty and time.monotonic() - self._last_draw >= self._redraw_s:
            self._draw()

    def close(self) -> None:
        if self._tty and self._dirty:
            self._draw()

    # -- drawing ----------------------------------------------------------------------

    def _row(self, name: str) -> _Row:
        row = self._rows.get(name)
        if row is None:
            row = self._rows[name] = _Row(name)
        return row

    def _touch(self, row: _Row) -> None:
        row.updated = time.monotonic()
        self._dirty = True

    def _say(self, line: str, row: _Row | None = None) -> None:
        line = one_line(line)
        if not self._tty:
            print(line, file=self._out, flush=True)
            return
        self._messages = (self._messages + [line])[-5:]
        if row is not None:
            self._touch(row)
        self._dirty = True
        self.tick(time.monotonic())

    def _draw(self) -> None:
        columns, height = self._size or shutil.get_terminal_size((100, 30))
        width = max(40, columns)
        room = max(3, height - len(self._messages) - 4)
        rows = sorted(self._rows.values(), key=lambda r: r.updated, reverse=True)
        shown, hidden = rows[:room], len(rows) - min(room, len(rows))
        lines = [f"{'PART':<24} {'REV':>4}  {'STATUS':<10} {'GRIPS: BEST':<34} CHANGE"]
        for r in shown:
            rev = f"r{r.revision}" if r.revision else "-"
            name = one_line(r.name)
            lines.append(
                f"{name[:24]:<24} {rev:>4}  {r.status[:10]:<10} {r.best[:34]:<34} "
                f"{one_line(r.change)}"
            )
        if hidden:
            lines.append(f"... and {hidden} more parts")
        lines.append("")
        lines.extend(self._messages)
        text = "".join(line[:width] + "\x1b[K\n" for line in lines)
        up = f"\x1b[{self._drawn_lines}F" if self._drawn_lines else ""
        self._out.write(up + text + "\x1b[J")
        self._out.flush()
        self._drawn_lines = len(lines)
        self._dirty = False
        self._last_draw = time.monotonic()
