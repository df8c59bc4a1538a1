"""Typed errors. Every error raised by gripwatch derives from :class:`GripwatchError`.

Each subclass keeps the values involved as attributes and builds its message from them,
so a caller can both print a one-line message and inspect what went wrong.
"""

from __future__ import annotations

__all__ = [
    "GripwatchError",
    "InvalidGeometryError",
    "InvalidParameterError",
    "OpeningsClashError",
]


class GripwatchError(Exception):
    """Base class of every error gripwatch raises on purpose."""


class InvalidGeometryError(GripwatchError, ValueError):
    """A slice that cannot be planned: self-intersecting, degenerate, non-finite, ...

    Attributes
    ----------
    problem : str
        What is wrong, in words a part designer understands.
    where : str
        Which ring or vertex, if known ("" otherwise).
    """

    def __init__(self, problem: str, where: str = "") -> None:
        self.problem = problem
        self.where = where
        super().__init__(f"{problem} ({where})" if where else problem)


class InvalidParameterError(GripwatchError, ValueError):
    """A planner parameter outside its domain (mu < 0, NaN, min_opening > max_opening, ...)."""

    def __init__(self, name: str, value: object, requirement: str) -> None:
        self.name = name
        self.value = value
        self.requirement = requirement
        super().__init__(f"parameter {name} = {value!r}: {requirement}")


class OpeningsClashError(InvalidParameterError):
    """``min_opening`` above ``max_opening``: two parameters that are each valid but not
    together. Both values are kept, since each may have been set in a different place.
    """

    def __init__(self, min_opening: object, max_opening: float) -> None:
        self.max_opening = max_opening
        super().__init__(
            "min_opening", min_opening, f"must not exceed max_opening = {max_opening}"
        )
