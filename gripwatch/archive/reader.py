"""read_archive: every complete message of some MCAP files, whatever state they are in.

Files are read with mcap's streaming reader, record by record in file order, and never
sorted by log time: that is what recovers the complete chunks of a file whose writer was
killed before it wrote the summary (the seeking reader needs the summary and raises).
Chunk CRCs are checked, so a torn last chunk is dropped whole, never half-read.
A problem with one file becomes a one-line note and the next file is read.
"""

from __future__ import annotations

import json
import os
import re
import struct
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import zstandard
from mcap.exceptions import InvalidMagic, McapError
from mcap.records import Channel, Footer, Message
from mcap.stream_reader import MAGIC_SIZE, StreamReader

from gripwatch.archive.records import (
    CONVERTERS,
    Archive,
    ArchivedError,
    ArchivedEvent,
    ArchivedPlan,
    ArchivedSession,
    Malformed,
)
from gripwatch.archive.schemas import (
    RESULT_SCHEMA_VERSION,
    SCHEMA_VERSION,
    TOPIC_PLANS,
    TOPIC_SCENE,
)

__all__ = ["read_archive", "expand_paths"]

_MAGIC = bytes((137, 77, 67, 65, 80, 48, 13, 10))
# what a torn or damaged file raises inside mcap's stream reader: its own errors, short
# reads (struct), CRC mismatches (ValueError), zstd and lz4 (RuntimeError) decoders
_READ_ERRORS = (McapError, struct.error, ValueError, RuntimeError, zstandard.ZstdError)


@dataclass(slots=True)
class _FileState:
    """What one file gave so far, and what went wrong in it (counted per topic)."""

    file: Path
    records: list[Any] = field(default_factory=list)
    messages: int = 0
    unknown: Counter[str] = field(default_factory=Counter)
    encoding: dict[str, str] = field(default_factory=dict)
    newer: dict[str, tuple[int, int]] = field(default_factory=dict)  # topic -> (max, count)
    newer_result: tuple[int, int] = (0, 0)
    bad: Counter[tuple[str, str]] = field(default_factory=Counter)  # (topic, reason)

    def notes(self) -> list[str]:
        name = str(self.file)  # as given: two folders' run.mcap must not read alike
        out: list[str] = []
        for topic, (version, count) in self.newer.items():
            out.append(
                f"{name}: {topic} schema_version {version} is newer than this "
                f"gripwatch reads ({SCHEMA_VERSION}); {_n(count, 'message')} skipped"
            )
        if self.newer_result[1]:
            version, count = self.newer_result
            out.append(
                f"{name}: plan result schema_version {version} is newer than this "
                f"gripwatch reads ({RESULT_SCHEMA_VERSION}); {_n(count, 'plan')} skipped"
            )
        for topic, count in self.unknown.items():
            out.append(f"{name}: unknown channel {topic} skipped ({_n(count, 'message')})")
        for topic, enc in self.encoding.items():
            out.append(
                f"{name}: channel {topic} has message encoding {enc!r}, not the "
                f"archive's; its messages were skipped"
            )
        for (topic, reason), count in self.bad.items():
            out.append(f"{name}: {_n(count, 'message')} on {topic} skipped: {reason}")
        return out


def _n(count: int, word: str) -> str:
    return f"{count} {word}{'' if count == 1 else 's'}"


def _expected_encoding(topic: str) -> str:
    return "protobuf" if topic == TOPIC_SCENE else "json"


def _version(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, str | int):
        raise Malformed(f"schema_version {value!r} is not a whole number")
    try:
        return int(value)
    except ValueError:
        raise Malformed(f"schema_version {value!r} is not a whole number") from None


def _handle(state: _FileState, channel: Channel, message: Message) -> None:
    topic = channel.topic
    if topic not in CONVERTERS and topic != TOPIC_SCENE:
        state.unknown[topic] += 1
        return
    if channel.message_encoding != _expected_encoding(topic):
        state.encoding[topic] = channel.message_encoding
        return
    if topic == TOPIC_SCENE:
        return  # drawn by Foxglove; gripwatch reads the plans themselves
    try:
        msg = json.loads(message.data)
        if not isinstance(msg, dict):
            raise Malformed("not a JSON object")
        version = _version(msg.get("schema_version"))
        if version > SCHEMA_VERSION:
            old = state.newer.get(topic, (0, 0))
            state.newer[topic] = (max(old[0], version), old[1] + 1)
            return
        record = CONVERTERS[topic](msg, message.log_time, state.file)
    except (ValueError, UnicodeDecodeError) as exc:  # Malformed and JSON errors
        reason = str(exc) if isinstance(exc, Malformed) else "not valid JSON"
        state.bad[(topic, reason)] += 1
        return
    if topic == TOPIC_PLANS:
        try:
            result_version = _version(record.result.get("schema_version"))
        except Malformed as exc:
            state.bad[(topic, f"plan result {exc}")] += 1
            return
        if result_version > RESULT_SCHEMA_VERSION:
            v, n = state.newer_result
            state.newer_result = (max(v, result_version), n + 1)
            return
    state.records.append(record)


def _ends_with_magic(path: Path, size: int) -> bool:
    if size < 2 * MAGIC_SIZE:
        return False
    with path.open("rb") as f:
        f.seek(size - MAGIC_SIZE)
        return f.read(MAGIC_SIZE) == _MAGIC


