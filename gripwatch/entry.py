"""The ``gripwatch`` command's entry point.

Loading gripwatch (numpy, shapely, the planner) takes about half a second, and a Ctrl-C in
that time used to print a traceback from whichever import it interrupted. Here it is a
quiet exit with status 130, as a Ctrl-C during a command is.
"""

from __future__ import annotations

__all__ = ["main"]


def main() -> int:
    try:
        from gripwatch.cli import main as run
    except KeyboardInterrupt:
        return 130
    return run()
