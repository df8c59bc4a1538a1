"""The ``gripwatch`` command: ``main(argv=None) -> int``, called in-process by tests.

Each subcommand lives in its own module under ``gripwatch.commands`` with two functions,
``add_arguments(parser)`` and ``run(args) -> int``; heavy imports stay inside ``run`` so
``gripwatch --help`` is quick.
"""

from __future__ import annotations

import argparse
import importlib
import select
import sys
from collections.abc import Sequence
from typing import TextIO, cast

from gripwatch import __version__, interrupts
from gripwatch.errors import GripwatchError
from gripwatch.stdout_guard import GuardedStdout, stdout_to_null

__all__ = ["main", "build_parser"]

# subcommand -> (module under gripwatch.commands, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "plan": ("plan", "plan grips for parts (GeoJSON slices or mesh files)"),
    "watch": ("watch", "watch a CAD export folder and re-plan every saved part"),
    "demo": ("demo", "run the watcher on a scripted sequence of bundled part saves"),
    "replay": ("replay", "re-log archived plans from MCAP files into rerun"),
    "history": ("history", "print each part's grip history from MCAP files"),
    "check": ("check", "exit non-zero when a part has no grip within the thresholds"),
    "bench": ("bench", "measure planner, loading, logging and watcher speed"),
}


class _SubcommandParser(argparse.ArgumentParser):
    """A subcommand's parser that reports its own unknown arguments.

    argparse hands a subparser's leftovers up to the top-level parser, whose error shows
    ``usage: gripwatch [-h] [--version] COMMAND ...``; the subcommand's usage is the one
    that lists the flag the user meant.
    """

    # typeshed's overloads are generic in the namespace; only plain Namespaces come here
    def parse_known_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        parsed, extras = super().parse_known_args(args, namespace)
        if extras:
            self.error(f"unrecognized arguments: {' '.join(extras)}")  # exits with status 2
        return parsed, extras


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gripwatch",
        description="Parallel-jaw grip feedback for part designers.",
    )
    parser.add_argument("--version", action="version", version=f"gripwatch {__version__}")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=_SubcommandParser
    )
    for name, (module_name, help_text) in COMMANDS.items():
        module = importlib.import_module(f"gripwatch.commands.{module_name}")
        p = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one gripwatch command; returns the exit status.

    Known errors print one line, ``gripwatch: <file>: <problem>``, and return 2.
    """
    try:
        parser = build_parser()
        args = parser.parse_args(list(argv) if argv is not None else None)
        interrupts.resume()  # a Ctrl-C that came while the modules loaded: now
    except KeyboardInterrupt:  # quiet, as during the command
        return 130
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    if sys.stdout is None:  # closed (`>&-`) or absent: print() writes nowhere, as before
        return _run(args)
    guard = GuardedStdout(sys.stdout)  # a full disk under `> out.json`: one line
    sys.stdout = cast(TextIO, guard)
    try:
        status = _run(args)
        guard.flush()  # what the command left in the buffer fails here, not at exit
    except BrokenPipeError:
        if not _stdout_gone():
            raise  # another pipe broke (a bug): its traceback, not a silent exit 0
        # the reader of our output went away (e.g. `| head`): not an error of ours; what
        # is still buffered goes to the null device, so the exit's flush cannot fail
        stdout_to_null()
        sys.stderr.close()
        return 0
    finally:
        sys.stdout = guard.stream
    if guard.error is not None:  # said on stderr when it happened
        return 2
    return status


def _run(args: argparse.Namespace) -> int:
    """The command's status; a known error as its one line on stderr and status 2."""
    try:
        return int(args._run(args))
    except GripwatchError as exc:
        print(f"gripwatch: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


def _stdout_gone() -> bool:
    """Whether standard output is a pipe or socket whose reader has gone away."""
    try:
        sys.stdout.flush()
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poller.poll(0))
    except (OSError, ValueError, AttributeError):  # the write failed, or no fd to ask
        return True


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
