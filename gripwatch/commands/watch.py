"""``gripwatch watch DIR``: re-plan every part saved into a CAD export folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from gripwatch.commands import add_config_argument

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from gripwatch.sinks import add_sink_arguments

    parser.add_argument("folder", type=Path, metavar="DIR", help="the export folder to watch")
    parser.add_argument(
        "--recordings",
        type=Path,
        metavar="DIR",
        default=None,
        help="where the MCAP archive and the .rrd recording go (default: [archive].recordings)",
    )
    add_config_argument(parser)
    parser.add_argument(
        "--polling",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="use the polling observer (network shares; default: [watch].polling)",
    )
    add_sink_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from gripwatch.config import load_config
    from gripwatch.errors import PartError
    from gripwatch.watch.session import archive_files, open_session, print_notes, stop_on_signals

    config = load_config(args.config)
    folder: Path = args.folder
    if not folder.is_dir():
        problem = "is not a folder" if folder.exists() else "no such folder"
        raise PartError(folder, problem, stage="read")
    recordings = args.recordings or Path(config.archive.recordings)
    # The handlers come first: a stop while the archive and the recording open is kept.
    with stop_on_signals() as stops, open_session(
        folder, config, args=args, recordings=recordings, command="watch", polling=args.polling
    ) as session:
        print_notes(session.notes)
        stops.attach(session.service)
        status = session.service.run()
    print(f"archive: {archive_files(session.mcap_paths)[0]}", flush=True)
    if session.rrd_path is not None:
        print(session.rrd_line(), flush=True)
    return status
