"""The MCAP archive: every session's file events, plans and errors (docs/archive.md)."""

from __future__ import annotations

from gripwatch.archive.decoders import JsonDecoderFactory
from gripwatch.archive.errors import ArchiveError
from gripwatch.archive.reader import expand_paths, read_archive
from gripwatch.archive.records import (
    Archive,
    ArchivedError,
    ArchivedEvent,
    ArchivedPlan,
    ArchivedSession,
)
from gripwatch.archive.schemas import (
    JSON_TOPICS,
    RESULT_SCHEMA_VERSION,
    SCHEMA_VERSION,
    TOPIC_ERRORS,
    TOPIC_EVENTS,
    TOPIC_PLANS,
    TOPIC_SCENE,
    TOPIC_SESSION,
    json_schema,
    result_schema,
)
from gripwatch.archive.writer import ArchiveWriter

__all__ = [
    "Archive",
    "ArchiveError",
    "ArchiveWriter",
    "ArchivedError",
    "ArchivedEvent",
    "ArchivedPlan",
    "ArchivedSession",
    "JSON_TOPICS",
    "JsonDecoderFactory",
    "RESULT_SCHEMA_VERSION",
    "SCHEMA_VERSION",
    "TOPIC_ERRORS",
    "TOPIC_EVENTS",
    "TOPIC_PLANS",
    "TOPIC_SCENE",
    "TOPIC_SESSION",
    "expand_paths",
    "json_schema",
    "read_archive",
    "result_schema",
]
