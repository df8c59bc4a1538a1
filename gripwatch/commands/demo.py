"""``gripwatch demo``: the watcher on a scripted sequence of saves of bundled parts.

It makes a temporary export folder, starts the watcher on it, saves the bundled parts
into it the way CAD tools do (a bracket that gains a pocket, loses a flat and gets a
hole; a spacer that gets a bore; a save of unchanged content; one corrupt save), then
prints each part's grip history and says how to open the ``.mcap`` archive and the
``.rrd`` recording it leaves in the recordings folder. Nothing else is needed.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import threading
import time
from collections import Counter
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from gripwatch.commands import add_config_argument
from gripwatch.errors import GripwatchError
from gripwatch.watch.records import ErrorRecord, EventRecord, Output, PlanRecord

__all__ = ["add_arguments", "run", "STEPS", "Step", "DemoError", "demo_part_bytes"]

STEP_TIMEOUT_S = 60.0  # the longest one save may take to show up (planning included)


class DemoError(GripwatchError):
    """The demo's watcher did not answer a save in time, or failed."""

    def __init__(self, step: int, problem: str) -> None:
        self.step = step
        self.problem = problem
        super().__init__(f"demo step {step}: {problem}")


@dataclass(frozen=True, slots=True)
class Step:
    """One save: ``source`` is a bundled file (or ``CORRUPT``) saved as ``target``."""

    target: str
    source: str
    how: str  # "atomic" (temporary file, then rename, like most CAD tools) or "write"
    says: str
    expect: str = "plan"  # "plan", "error" or "unchanged"


CORRUPT = "<corrupt>"

STEPS: tuple[Step, ...] = (
    Step("spacer.stl", "spacer_r1.stl", "write", "a hexagon spacer is exported"),
    Step("bracket.stl", "bracket_r1.stl", "atomic", "an L bracket is exported"),
    Step("bracket.stl", "bracket_r2.stl", "atomic", "the bracket gains a pocket in its foot"),
    Step(
        "bracket.stl",
        "bracket_r2.stl",
        "atomic",
        "the bracket is saved again, unchanged",
        expect="unchanged",
    ),
    Step(
        "bracket.stl", CORRUPT, "write", "a save is cut short: the file is corrupt", expect="error"
    ),
    Step("bracket.stl", "bracket_r3.stl", "atomic", "the bracket loses the flat at its end"),
    Step("bracket.stl", "bracket_r4.stl", "atomic", "the bracket gets a hole in its upright"),
    Step("spacer.stl", "spacer_r2.stl", "atomic", "the spacer gets a bore"),
)


def demo_part_bytes(source: str) -> bytes:
    """The bytes a step saves: a bundled part, or a binary STL cut short."""
    if source == CORRUPT:
        whole = resources.files("gripwatch").joinpath("demo_parts", "bracket_r3.stl")
        return whole.read_bytes()[:300]
    return resources.files("gripwatch").joinpath("demo_parts", source).read_bytes()


class _Progress(Output):
    """Counts what the watcher reported, per part and kind, for the script to wait on."""

    def __init__(self) -> None:
        self.counts: Counter[tuple[str, str]] = Counter()
        self._cv = threading.Condition()

    def _add(self, name: str, kind: str) -> None:
        with self._cv:
            self.counts[(name, kind)] += 1
            self._cv.notify_all()

    def plan(self, rec: PlanRecord) -> None:
        self._add(rec.name, "plan")

    def error(self, rec: ErrorRecord) -> None:
        self._add(rec.name, "error")

    def event(self, rec: EventRecord) -> None:
        if rec.kind == "unchanged":
            self._add(rec.name, "unchanged")

    def wait(
        self, key: tuple[str, str], above: int, timeout_s: float, *until: threading.Event
    ) -> bool:
        """Whether ``key`` got past ``above`` within ``timeout_s``; gives up at once when
        one of ``until`` is set (the watcher failed, or a stop signal came)."""
        end = time.monotonic() + timeout_s
        with self._cv:
            while self.counts[key] <= above and not any(e.is_set() for e in until):
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cv.wait(min(left, 0.2))
        return self.counts[key] > above


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from gripwatch.sinks import add_sink_arguments

    parser.add_argument(
        "--recordings",
        type=Path,
        metavar="DIR",
        default=None,
        help="where the .mcap archive and the .rrd recording go (default: [archive].recordings)",
    )
    add_config_argument(parser)
    add_sink_arguments(parser)


