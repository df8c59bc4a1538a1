"""``gripwatch history FILE.mcap... [--part NAME] [--json]``: each part's grip history."""

from __future__ import annotations

import argparse
import json
import sys

from gripwatch.commands import add_config_argument

__all__ = ["add_archive_inputs", "add_arguments", "run"]


def add_archive_inputs(parser: argparse.ArgumentParser) -> None:
    """The inputs every archive reader takes: files or folders, ``--part``, ``--config``."""
    parser.add_argument(
        "files",
        nargs="*",
        metavar="FILE.mcap",
        help="archive files or folders of them (default: the config's [archive] recordings)",
    )
    parser.add_argument("--part", metavar="NAME", help="only this part")
    add_config_argument(parser)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_archive_inputs(parser)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def run(args: argparse.Namespace) -> int:
    """Print the history; 0 when some revision was found, 1 when none was."""
    from gripwatch.archive import read_archive
    from gripwatch.config import load_config
    from gripwatch.history import format_history, history_json, part_histories
    from gripwatch.replay import iter_replay

    config = load_config(args.config)
    files = list(args.files) or [config.archive.recordings]
    archive = read_archive(files, part=args.part)
    histories = part_histories(iter_replay(archive, part=args.part))
    for note in archive.notes:
        print(f"note: {note}", file=sys.stderr)
    if args.json:
        data = history_json(histories, files=[str(f) for f in archive.files], notes=archive.notes)
        print(json.dumps(data, indent=2, ensure_ascii=False, allow_nan=False))
    elif histories:
        print(format_history(histories))
    if not histories:
        what = f"part {args.part!r}" if args.part else "any part"
        print(
            f"gripwatch history: no archived revision of {what} in {', '.join(files)}",
            file=sys.stderr,
        )
        return 1
    return 0
