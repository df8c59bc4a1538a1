"""``gripwatch plan PART...``: plan parts and print a ranked table or the result JSON."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

from gripwatch.commands import add_config_argument
from gripwatch.errors import ConfigError, GripwatchError, OpeningsClashError, PartError
from gripwatch.stdout_guard import stdout_to_null

__all__ = ["add_arguments", "run", "add_planner_arguments", "as_typed", "configured", "number"]

RESULT_SCHEMA_VERSION = "1"
TABLE_ROWS = 10  # grips in the readable table without --all (README: "the top 10")


class _Typed(float):
    """A flag's number that remembers how it was typed, for the error that names it."""

    text: str

    def __new__(cls, text: str) -> _Typed:
        number = super().__new__(cls, text)
        number.text = text
        return number


def number(text: str) -> _Typed:
    """argparse type of numeric flags (its name is in argparse's errors)."""
    return _Typed(text)


def as_typed(value: object) -> str:
    """A flag's value as the user typed it (``repr`` for values from elsewhere)."""
    return value.text if isinstance(value, _Typed) else repr(value)


def add_planner_arguments(parser: argparse.ArgumentParser) -> None:
    """The planner flags shared by plan and check; each overrides the config file."""
    g = parser.add_argument_group("planner parameters (override the config)")
    add_config_argument(g)
    g.add_argument("--mu", type=number, help="friction coefficient")
    g.add_argument("--epsilon", type=number, help="stay-out radius around corners (length)")
    g.add_argument("--max-opening", type=number, help="jaw stroke (length)")
    g.add_argument("--min-opening", type=number, help="smallest contact distance (length)")
    g.add_argument(
        "--corner-angle",
        type=number,
        dest="corner_angle_deg",
        help="convex turns at least this many degrees are corners",
    )
    g.add_argument("--rank-by", choices=["friction", "torque"])
    g.add_argument("--mode", choices=["squeeze", "expand", "both"])


_FLAGS = {
    "mu": "--mu",
    "epsilon": "--epsilon",
    "max_opening": "--max-opening",
    "min_opening": "--min-opening",
    "corner_angle_deg": "--corner-angle",
    "rank_by": "--rank-by",
    "mode": "--mode",
}


def configured(args: argparse.Namespace) -> Any:
    """The config of ``--config`` (or the defaults) with the planner flags applied.

    A flag's bad value is named as typed: ``command line: --mu: -1: must be >= 0``.
    """
    from gripwatch.config import load_config

    config = load_config(args.config)
    given = {name: getattr(args, name) for name in _FLAGS}
    try:
        return config.with_planner(
            **{k: float(v) if isinstance(v, _Typed) else v for k, v in given.items()}
        )
    except ConfigError as exc:
        if isinstance(exc.__cause__, OpeningsClashError):
            typed = {k: v for k, v in given.items() if v is not None}
            raise config.openings_clash(
                typed, source="command line", name=_FLAGS.__getitem__,
                origin=_FLAGS.__getitem__, shown=as_typed,
            ) from exc
        if exc.key not in _FLAGS:
            raise
        value = given[exc.key]
        cause = exc.__cause__
        requirement = getattr(cause, "requirement", None)
        problem = f"{as_typed(value)}: {requirement}" if requirement is not None else exc.problem
        raise ConfigError("command line", _FLAGS[exc.key], problem) from exc


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "parts",
        nargs="+",
        metavar="PART",
        help="part files: GeoJSON slices or meshes (STL, OBJ, PLY, OFF, glTF/GLB, 3MF, STEP)",
    )
    parser.add_argument(
        "--json", action="store_true", help="print the result JSON (a list for several parts)"
    )
    parser.add_argument("--all", action="store_true", help="list every grip, not only the top ones")
    parser.add_argument(
        "--mcap", metavar="FILE", help="archive the plans (and errors) in a new MCAP file"
    )
    parser.add_argument(
        "--svg",
        metavar="FILE",
        help="write a picture of the slice, cones and top grips "
        "(several parts: FILE's stem gets -<part> appended)",
    )
    add_planner_arguments(parser)
    from gripwatch.sinks import add_sink_arguments

    add_sink_arguments(parser)


def error_object(path: str, stage: str, message: str) -> dict[str, Any]:
    return {
        "schema_version": RESULT_SCHEMA_VERSION,
        "error": {"path": path, "stage": stage, "message": message},
    }