def _save(folder: Path, step: Step) -> None:
    data = demo_part_bytes(step.source)
    target = folder / step.target
    if step.how == "atomic":
        tmp = folder / f"~{step.target}.tmp"
        tmp.write_bytes(data)
        tmp.replace(target)
    else:
        target.write_bytes(data)


def _play(
    folder: Path,
    progress: _Progress,
    failed: threading.Event,
    stopped: threading.Event,
    saved: list[int],
    whole: threading.Event,
) -> None:
    """Make the saves in turn, each waited for until planned; ``saved`` gets each one's
    number, and ``whole`` is set once the last was planned."""
    for i, step in enumerate(STEPS, start=1):
        if stopped.is_set():
            return
        name = Path(step.target).stem
        key = (name, step.expect)
        before = progress.counts[key]
        print(f"-- save {i}/{len(STEPS)}: {step.target}: {step.says}", flush=True)
        _save(folder, step)
        saved.append(i)
        # a stop signal ends the wait: a Ctrl-C used to wait out this step's 60 s
        arrived = progress.wait(key, before, STEP_TIMEOUT_S, failed, stopped)
        if not arrived and not stopped.is_set():
            if failed.is_set():
                return
            raise DemoError(i, f"no {step.expect} of {step.target} within {STEP_TIMEOUT_S:g} s")
        if arrived and i == len(STEPS):
            whole.set()


def run(args: argparse.Namespace) -> int:
    from gripwatch.config import load_config
    from gripwatch.watch.session import open_session, print_notes, stop_on_signals

    config = load_config(args.config)
    recordings = args.recordings or Path(config.archive.recordings)
    folder = Path(tempfile.mkdtemp(prefix="gripwatch-demo-"))
    progress = _Progress()
    failed, stopped = threading.Event(), threading.Event()
    failure: list[BaseException] = []
    saved: list[int] = []  # the saves made, by number
    whole = threading.Event()  # every save made and planned
    try:
        with open_session(
            folder,
            config,
            args=args,
            recordings=recordings,
            command="demo",
            extra_outputs=[progress],
            live_tty=False,
            rrd_footer=True,  # a few saves: the index costs little and helps readers
            resumable=False,  # its folder is removed at the end
        ) as session:
            print(f"demo: saving bundled parts into {folder}", flush=True)
            print_notes(session.notes)
            service = session.service

            def play() -> None:
                try:
                    service.ready.wait()
                    if not failed.is_set():
                        _play(folder, progress, failed, stopped, saved, whole)
                except BaseException as exc:  # handed to the main thread below
                    failure.append(exc)
                finally:
                    service.request_stop()

            # The watcher runs on the main thread, as under `gripwatch watch`: only there
            # can its planning processes start with the stop signals ignored.
            thread = threading.Thread(target=play, name="gripwatch-demo-saves", daemon=True)
            with stop_on_signals(service, stopped.set):
                thread.start()
                try:
                    service.run()
                finally:
                    failed.set()  # the saves stop waiting for a watcher that is gone
                    service.ready.set()
                    thread.join()
            if failure:
                raise failure[0]
        if stopped.is_set() and not whole.is_set():  # the report would pass for a whole run's
            print(f"demo: stopped after save {len(saved)} of {len(STEPS)}", flush=True)
        _report(session.mcap_paths, session.rrd_path, session.recording.file_error)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return 0


def _report(mcap_paths: list[Path], rrd_path: Path | None, rrd_error: Any = None) -> None:
    from gripwatch.archive import read_archive
    from gripwatch.history import format_history, part_histories
    from gripwatch.replay import iter_history
    from gripwatch.sinks import display_available, rrd_hint
    from gripwatch.watch.session import archive_files

    archive = read_archive(mcap_paths)
    histories: Any = part_histories(iter_history(archive))
    print()
    print(format_history(histories) if histories else "nothing was planned before the stop")
    print()
    shown, arg = archive_files(mcap_paths)
    print(f"archive:   {shown}")
    print(
        "           open it in Foxglove (Open local file; the /gripwatch/scene topic "
        "draws in a 3D panel),"
    )
    # --spawn needs a display; without one the web viewer is the way to look
    viewer = "--spawn" if display_available() else "--serve 9876"
    print(f"           or: gripwatch history {arg}   /   gripwatch replay {arg} {viewer}")
    if rrd_path is not None and rrd_error is not None:
        print(f"recording: {rrd_path} stops short: {rrd_error.problem}")
    elif rrd_path is not None:
        print(f"recording: {rrd_path}")
        print(f"           {rrd_hint(rrd_path)}")
    sys.stdout.flush()
