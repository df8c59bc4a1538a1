"""One session's MCAP files: their names (the first, then ``-2``, ``-3``, ...), each
created new, and one open file with its channels, from start to finish."""

from __future__ import annotations

import contextlib
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_protobuf.schema import register_schema as register_protobuf_schema

from gripwatch.archive.errors import ArchiveError
from gripwatch.archive.schemas import JSON_TOPICS, SCHEMA_VERSION, TOPIC_SCENE, schema_bytes
from gripwatch.write_probe import make_folders

__all__ = ["McapFile", "SessionFiles", "session_file_name", "PROFILE"]

PROFILE = ""  # no MCAP profile: the channels are self-describing (JSON Schema, protobuf)


def session_file_name(started_at_ns: int, pid: int) -> str:
    """``gripwatch-<UTC yyyymmddTHHMMSSZ>-<pid>.mcap``; a taken name gets ``-2``, ``-3``..."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime(started_at_ns // 1_000_000_000))
    return f"gripwatch-{stamp}-{pid}.mcap"


class SessionFiles:
    """The names of a session's files, each created new: never an existing file.

    ``target`` ending ``.mcap`` is the first file's exact path; else it is a folder and
    the first file is named by :func:`session_file_name`.
    """

    def __init__(self, target: Path, *, started_at_ns: int, pid: int) -> None:
        self.explicit = target.suffix.lower() == ".mcap"
        if self.explicit:
            if target.exists():
                raise ArchiveError(
                    target,
                    "already exists; an archive is never overwritten "
                    "(choose a new file name or a folder)",
                )
            self.first = target
        elif target.exists() and not target.is_dir():
            raise ArchiveError(target, "is a file but not .mcap; give a folder or a .mcap path")
        else:
            self.first = target / session_file_name(started_at_ns, pid)
        self._next_n = 1

    def _candidate(self, n: int) -> Path:
        if n == 1:
            return self.first
        return self.first.with_name(f"{self.first.stem}-{n}{self.first.suffix}")

    def create(self) -> tuple[Path, IO[bytes]]:
        """The next name that is free, created and open for writing."""
        try:
            make_folders(self.first.parent)
        except OSError as exc:
            raise ArchiveError(self.first.parent, f"cannot create folder: {exc.strerror}") from exc
        while True:
            path = self._candidate(self._next_n)
            self._next_n += 1
            try:
                return path, open(path, "xb")  # noqa: SIM115 - closed by McapFile
            except FileExistsError:
                if self.explicit and path == self.first:
                    raise ArchiveError(
                        path, "already exists; an archive is never overwritten"
                    ) from None
                # another session or process took this name: try the next, never share
            except OSError as exc:
                raise ArchiveError(path, f"cannot create: {exc.strerror}") from exc

    def give_back(self, path: Path, stream: IO[bytes]) -> None:
        """Close and remove the file just created (it could not be written): its name is
        the next one again."""
        with contextlib.suppress(OSError):
            stream.close()
        with contextlib.suppress(OSError):
            path.unlink()
        self._next_n -= 1


@dataclass(slots=True)
class McapFile:
    """One open MCAP file of the session, with a channel per topic."""

    path: Path
    stream: IO[bytes]
    mcap: McapWriter
    channels: dict[str, int]
    sequence: int = 0
    synced: int = 0  # the sequence number of the last message handed to the disk
    finished: bool = False

    @classmethod
    def start(
        cls, path: Path, stream: IO[bytes], *, chunk_bytes: int, compression: CompressionType,
        library: str,
    ) -> McapFile:
        """Header, schemas and channels, written into ``stream``."""
        mcap = McapWriter(stream, chunk_size=chunk_bytes, compression=compression)
        mcap.start(profile=PROFILE, library=library)
        channels: dict[str, int] = {}
        meta = {"schema_version": str(SCHEMA_VERSION)}
        for topic, (name, _file) in JSON_TOPICS.items():
            schema_id = mcap.register_schema(name, "jsonschema", schema_bytes(topic))
            channels[topic] = mcap.register_channel(topic, "json", schema_id, dict(meta))
        scene_schema = register_protobuf_schema(mcap, SceneUpdate)
        channels[TOPIC_SCENE] = mcap.register_channel(TOPIC_SCENE, "protobuf", scene_schema)
        return cls(path=path, stream=stream, mcap=mcap, channels=channels)

    def add(self, topic: str, data: bytes, log_time_ns: int) -> None:
        self.sequence += 1
        self.mcap.add_message(self.channels[topic], log_time_ns, data, log_time_ns, self.sequence)

    def sync(self, *, fsync: bool) -> None:
        """Close the open chunk and hand it to the operating system (and the disk)."""
        self.mcap.flush()  # type: ignore[no-untyped-call]
        if fsync:
            os.fsync(self.stream.fileno())
        self.synced = self.sequence

    def finish(self) -> None:
        """Summary, indexes and footer, on disk; then closed."""
        if self.finished:
            return
        self.finished = True
        self.mcap.finish()  # type: ignore[no-untyped-call]
        self.stream.flush()
        os.fsync(self.stream.fileno())
        self.stream.close()

    def abandon(self) -> None:
        """Close a file whose write failed, without its summary: its complete chunks stay
        readable front to back, as a killed writer's do."""
        self.finished = True
        with contextlib.suppress(OSError):
            self.stream.close()
