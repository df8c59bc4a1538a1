"""The archive's topics and their JSON Schemas (the files under ``gripwatch/schemas/``).

Every JSON message carries ``schema_version``. The version is one whole number, written as
a string: readers read every version up to their own and skip newer ones with a note.
Additions that old readers can ignore (a new optional key) keep the version; anything that
changes or removes the meaning of a key raises it.
"""

from __future__ import annotations

import copy
import json
from functools import cache
from importlib import resources
from typing import Any

__all__ = [
    "SCHEMA_VERSION",
    "RESULT_SCHEMA_VERSION",
    "TOPIC_SESSION",
    "TOPIC_EVENTS",
    "TOPIC_PLANS",
    "TOPIC_ERRORS",
    "TOPIC_SCENE",
    "JSON_TOPICS",
    "SCENE_SCHEMA_NAME",
    "json_schema",
    "result_schema",
    "schema_bytes",
]

SCHEMA_VERSION = 1
"""Version of the archive's own messages (session, events, plans, errors)."""

RESULT_SCHEMA_VERSION = 1
"""Newest plan-result ``schema_version`` (docs/result-format.md) that this gripwatch reads."""

TOPIC_SESSION = "/gripwatch/session"
TOPIC_EVENTS = "/gripwatch/events"
TOPIC_PLANS = "/gripwatch/plans"
TOPIC_ERRORS = "/gripwatch/errors"
TOPIC_SCENE = "/gripwatch/scene"

# topic -> (schema name written in the MCAP Schema record, schema file)
JSON_TOPICS: dict[str, tuple[str, str]] = {
    TOPIC_SESSION: ("gripwatch.Session", "session.json"),
    TOPIC_EVENTS: ("gripwatch.Event", "event.json"),
    TOPIC_PLANS: ("gripwatch.Plan", "plan.json"),
    TOPIC_ERRORS: ("gripwatch.Error", "error.json"),
}

SCENE_SCHEMA_NAME = "foxglove.SceneUpdate"


def _load(file: str) -> dict[str, Any]:
    text = resources.files("gripwatch").joinpath("schemas", file).read_text(encoding="utf-8")
    data: dict[str, Any] = json.loads(text)
    return data


@cache
def _result_schema() -> dict[str, Any]:
    return _load("plan-result.json")


def result_schema() -> dict[str, Any]:
    """The JSON Schema of one plan result (``plan-result.json``), a fresh copy."""
    return copy.deepcopy(_result_schema())


@cache
def _json_schema(topic: str) -> dict[str, Any]:
    if topic not in JSON_TOPICS:
        raise KeyError(f"{topic} is not a JSON topic of the archive")
    schema = _load(JSON_TOPICS[topic][1])
    if topic == TOPIC_PLANS:
        # An MCAP schema must stand alone: the result schema is inlined, its definitions
        # merged into the plan schema's so that its "#/$defs/..." references still resolve.
        result = _result_schema()
        defs = dict(result["$defs"])
        body = {k: v for k, v in result.items() if k not in ("$schema", "$id", "$defs")}
        schema["$defs"] = {**defs, "plan_result": body}
    return schema


def json_schema(topic: str) -> dict[str, Any]:
    """The self-contained JSON Schema of one JSON topic, as stored in the archive.

    Raises
    ------
    KeyError
        for a topic that is not one of ``JSON_TOPICS``.
    """
    return copy.deepcopy(_json_schema(topic))


@cache
def schema_bytes(topic: str) -> bytes:
    """The schema as written into the MCAP Schema record (compact UTF-8 JSON)."""
    return json.dumps(_json_schema(topic), separators=(",", ":"), sort_keys=True).encode()
