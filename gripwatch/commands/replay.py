"""``gripwatch replay FILE.mcap... [--part NAME] [sink flags]``: archived plans into rerun.

Plans are re-logged through the live logger on their original ``revision`` and
``saved_at`` timelines, never re-planned: the recording shows what was planned then.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from gripwatch.commands.history import add_archive_inputs
    from gripwatch.sinks import add_sink_arguments

    add_archive_inputs(parser)
    add_sink_arguments(parser)


_NOWHERE = (
    "gripwatch replay: nowhere to replay to: give --rrd FILE, --spawn, "
    "--serve [HOST:]PORT or --connect URL (or set one in [rerun])"
)


def run(args: argparse.Namespace) -> int:
    """Replay; 0 when something was replayed, 1 when the files hold nothing to replay, 2
    when no input could be read or there is nowhere to replay to."""
    from gripwatch.commands.history import read_inputs
    from gripwatch.config import load_config
    from gripwatch.replay import iter_replay, log_replay
    from gripwatch.rerun_log import PlanLogger
    from gripwatch.sinks import Recording, SinkOptions

    config = load_config(args.config)
    options = SinkOptions.resolve(args, config.rerun, default_rrd=None, source=config.source)
    if not options.any:
        print(_NOWHERE, file=sys.stderr)
        return 2
    files = list(args.files) or [config.archive.recordings]
    archive = read_inputs(files, args.part)
    items = list(iter_replay(archive, part=args.part))
    if not items:
        what = f"part {args.part!r}" if args.part else "any part"
        print(
            f"gripwatch replay: no archived plan or error of {what} in {', '.join(files)}",
            file=sys.stderr,
        )
        return 1
    with Recording(options, application_id="gripwatch") as recording:
        if not recording.live:  # e.g. --spawn alone on a machine without a display
            for note in recording.notes:
                print(f"note: {note}", file=sys.stderr)
            print(_NOWHERE, file=sys.stderr)
            return 2
        logger = PlanLogger(recording, top_n=config.rerun.top_n)
        counts = log_replay(items, logger)
        for note in recording.notes:
            print(f"note: {note}", file=sys.stderr)
        print(
            f"replayed {_n(counts.plans, 'plan')} and {_n(counts.errors, 'error')} of "
            f"{_n(counts.parts, 'part')} from {_files_read(archive)}"
        )
        if options.serve:
            _serve_until_interrupted(recording.viewer_url)
    if recording.file_error is not None:  # a full disk: the archive itself is untouched
        raise recording.file_error
    if options.rrd:  # where it went, as plan says it
        from gripwatch.sinks import rrd_hint

        print(f"wrote {options.rrd}; {rrd_hint(options.rrd)}", file=sys.stderr)
    return 0


def _files_read(archive: Any) -> str:
    """``3 files``, or ``3 files (2 others not read, see the notes)``."""
    read = len(archive.files) - len(archive.unread)
    if not archive.unread:
        return _n(read, "file")
    others = f"{len(archive.unread)} other{'' if len(archive.unread) == 1 else 's'}"
    return f"{_n(read, 'file')} ({others} not read, see the notes)"


def _n(count: int, word: str) -> str:
    return f"{count} {word}{'' if count == 1 else 's'}"


def _serve_until_interrupted(url: str) -> None:
    # the web viewer lives as long as the recording: keep it up until the user is done
    from gripwatch.webviewer import wait_until_stopped

    wait_until_stopped(f"serving the replay at {url}; press Ctrl-C to stop")
