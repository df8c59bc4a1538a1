"""gripwatch: exact parallel-jaw grips for parts, with live feedback and an archive."""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__", "plan_file"]


def plan_file(path: str, **params: object) -> dict[str, object]:
    """Plan one part file and return the result JSON (see docs/result-format.md).

    Keyword arguments are planner parameters named as in docs/grip-model.md: ``mu``,
    ``epsilon``, ``max_opening``, ``min_opening``, ``corner_angle_deg``, ``rank_by``,
    ``mode``; and ``config`` (a TOML file path) for everything else.
    """
    from gripwatch.pipeline import plan_file as _plan_file

    return _plan_file(path, **params)
