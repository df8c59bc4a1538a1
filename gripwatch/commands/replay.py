"""``gripwatch replay FILE.mcap... [--part NAME] [sink flags]``: archived plans into rerun.

Plans are re-logged through the live logger on their original ``revision`` and
``saved_at`` timelines, never re-planned: the recording shows what was planned then.
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from gripwatch.sinks import add_sink_arguments

    parser.add_argument(
        "files", nargs="*", metavar="FILE.mcap",
        help="archive files or folders of them (default: the config's [archive] recordings)",
    )
    parser.add_argument("--part", metavar="NAME", help="only this part")
    parser.add_argument("--config", metavar="FILE", help="gripwatch TOML config")
    add_sink_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Replay; 0 when something was replayed, 1 when the files hold nothing to replay."""
    from gripwatch.archive import read_archive
    from gripwatch.config import load_config
    from gripwatch.replay import iter_replay, log_replay
    from gripwatch.rerun_log import PlanLogger
    from gripwatch.sinks import Recording, SinkOptions

    config = load_config(args.config)
    files = list(args.files) or [config.archive.recordings]
    archive = read_archive(files, part=args.part)
    for note in archive.notes:
        print(f"note: {note}", file=sys.stderr)
    items = list(iter_replay(archive, part=args.part))
    if not items:
        what = f"part {args.part!r}" if args.part else "any part"
        print(f"gripwatch replay: no archived plan or error of {what} in {', '.join(files)}",
              file=sys.stderr)
        return 1
    options = SinkOptions.resolve(args, config.rerun, default_rrd=None)
    with Recording(options, application_id="gripwatch") as recording:
        logger = PlanLogger(recording, top_n=config.rerun.top_n)
        counts = log_replay(items, logger)
    print(f"replayed {counts.plans} plan{'s' if counts.plans != 1 else ''} and "
          f"{counts.errors} error{'s' if counts.errors != 1 else ''} of {counts.parts} "
          f"part{'s' if counts.parts != 1 else ''} from {len(archive.files)} "
          f"file{'s' if len(archive.files) != 1 else ''}")
    return 0
