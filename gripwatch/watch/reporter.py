"""From what the watcher learns to records: revision numbers, comparisons, the outputs.

The service decides what happened to a file; this numbers each part's revisions within
the session (revision n is the n-th saved content of the part that was planned or
failed), keeps each part's last plan to say what changed, counts, and hands every
record to every output in turn, in order.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from gripwatch.changes import compare
from gripwatch.watch.records import ErrorRecord, Output, PlanRecord
from gripwatch.watch.workers import Done

__all__ = ["Reporter"]


class Reporter:
    """The outputs of one watcher session, and what the records need to remember."""

    def __init__(self, outputs: Sequence[Output]) -> None:
        self.outputs = list(outputs)
        self.counts = {"planned": 0, "errors": 0, "unchanged": 0, "deleted": 0, "moved": 0}
        self._revisions: dict[str, int] = {}
        self._last_result: dict[str, dict[str, Any]] = {}

    def send(self, method: str, rec: Any) -> None:
        """``rec`` to every output's ``method`` (event, plan, error, note)."""
        for o in self.outputs:
            getattr(o, method)(rec)

    def status(self, key: str, name: str, status: str) -> None:
        for o in self.outputs:
            o.status(key, name, status)

    def _next_revision(self, name: str) -> int:
        revision = self._revisions.get(name, 0) + 1
        self._revisions[name] = revision
        return revision

    def plan(
        self, *, key: str, name: str, path: Path, sha256: str, size: int, saved_at_ns: int,
        done: Done,
    ) -> None:
        """A plan of the part's next revision, compared with its previous plan."""
        result = done.result  # part.name set by the worker
        previous = self._last_result.get(name)
        self._last_result[name] = result
        self.counts["planned"] += 1
        self.send(
            "plan",
            PlanRecord(
                key,
                name,
                path,
                self._next_revision(name),
                sha256,
                size,
                saved_at_ns,
                result,
                done.mesh,
                previous,
                compare(previous, result),
                done.seconds,
                done.result_json,
            ),
        )

    def error(
        self, *, key: str, name: str, path: Path, saved_at_ns: int, stage: str, message: str,
        sha256: str = "", detail: str = "",
    ) -> None:
        """The part's next revision failed at ``stage``; a bug's traceback to stderr."""
        self.counts["errors"] += 1
        if detail:
            print(detail, file=sys.stderr, flush=True)
        self.send(
            "error",
            ErrorRecord(
                key,
                name,
                path,
                self._next_revision(name),
                saved_at_ns,
                stage,
                message,
                sha256,
                detail,
            ),
        )

    def close(self) -> None:
        for o in self.outputs:
            o.close()

    def tick(self, now: float) -> None:
        for o in self.outputs:
            o.tick(now)