def run(args: argparse.Namespace) -> int:
    from gripwatch.pipeline import plan_part
    from gripwatch.report import format_plan
    from gripwatch.sinks import SinkOptions

    config = configured(args)
    # Every output is checked (and the archive opened) before the first part is planned:
    # a wrong flag must not cost the user a whole plan's wait.
    sinks = SinkOptions.resolve(args, config.rerun, source=config.source)
    names = part_names([Path(p) for p in args.parts])
    if args.svg:
        _check_svg_targets(args.svg, list(names.values()))
    outputs: list[dict[str, Any]] = []
    planned: list[_Planned] = []
    errors: list[_Failure] = []
    with ExitStack() as stack:
        writer = None
        if args.mcap:  # one MCAP file per plan call, checked and created before any planning
            from gripwatch.archive import ArchiveWriter

            archive = ArchiveWriter.from_config(args.mcap, config, command="plan")
            writer = stack.enter_context(archive)
        for path, name in names.items():
            # the version planned was saved at this time: taken before reading, since the
            # file may be saved again, or deleted, while it is planned
            saved_at_ns = _mtime_ns(path)
            try:
                out = plan_part(path, config)
            except GripwatchError as exc:
                known = isinstance(exc, PartError | ConfigError)
                stage = getattr(exc, "stage", "config") if known else "plan"
                problem = getattr(exc, "problem", str(exc)) if known else str(exc)
                failure = _Failure.of(path, name, stage, problem)
                errors.append(failure)
                outputs.append(error_object(failure.path, stage, failure.problem))
                if writer is not None:
                    _archive_error(writer, failure)
                if not args.json:
                    line = str(exc) if known else f"{path}: {exc}"  # the file as given
                    print(f"gripwatch: {line}", file=sys.stderr)
                continue
            out.result["part"]["name"] = name
            outputs.append(out.result)
            done = _Planned(
                out.result, out.mesh, time.time_ns() if saved_at_ns is None else saved_at_ns
            )
            planned.append(done)
            if writer is not None:
                _archive_plan(writer, done)
            if not args.json:
                _say(format_plan(out.result, top_n=None if args.all else TABLE_ROWS))
    if writer is not None:
        print(f"wrote {', '.join(str(p) for p in writer.paths)}", file=sys.stderr)
    if args.json:
        doc: Any = outputs[0] if len(outputs) == 1 else outputs
        # indented for a person at a terminal; one compact line for a pipe or a file, where
        # a finely tessellated part's result is tens of MB and indenting takes 3 times as long
        indent = 1 if sys.stdout.isatty() else None
        _say(json.dumps(doc, indent=indent, allow_nan=False))
    if args.svg:
        _write_svgs(
            args.svg, list(names.values()), [p.result for p in planned], top_n=config.rerun.top_n
        )
    _log_to_rerun(sinks, config, planned, errors)
    return 2 if errors else 0


def part_names(paths: list[Path]) -> dict[Path, str]:
    """Each part's name: its file's stem, with as many of its folders in front as it
    takes to tell parts of the same stem apart (``left/bracket``, ``right/bracket``), and
    its extension where only that tells them apart (``x.stl``, ``x.step``).

    One name is one part to the archive, the recording and the pictures: two files of the
    same stem were taken for two revisions of one part. A file given twice (or as a link
    and its target) is planned once; a link is named as given, not after its target.
    """
    first: dict[Path, Path] = {}  # resolved -> as given
    for p in paths:
        first.setdefault(p.resolve(), p)
    given = list(first.values())
    absolute = {p: Path(os.path.abspath(p)) for p in given}  # ".." folded, links kept
    with_suffix = {p: a.parts for p, a in absolute.items()}  # from the anchor ("/") on
    stem_only = {p: (*parts[:-1], absolute[p].stem) for p, parts in with_suffix.items()}
    names: dict[Path, str] = {}
    for p in given:
        name = _shortest_unique(p, stem_only) or _shortest_unique(p, with_suffix)
        names[p] = name if name is not None else str(p.resolve())
    # Names from the two schemes can still meet ("x.step" the stem of x.step.stl, and the
    # file x.step); and ".." after a folder link makes two files one text: take the files'
    # real paths there, which differ.
    uses = Counter(names.values())
    for p, name in names.items():
        if uses[name] > 1:
            names[p] = str(p.resolve())
    return names


def _shortest_unique(p: Path, parts: dict[Path, tuple[str, ...]]) -> str | None:
    """The fewest trailing parts of ``p``'s path that no other path ends in, joined by
    "/" (all of them: the absolute path); None when another path has all of them."""
    mine = parts[p]
    for depth in range(1, len(mine) + 1):
        if not any(q != p and parts[q][-depth:] == mine[-depth:] for q in parts):
            return str(PurePosixPath(*mine[-depth:]))
    return None


