"""``gripwatch history FILE.mcap... [--part NAME] [--json]``: each part's grip history."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from gripwatch.commands import add_config_argument
from gripwatch.errors import GripwatchError

__all__ = ["add_archive_inputs", "add_arguments", "read_inputs", "run"]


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


def read_inputs(files: list[Any], part: str | None) -> Any:
    """The archive that ``files`` (files and folders) name, its notes printed.

    Raises ``ArchiveInputError`` when no input could be read as a gripwatch archive (a
    missing path, an empty, damaged or foreign file). A bad file among good ones is only a
    note, and so is a folder that holds no archive yet.
    """
    from gripwatch.archive import read_archive

    archive = read_archive(files, part=part)
    only_folders = all(Path(f).is_dir() for f in files)
    if not archive.sessions and archive.notes and not only_folders:
        raise ArchiveInputError(archive.notes)
    for note in archive.notes:
        print(f"note: {note}", file=sys.stderr)
    return archive


class ArchiveInputError(GripwatchError):
    """No input could be read: each bad one on its own line, ``FILE: problem``."""

    def __init__(self, notes: list[str]) -> None:
        self.notes = notes
        super().__init__("\ngripwatch: ".join(notes))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_archive_inputs(parser)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def run(args: argparse.Namespace) -> int:
    """Print the history; 0 when some revision was found, 1 when none was, 2 when no input
    could be read."""
    from gripwatch.config import load_config
    from gripwatch.history import format_history, history_json, part_histories
    from gripwatch.replay import iter_history

    config = load_config(args.config)
    files = list(args.files) or [config.archive.recordings]
    # the whole archive: a move names the part it came from, which --part leaves out
    archive = read_inputs(files, None)
    histories = part_histories(iter_history(archive, part=args.part))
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
