"""The archive's error: one line naming the file (or the call) and the problem."""

from __future__ import annotations

from pathlib import Path

from planner.errors import GripwatchError

__all__ = ["ArchiveError"]


class ArchiveError(GripwatchError):
    """An archive that cannot be written as asked.

    Parameters
    ----------
    where : the file, or the writer call, that the problem is about.
    problem : what is wrong, naming the values involved.
    """

    def __init__(self, where: str | Path, problem: str) -> None:
        self.where = str(where)
        self.problem = problem
        super().__init__(f"{self.where}: {problem}")
