"""A part's grip history: one row per archived revision, with what changed since the last.

Rows come from ``gripwatch.replay.iter_history`` (so history and replay agree on order),
and "what changed" from ``gripwatch.changes.compare``, as in the live terminal view and
the rerun summary. A revision that failed to plan is a row too, with its error; the next
good revision is compared with the last good one before it. A part file's delete, and a
move to another name, are rows of their own (a move on both parts), between revisions.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import PurePath
from typing import Any

from gripwatch.changes import RevisionChange, compare
from gripwatch.replay import ReplayEvent, ReplayItem, ReplayPlan, Session
from gripwatch.text import one_line

__all__ = [
    "FileChange",
    "HistoryRow",
    "PartHistory",
    "part_histories",
    "format_history",
    "history_json",
    "format_time_utc",
]

HASH_CHARS = 12  # enough to tell revisions apart at a glance; --json has the full hash


@dataclass(frozen=True, slots=True)
class FileChange:
    """A row that is no revision: the part's file was ``deleted``, ``moved_away`` to the
    part ``other`` (its file ``other_path``), or ``moved_here`` from it."""

    kind: str
    other: str | None = None
    other_path: str | None = None

    def text(self) -> str:
        file = "" if self.other_path is None else f" ({PurePath(self.other_path).name})"
        if self.kind == "moved_away":
            return f"moved: renamed to {self.other}{file}"
        if self.kind == "moved_here":
            return f"moved here: renamed from {self.other}{file}"
        return "deleted"

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind, "other": self.other, "other_path": self.other_path}


@dataclass(frozen=True, slots=True)
class HistoryRow:
    """One revision. For a plan, ``error`` is None; for an error, the plan fields are None.
    For a ``file_change`` row (no revision), both are None; ``saved_at_ns`` is when the
    change was seen, ``content_hash`` that of the last content read.

    ``best_mu_required`` and ``best_delta`` are exactly as computed (for ``--json``); the text
    table shows ``change.after``'s, where rounding noise is 0.
    """

    revision: int | None
    saved_at_ns: int
    path: str
    content_hash: str | None
    grippable: bool | None
    grips: int | None
    best_mu_required: float | None
    best_delta: float | None
    change: RevisionChange | None
    error: tuple[str, str] | None  # (stage, message)
    session: Session | None = None  # the watcher session that archived it
    file_change: FileChange | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "revision": self.revision,
            "saved_at_ns": self.saved_at_ns,
            "saved_at": format_time_utc(self.saved_at_ns, iso=True),
            "path": self.path,
            "content_hash": self.content_hash,
            "grippable": self.grippable,
            "grips": self.grips,
            "best_mu_required": self.best_mu_required,
            "best_delta": self.best_delta,
            "change": self.change.to_json() if self.change is not None else None,
            "error": (
                None if self.error is None else {"stage": self.error[0], "message": self.error[1]}
            ),
            "session_id": None if self.session is None else self.session.session_id,
            "file_change": None if self.file_change is None else self.file_change.to_json(),
        }


@dataclass(frozen=True, slots=True)
class PartHistory:
    """All revisions of one part, oldest first; ``units`` from its latest plan ("" if none)."""

    name: str
    paths: list[str]
    units: str
    rows: list[HistoryRow]


def format_time_utc(time_ns: int, *, iso: bool = False) -> str:
    """``2026-05-04 13:02:11Z`` (or ISO 8601 ``2026-05-04T13:02:11.123456789Z``)."""
    seconds, nanos = divmod(time_ns, 1_000_000_000)
    if iso:
        return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(seconds)) + f".{nanos:09d}Z"
    return time.strftime("%Y-%m-%d %H:%M:%SZ", time.gmtime(seconds))


def _row(item: ReplayItem) -> HistoryRow:
    if isinstance(item, ReplayPlan):
        change = compare(item.previous, item.result)
        b = change.after_exact
        return HistoryRow(
            revision=item.revision,
            saved_at_ns=item.saved_at_ns,
            path=item.path,
            content_hash=item.content_hash,
            grippable=b.grippable,
            grips=b.grips,
            best_mu_required=b.mu_required,
            best_delta=b.delta,
            change=change,
            error=None,
            session=item.session,
        )
    return HistoryRow(
        revision=item.revision,
        saved_at_ns=item.saved_at_ns,
        path=item.path,
        content_hash=None,
        grippable=None,
        grips=None,
        best_mu_required=None,
        best_delta=None,
        change=None,
        error=(item.stage, item.message),
        session=item.session,
    )


def _file_change_rows(event: ReplayEvent) -> list[tuple[str, HistoryRow]]:
    """(part, row) for each part the event concerns: a move, both names."""

    def row(path: str, change: FileChange) -> HistoryRow:
        return HistoryRow(
            revision=None,
            saved_at_ns=event.time_ns,
            path=path,
            content_hash=event.content_hash,
            grippable=None,
            grips=None,
            best_mu_required=None,
            best_delta=None,
            change=None,
            error=None,
            session=event.session,
            file_change=change,
        )

    if event.kind != "moved" or event.dest_name is None or event.dest_path is None:
        return [(event.name, row(event.path, FileChange("deleted")))]
    away = (event.name, row(event.path, FileChange("moved_away", event.dest_name, event.dest_path)))
    if event.dest_name == event.name:  # another extension of the same part
        return [away]
    return [
        away,
        (event.dest_name, row(event.dest_path, FileChange("moved_here", event.name, event.path))),
    ]


def part_histories(items: Iterable[ReplayItem | ReplayEvent]) -> list[PartHistory]:
    """Group items into one history per part, parts sorted by name.

    A part with no revision (only deletes or moves: a file that was never planned) has
    no history.
    """
    rows: dict[str, list[HistoryRow]] = {}
    paths: dict[str, list[str]] = {}
    units: dict[str, str] = {}
    for item in items:
        if isinstance(item, ReplayEvent):
            for name, row in _file_change_rows(item):
                rows.setdefault(name, []).append(row)
            continue
        rows.setdefault(item.name, []).append(_row(item))
        seen = paths.setdefault(item.name, [])
        if item.path not in seen:
            seen.append(item.path)
        if isinstance(item, ReplayPlan):
            units[item.name] = str(item.result.get("units", ""))
    return [
        PartHistory(name=n, paths=paths[n], units=units.get(n, ""), rows=rows[n])
        for n in sorted(rows)
        if n in paths
    ]


def _num(value: float | None) -> str:
    return "-" if value is None else f"{value:.3g}"


def _cells(row: HistoryRow) -> list[str]:
    rev = "-" if row.revision is None else str(row.revision)
    when = format_time_utc(row.saved_at_ns)
    if row.file_change is not None:
        hash_ = (row.content_hash or "")[:HASH_CHARS]
        text = row.file_change.text()
        if row.file_change.kind == "deleted":  # which file: a part may have two
            text += f" ({PurePath(row.path).name})"
        return [rev, when, hash_, "", "", "", "", text]
    if row.error is not None or row.change is None:
        message = "" if row.error is None else f"error at {row.error[0]}: {row.error[1]}"
        return [rev, when, "", "", "", "", "", message]
    shown = row.change.after  # tidied: a 3e-15 mm delta reads 0, as in `plan`
    return [
        rev,
        when,
        (row.content_hash or "")[:HASH_CHARS],
        "yes" if row.grippable else "no",
        str(row.grips),
        _num(shown.mu_required),
        _num(shown.delta),
        row.change.summary(),
    ]


def _session_marks(rows: list[HistoryRow]) -> list[str]:
    """Per row, the line that goes before it: ``session started ...`` where a new session's
    rows begin, when the rows come from more than one session; else ""."""
    if len({r.session for r in rows}) < 2:
        return [""] * len(rows)
    marks: list[str] = []
    for k, r in enumerate(rows):
        if k > 0 and r.session == rows[k - 1].session:
            marks.append("")
        elif r.session is None:
            marks.append("  session: unknown (a file without a session message)")
        else:
            marks.append(f"  session started {format_time_utc(r.session.started_at_ns)}")
    return marks


def format_history(histories: Iterable[PartHistory]) -> str:
    """The text a reviewer reads: per part a header line and one table row per revision."""
    blocks: list[str] = []
    for h in histories:
        units = f", lengths in {h.units}" if h.units else ""
        head = [
            "rev",
            "saved (UTC)",
            "hash",
            "grippable",
            "grips",
            "best mu_req",
            "best delta",
            "change",
        ]
        table = [head] + [_cells(r) for r in h.rows]
        widths = [max(len(line[i]) for line in table) for i in range(len(head) - 1)]
        right = {0, 4, 5, 6}  # numbers align right
        lines = [one_line(f"{h.name}  ({', '.join(h.paths)}{units})")]
        # revisions count from 1 in every watcher session: where a part's rows come from
        # more than one, a line tells where each session's rows begin
        marks = _session_marks(h.rows)
        for k, line in enumerate(table):
            if k > 0 and marks[k - 1]:
                lines.append(marks[k - 1])
            cells = [
                c.rjust(w) if i in right else c.ljust(w)
                for i, (c, w) in enumerate(zip(line, widths, strict=False))
            ]
            lines.append(one_line("  " + "  ".join(cells) + "  " + line[-1]).rstrip())
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def history_json(
    histories: Iterable[PartHistory], *, files: list[str], notes: list[str]
) -> dict[str, Any]:
    """``gripwatch history --json``: the same rows, full precision and full hashes."""
    return {
        "schema_version": "1",
        "files": files,
        "notes": notes,
        "parts": [
            {
                "name": h.name,
                "paths": h.paths,
                "units": h.units,
                "rows": [r.to_json() for r in h.rows],
            }
            for h in histories
        ],
    }
