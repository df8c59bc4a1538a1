"""The ``gripwatch`` command's entry point: a Ctrl-C while it loads is kept until the
command has loaded (:mod:`gripwatch.interrupts`), then it interrupts as usual."""

from __future__ import annotations

__all__ = ["main"]


def main() -> int:
    from gripwatch import interrupts

    interrupts.defer()
    try:
        from gripwatch.cli import main as run
    except KeyboardInterrupt:  # another handler was in place, and raised
        return 130
    return run()
