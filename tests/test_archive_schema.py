"""Every archived JSON message validates against the JSON Schema stored beside it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from archive_samples import (
    HASH_A,
    T0_NS,
    session,
    trapezoid_revisions,
    u_result,
    write_revisions,
    write_u_plan,
)
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from gripwatch.archive import (
    JSON_TOPICS,
    TOPIC_PLANS,
    ArchiveWriter,
    json_schema,
    result_schema,
)


def _raw_messages(path: Path) -> tuple[dict[int, Schema], dict[int, Channel], list[Message]]:
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    with path.open("rb") as f:
        for record in StreamReader(f, validate_crcs=True).records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                messages.append(record)
    return schemas, channels, messages


def _archive(tmp_path: Path) -> Path:
    with ArchiveWriter(tmp_path / "all.mcap", session=session()) as w:
        for kind in ("created", "modified", "unchanged", "deleted"):
            w.write_event(
                path="/p/trap.stl",
                content_hash=None if kind == "deleted" else HASH_A,
                size=None if kind == "deleted" else 10,
                kind=kind,
                time_ns=T0_NS,
            )
        w.write_event(
            path="/p/a.stl", content_hash=HASH_A, size=1, kind="moved", dest_path="/p/b.stl"
        )
        write_revisions(w, trapezoid_revisions())
        write_u_plan(w, revision=2)
        w.write_error(path="/p/v.stl", stage="read", message="/p/v.stl: permission denied")
    return w.paths[0]


def test_every_message_validates_against_the_schema_in_the_file(tmp_path: Path) -> None:
    schemas, channels, messages = _raw_messages(_archive(tmp_path))
    validators: dict[int, jsonschema.Draft202012Validator] = {}
    for cid, channel in channels.items():
        if channel.topic not in JSON_TOPICS:
            continue
        schema = schemas[channel.schema_id]
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        assert schema.name == JSON_TOPICS[channel.topic][0]
        stored = json.loads(schema.data)
        assert stored == json_schema(channel.topic)  # the file carries the package schema
        jsonschema.Draft202012Validator.check_schema(stored)
        validators[cid] = jsonschema.Draft202012Validator(stored)
    checked: dict[str, int] = {}
    for m in messages:
        if m.channel_id in validators:
            msg = json.loads(m.data)
            validators[m.channel_id].validate(msg)
            assert msg["schema_version"] == "1"
            topic = channels[m.channel_id].topic
            checked[topic] = checked.get(topic, 0) + 1
    assert checked == {
        "/gripwatch/session": 1,
        "/gripwatch/events": 5,
        "/gripwatch/plans": 4,
        "/gripwatch/errors": 2,
    }


def _errors(schema: dict[str, Any], instance: Any) -> list[str]:
    v = jsonschema.Draft202012Validator(schema)
    return [e.message for e in v.iter_errors(instance)]


def test_the_schemas_reject_what_the_format_forbids() -> None:
    """The schemas can fail: each broken message below gives the error it should."""
    plan = {
        "schema_version": "1",
        "name": "u",
        "path": "/p/u.stl",
        "content_hash": HASH_A,
        "revision": 1,
        "saved_at_ns": T0_NS,
        "result": u_result(),
    }
    plans = json_schema(TOPIC_PLANS)
    assert _errors(plans, plan) == []
    missing = {k: v for k, v in plan.items() if k != "revision"}
    assert _errors(plans, missing) == ["'revision' is a required property"]
    no_version = {k: v for k, v in plan.items() if k != "schema_version"}
    assert _errors(plans, no_version) == ["'schema_version' is a required property"]
    broken = json.loads(json.dumps(plan))  # no shared grip dicts
    del broken["result"]["grips"][0]["mu_required"]
    assert _errors(plans, broken) == ["'mu_required' is a required property"]
    broken = json.loads(json.dumps(plan))  # no shared grip dicts
    broken["result"]["grips"][0]["objective"] = "speed"
    assert len(_errors(plans, broken)) == 1
    broken = json.loads(json.dumps(plan))  # no shared grip dicts
    broken["result"]["pairs"][0]["grips"] *= 3  # at most two grips per pair
    assert len(_errors(plans, broken)) == 1
    moved = {
        "schema_version": "1",
        "path": "/p/a.stl",
        "content_hash": None,
        "size": None,
        "kind": "moved",
        "time_ns": 1,
    }
    assert _errors(json_schema("/gripwatch/events"), moved) == [
        "'dest_path' is a required property"
    ]
    assert _errors(json_schema("/gripwatch/events"), {**moved, "dest_path": "/p/b.stl"}) == []


def test_result_schema_matches_the_documented_example() -> None:
    """The example of docs/result-format.md (comments stripped) is a valid result."""
    doc = (Path(__file__).resolve().parents[1] / "docs" / "result-format.md").read_text("utf-8")
    block = doc.split("```jsonc", 1)[1].split("```", 1)[0]
    lines = [line.split("//", 1)[0] for line in block.splitlines()]
    text = "\n".join(lines).replace('"sha256": "…"', '"sha256": "x"')
    text = text.replace("[ /* 0 to 2 grip objects as below */ ]", "[]")
    example = json.loads(text)
    assert _errors(result_schema(), example) == []


@pytest.mark.parametrize("topic", sorted(JSON_TOPICS))
def test_packaged_schemas_are_valid_draft_2020_12(topic: str) -> None:
    jsonschema.Draft202012Validator.check_schema(json_schema(topic))
