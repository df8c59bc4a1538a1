"""Text for a terminal line: names and messages that cannot break or redraw it."""

from __future__ import annotations

__all__ = ["one_line", "plural"]

# A file may be named "a\nb.stl" and a loader's message may hold a newline or a terminal
# escape: shown raw, one happening would take two lines, or recolour the terminal.
# Backslashes are escaped too, so that a file named "a\\nb.stl" reads differently.
_ESCAPES = {c: repr(chr(c))[1:-1] for c in [*range(0x20), 0x7F]} | {ord("\\"): "\\\\"}


def one_line(text: str) -> str:
    """``text`` with its control characters as escapes (a newline as ``\\n``)."""
    return text.translate(_ESCAPES)


def plural(n: int, word: str, words: str = "") -> str:
    """``1 hole``, ``2 holes``; ``words`` for an irregular plural (``vertices``)."""
    return f"{n} {word if n == 1 else (words or word + 's')}"
