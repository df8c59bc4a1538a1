"""Errors at gripwatch's edges: files, configs, archives. All derive from GripwatchError."""

from __future__ import annotations

from pathlib import Path

from planner.errors import (
    GripwatchError,
    InvalidGeometryError,
    InvalidParameterError,
    OpeningsClashError,
)

__all__ = [
    "GripwatchError",
    "InvalidGeometryError",
    "InvalidParameterError",
    "OpeningsClashError",
    "ConfigError",
    "PartError",
    "SinkError",
]


class ConfigError(GripwatchError):
    """A config file that cannot be used: its file, the key and the problem."""

    def __init__(self, file: str | Path, key: str, problem: str) -> None:
        self.file = str(file)
        self.key = key
        self.problem = problem
        where = f"{self.file}: {key}" if key else self.file
        super().__init__(f"{where}: {problem}")


class PartError(GripwatchError):
    """A part file that cannot be planned: the file, the stage and the problem.

    ``stage`` is one of "read", "load", "com", "slice", "plan".
    """

    def __init__(self, path: str | Path, problem: str, *, stage: str = "load") -> None:
        self.path = str(path)
        self.problem = problem
        self.stage = stage
        super().__init__(f"{self.path}: {problem}")


class SinkError(GripwatchError, ValueError):
    """A rerun sink setting that cannot be used: the option, its value and the problem."""

    def __init__(self, option: str, value: object, problem: str) -> None:
        self.option = option
        self.value = value
        self.problem = problem
        super().__init__(f"{option} {value!r}: {problem}")
