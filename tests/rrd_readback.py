"""Read a recording back with rerun's own reader (``rerun.chunk.RrdReader``) for the tests."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import pyarrow as pa
from rerun.chunk import RrdReader

DATA = Path(__file__).resolve().parent / "data"
ROW_ID = "rerun.controls.RowId"


def load_result(name: str) -> dict[str, Any]:
    """A hand-made plan result from tests/data (see tests/data/README.md)."""
    with (DATA / f"{name}.json").open(encoding="utf-8") as f:
        return json.load(f)  # type: ignore[no-any-return]


def _rows(record_batch: pa.RecordBatch) -> list[dict[str, Any]]:
    columns = {}
    for name, col in zip(record_batch.schema.names, record_batch.columns, strict=True):
        if name == ROW_ID:
            continue
        if pa.types.is_timestamp(col.type):
            col = col.cast(pa.int64())
        columns[name] = col.to_pylist()
    return [{k: v[i] for k, v in columns.items()} for i in range(record_batch.num_rows)]


def read_recording(path: Path) -> dict[str, list[dict[str, Any]]]:
    """Entity path -> rows of the file's (first) recording; static rows first, then by revision.

    Each row maps a column name (``revision``, ``saved_at``, ``LineStrips2D:strips``, an
    AnyValues key, ...) to its value; timestamps come back as integer nanoseconds.
    """
    out: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        out[chunk.entity_path].extend(_rows(chunk.to_record_batch()))
    for rows in out.values():
        rows.sort(key=lambda r: (r.get("revision") is not None, r.get("revision") or 0))
    return dict(out)


def read_blueprints(path: Path) -> list[dict[str, list[dict[str, Any]]]]:
    """Each blueprint store in the file, as entity path -> rows."""
    reader = RrdReader(path)
    stores = []
    for entry in reader.blueprints():
        rows: dict[str, list[dict[str, Any]]] = defaultdict(list)
        for chunk in reader.stream(store=entry):
            rows[chunk.entity_path].extend(_rows(chunk.to_record_batch()))
        stores.append(dict(rows))
    return stores


def latest(rows: list[dict[str, Any]], column: str, revision: int) -> Any:
    """The value of ``column`` a viewer shows at ``revision`` (latest-at, statics included)."""
    value = None
    for row in rows:
        rev = row.get("revision")
        if (rev is None or rev <= revision) and column in row:
            value = row[column]
    return value


def temporal(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows logged on the timelines (not static)."""
    return [r for r in rows if r.get("revision") is not None]
