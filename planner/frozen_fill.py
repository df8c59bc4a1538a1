"""Frozen slotted dataclasses made many at a time.

A frozen dataclass's ``__init__`` sets every field through ``object.__setattr__``;
filling the slots directly takes half the time. A plan makes tens of thousands of grips
and axis choices, so the batch paths make them here. The objects are the same as their
``__init__`` makes (tests/test_planner_grip_rows.py): these classes have no
``__post_init__`` and no defaults that the rows leave out.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, TypeVar

__all__ = ["from_columns"]

T = TypeVar("T")


_FILLERS: dict[type, tuple[Callable[[Any, Any], None], ...]] = {}


def _fillers(cls: type) -> tuple[Callable[[Any, Any], None], ...]:
    found = _FILLERS.get(cls)
    if found is None:
        if "__post_init__" in vars(cls):
            raise TypeError(f"{cls.__name__} has a __post_init__: make it with its __init__")
        found = _FILLERS[cls] = tuple(getattr(cls, name).__set__ for name in vars(cls)["__slots__"])
    return found


def from_columns(cls: type[T], rows: Iterable[tuple[Any, ...]]) -> list[T]:
    """``[cls(*values) for values in rows]``, each row holding every field in order."""
    fill = _fillers(cls)
    new = object.__new__
    out = []
    for values in rows:
        obj = new(cls)
        for set_field, value in zip(fill, values, strict=True):
            set_field(obj, value)
        out.append(obj)
    return out