def _scan(stream: IO[bytes], state: _FileState) -> tuple[bool, str | None]:
    """Read records in file order into ``state``; (footer reached, failure or None)."""
    channels: dict[int, Channel] = {}
    footer = False
    records = iter(StreamReader(stream, validate_crcs=True).records)
    while True:
        try:  # only mcap's reading is guarded: a bug of ours must not pass for a torn file
            record = next(records)
        except StopIteration:
            return footer, None
        except InvalidMagic:
            return footer, "bad closing magic"
        except _READ_ERRORS as exc:
            return footer, str(exc) or type(exc).__name__
        if isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            state.messages += 1
            channel = channels.get(record.channel_id)
            if channel is None:
                state.bad[(f"channel {record.channel_id}", "channel never defined")] += 1
            else:
                _handle(state, channel, record)
        elif isinstance(record, Footer):
            footer = True  # the reader goes on to check the closing magic


def _read_file(path: Path) -> tuple[list[Any], list[str], bool]:
    """All records of one file, its notes, and whether it could be read as MCAP at all.

    Never raises for a bad file. A damaged or unclosed file counts as read: what it holds
    up to the damage is recovered.
    """
    name = str(path)  # as given (a folder's files under the folder given), never the stem
    state = _FileState(file=path)
    try:
        size = path.stat().st_size
        with path.open("rb") as stream:
            head = stream.read(MAGIC_SIZE)
            if head != _MAGIC:
                why = (
                    "empty" if size == 0 else "too short" if size < MAGIC_SIZE else "no MCAP magic"
                )
                return [], [f"{name}: not an MCAP file ({why})"], False
            stream.seek(0)
            footer, failure = _scan(stream, state)
    except OSError as exc:
        return state.records, [f"{name}: cannot read: {exc.strerror}"], bool(state.messages)
    notes: list[str] = []
    complete = _n(state.messages, "complete message")
    if failure is not None and _ends_with_magic(path, size):
        notes.append(f"{name}: damaged ({failure}); {complete} before the damage recovered")
    elif failure is not None or not footer:
        notes.append(f"{name}: not closed (writer killed or disk full?), {complete} recovered")
    return state.records, notes + state.notes(), True


def _file_order(path: Path) -> tuple[str, int]:
    """Rotated files after their first file, by number: run, run-2, ..., run-10."""
    m = re.fullmatch(r"(.*)-(\d+)", path.stem)
    if m and (path.parent / f"{m.group(1)}{path.suffix}").exists():
        return m.group(1), int(m.group(2))
    return path.stem, 1


def expand_paths(paths: Iterable[str | Path]) -> tuple[list[Path], list[str]]:
    """Files to read: folders give their ``*.mcap`` files (sorted); duplicates dropped."""
    out: list[Path] = []
    notes: list[str] = []
    seen: set[str] = set()
    for raw in paths:
        p = Path(raw)
        found = sorted(p.glob("*.mcap"), key=_file_order) if p.is_dir() else [p]
        if p.is_dir() and not found:
            notes.append(f"{p}: no .mcap files in this folder")
        for f in found:
            key = os.path.realpath(f)
            if key not in seen:
                seen.add(key)
                out.append(f)
    return out, notes


def _matches(part: str, name: str | None, path: str) -> bool:
    return name == part if name is not None else Path(path).stem == part


def _event_of(part: str, event: ArchivedEvent, part_paths: set[str]) -> bool:
    """Whether an event concerns ``part``: by its names, else (an archive written before
    events named their parts) by its path."""
    if event.name is not None:
        return part in (event.name, event.dest_name)
    paths = [event.path] if event.dest_path is None else [event.path, event.dest_path]
    return any(p in part_paths or Path(p).stem == part for p in paths)


def read_archive(paths: Sequence[str | Path], *, part: str | None = None) -> Archive:
    """Read archive files (or folders of them) into one Archive.

    Parameters
    ----------
    paths : MCAP files or folders holding them, read in the order given (a single path
        is taken as one).
    part : keep only this part's plans, errors and file events (sessions are all kept).

    Returns
    -------
    Archive with records in file order then message order, and ``notes``: one line per
    file that was not closed, is not MCAP, holds messages from a newer gripwatch, has an
    unknown channel, and so on. A bad file never stops the others from being read.
    """
    if isinstance(paths, str | Path):  # one path given bare, not a string of characters
        paths = [paths]
    files, notes = expand_paths(paths)
    records: list[Any] = []
    unread: list[Path] = []
    for f in files:
        got, file_notes, read = _read_file(f)
        records.extend(got)
        notes.extend(file_notes)
        if not read:
            unread.append(f)
    sessions = [r for r in records if isinstance(r, ArchivedSession)]
    events = [r for r in records if isinstance(r, ArchivedEvent)]
    plans = [r for r in records if isinstance(r, ArchivedPlan)]
    errors = [r for r in records if isinstance(r, ArchivedError)]
    if part is not None:
        plans = [p for p in plans if p.name == part]
        errors = [e for e in errors if _matches(part, e.name, e.path)]
        part_paths = {p.path for p in plans} | {e.path for e in errors}
        events = [e for e in events if _event_of(part, e, part_paths)]
    return Archive(
        files=files,
        unread=unread,
        sessions=sessions,
        events=events,
        plans=plans,
        errors=errors,
        notes=notes,
    )