def _say(text: str) -> None:
    """Print to stdout. Once its reader has gone (``| head``), stdout points at the null
    device and the command goes on: the files it was asked to write are still written."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        stdout_to_null()


def _svg_paths(target: str, names: list[str]) -> list[Path]:
    """The pictures of the parts ``names`` planned, in order: ``target`` itself for one,
    else its stem with ``-<part>`` appended for each."""
    base = Path(target)
    if len(names) == 1:
        return [base]
    paths: list[Path] = []
    for name in names:
        stem = f"{base.stem}-{name.strip('/').replace('/', '-')}"
        suffix = base.suffix or ".svg"
        path, n = base.with_name(f"{stem}{suffix}"), 2
        while path in paths:  # "left/x" and "left-x" would share a picture
            path, n = base.with_name(f"{stem}-{n}{suffix}"), n + 1
        paths.append(path)
    return paths


def _check_svg_targets(target: str, names: list[str]) -> None:
    """Refuse, before any planning, a picture that could not be written: ``target`` for
    one part, else each part's (``target`` itself is then not written, so it may be
    anything, but a name ending in "/" still names a folder)."""
    from gripwatch.svg import SvgWriteError, check_svg_target

    if len(names) == 1:
        check_svg_target(target)  # as given: a trailing "/" names a folder
        return
    if os.path.basename(target) in ("", ".", ".."):
        raise SvgWriteError(target, "names a folder; give a file name for the picture")
    for path in _svg_paths(target, names):
        check_svg_target(path)


def _write_svgs(
    target: str, names: list[str], results: list[dict[str, Any]], *, top_n: int
) -> None:
    """Each planned part's picture, at the path its place among all the parts given
    names: which parts fail does not change the names of the others' pictures."""
    from gripwatch.svg import write_svg

    path_of = dict(zip(names, _svg_paths(target, names), strict=True))
    for result in results:
        path = path_of[result["part"]["name"]]
        write_svg(result, path, top_n=top_n)
        print(f"wrote {path}", file=sys.stderr)


def _mtime_ns(path: Path) -> int | None:
    """The file's mtime; None when there is no such file."""
    try:
        return path.stat().st_mtime_ns
    except OSError:
        return None


@dataclass(frozen=True, slots=True)
class _Planned:
    """A part planned: its result, its mesh (for meshes) and its file's mtime before it
    was read (the time of planning where the file had none)."""

    result: dict[str, Any]
    mesh: Any
    saved_at_ns: int


def _archive_plan(writer: Any, planned: _Planned) -> None:
    """A plan in the call's archive: every part at revision 1, saved at its file's mtime."""
    part = planned.result["part"]
    writer.write_plan(
        planned.result,
        path=part["path"],
        name=part["name"],
        content_hash=part["sha256"],
        revision=1,
        saved_at_ns=planned.saved_at_ns,
    )


@dataclass(frozen=True, slots=True)
class _Failure:
    """A part that could not be planned, as the archive and the recording take it: its
    path absolute (as a plan's ``part.path``) and named in the message, as the watcher's
    records are."""

    path: str
    name: str
    stage: str
    problem: str  # without the file's name
    saved_at_ns: int | None  # the file's mtime; None when there is no such file

    @property
    def message(self) -> str:
        return f"{self.path}: {self.problem}"

    @classmethod
    def of(cls, given: Path, name: str, stage: str, problem: str) -> _Failure:
        # links followed where they lead to a file; a dangling one is named itself
        path = str(given.resolve() if given.exists() else Path(os.path.abspath(given)))
        return cls(path, name, stage, problem, _mtime_ns(given))


def _archive_error(writer: Any, failure: _Failure) -> None:
    """A part that could not be planned, at revision 1, saved at its file's mtime (if any:
    else at the time of writing)."""
    writer.write_error(
        path=failure.path,
        stage=failure.stage,
        message=failure.message,
        name=failure.name,
        revision=1,
        saved_at_ns=failure.saved_at_ns,
    )


def _log_to_rerun(
    opts: Any,
    config: Any,
    planned: list[_Planned],
    errors: list[_Failure],
) -> None:
    """One recording per plan call: every part at revision 1, saved at its file's mtime;
    a part that failed as an error line, as the archive has it."""
    from gripwatch.rerun_log import PlanLogger
    from gripwatch.sinks import Recording
    from gripwatch.webviewer import wait_until_stopped

    if not opts.any or not (planned or errors):
        return
    with Recording(opts, application_id="gripwatch", recording_name="gripwatch plan") as rec:
        for note in rec.notes:
            print(f"gripwatch: {note}", file=sys.stderr)
        logger = PlanLogger(rec, top_n=config.rerun.top_n)
        for done in planned:
            logger.log_plan(
                done.result, revision=1, saved_at_ns=done.saved_at_ns, mesh=done.mesh
            )
        for failure in errors:
            logger.log_error(
                part_name=failure.name,
                path=failure.path,
                stage=failure.stage,
                message=failure.problem,
                revision=1,
                saved_at_ns=time.time_ns()
                if failure.saved_at_ns is None
                else failure.saved_at_ns,
            )
        served = rec.web_viewer is not None
        if served:  # said before the wait, which lasts until Ctrl-C
            _say_written(opts.rrd, rec)
            wait_until_stopped(f"serving the viewer at {rec.viewer_url}; Ctrl-C to stop")
    if rec.file_error is not None:  # a full disk: the results above stand, the file does not
        raise rec.file_error
    if not served:
        _say_written(opts.rrd, rec)


def _say_written(rrd: str, rec: Any) -> None:
    from gripwatch.sinks import rrd_hint

    if rrd and rec.file_error is None:
        print(f"wrote {rrd}; {rrd_hint(rrd)}", file=sys.stderr)
