"""The archive's JSON messages, built and encoded (pure functions, no I/O).

Each builder checks what the caller passed and returns the dict that is written; the
reader turns the same dicts back into records. Field meanings are in docs/archive.md.
"""

from __future__ import annotations

import json
import math
import platform
from collections.abc import Mapping
from importlib.metadata import PackageNotFoundError, version
from typing import Any

from gripwatch.archive.errors import ArchiveError
from gripwatch.archive.schemas import SCHEMA_VERSION

__all__ = [
    "EVENT_KINDS",
    "VERSIONED_DISTRIBUTIONS",
    "library_versions",
    "session_message",
    "event_message",
    "plan_message",
    "error_message",
    "encode",
]

EVENT_KINDS = ("created", "modified", "unchanged", "deleted", "moved")

# Distributions whose versions every session records: the ones that shape a result or a file.
VERSIONED_DISTRIBUTIONS = (
    "numpy",
    "shapely",
    "trimesh",
    "rerun-sdk",
    "mcap",
    "watchdog",
    "mcap-protobuf-support",
    "foxglove-schemas-protobuf",
)


def library_versions() -> dict[str, str | None]:
    """gripwatch, Python and library versions; None for a library that is not installed."""
    from gripwatch import __version__

    out: dict[str, str | None] = {"gripwatch": __version__, "python": platform.python_version()}
    for dist in VERSIONED_DISTRIBUTIONS:
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:
            out[dist] = None
    return out


def _int(where: str, name: str, value: Any, *, optional: bool = False) -> int | None:
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ArchiveError(where, f"{name} must be a whole number >= 0, got {value!r}")
    return int(value)


def _str(where: str, name: str, value: Any, *, optional: bool = False) -> str | None:
    if value is None and optional:
        return None
    if not isinstance(value, str):
        raise ArchiveError(where, f"{name} must be a string, got {value!r}")
    return value


def session_message(
    session: Mapping[str, Any],
    *,
    session_id: str,
    file_index: int,
    started_at_ns: int,
    pid: int,
    versions: Mapping[str, str | None],
) -> dict[str, Any]:
    """The ``/gripwatch/session`` message: the caller's keys plus identity and versions.

    Raises
    ------
    ArchiveError
        when ``session`` lacks ``command`` (str) or ``config`` (dict), or uses a key the
        writer sets itself.
    """
    where = "ArchiveWriter(session=...)"
    if not isinstance(session.get("command"), str):
        raise ArchiveError(where, f"'command' must be a string, got {session.get('command')!r}")
    if not isinstance(session.get("config"), dict):
        raise ArchiveError(where, "'config' must be a dict (Config.to_json())")
    own = ("schema_version", "session_id", "file_index", "started_at_ns", "pid", "versions")
    clash = sorted(k for k in session if k in own)
    if clash:
        raise ArchiveError(where, f"keys {clash} are set by the writer, not the caller")
    return {
        **session,
        "schema_version": str(SCHEMA_VERSION),
        "session_id": session_id,
        "file_index": file_index,
        "started_at_ns": started_at_ns,
        "pid": pid,
        "versions": dict(versions),
    }


def event_message(
    *,
    path: str,
    content_hash: str | None,
    size: int | None,
    kind: str,
    time_ns: int,
    dest_path: str | None = None,
    name: str | None = None,
    dest_name: str | None = None,
) -> dict[str, Any]:
    """The ``/gripwatch/events`` message for one change in the watched folder.

    ``name`` and ``dest_name`` (for ``moved``) are the parts the paths belong to; they are
    optional, so a reader falls back to the paths for archives written without them.
    """
    where = f"write_event({path!r})"
    if kind not in EVENT_KINDS:
        raise ArchiveError(where, f"kind must be one of {', '.join(EVENT_KINDS)}, got {kind!r}")
    if kind == "moved" and not isinstance(dest_path, str):
        raise ArchiveError(where, "kind 'moved' needs dest_path")
    if kind != "moved" and (dest_path is not None or dest_name is not None):
        raise ArchiveError(
            where, f"dest_path and dest_name are only for kind 'moved', not {kind!r}"
        )
    msg: dict[str, Any] = {
        "schema_version": str(SCHEMA_VERSION),
        "path": _str(where, "path", path),
        "content_hash": _str(where, "content_hash", content_hash, optional=True),
        "size": _int(where, "size", size, optional=True),
        "kind": kind,
        "time_ns": _int(where, "time_ns", time_ns),
    }
    if name is not None:
        msg["name"] = _str(where, "name", name)
    if dest_path is not None:
        msg["dest_path"] = dest_path
    if dest_name is not None:
        msg["dest_name"] = _str(where, "dest_name", dest_name)
    return msg


def plan_message(
    result: Mapping[str, Any],
    *,
    path: str,
    name: str,
    content_hash: str,
    revision: int,
    saved_at_ns: int,
) -> dict[str, Any]:
    """The ``/gripwatch/plans`` message: the plan result under ``result`` plus its identity."""
    where = f"write_plan({path!r})"
    if not isinstance(result, Mapping):
        raise ArchiveError(where, f"result must be a dict, got {type(result).__name__}")
    return {
        "schema_version": str(SCHEMA_VERSION),
        "name": _str(where, "name", name),
        "path": _str(where, "path", path),
        "content_hash": _str(where, "content_hash", content_hash),
        "revision": _int(where, "revision", revision),
        "saved_at_ns": _int(where, "saved_at_ns", saved_at_ns),
        "result": dict(result),
    }


def error_message(
    *,
    path: str,
    stage: str,
    message: str,
    name: str | None = None,
    revision: int | None = None,
    saved_at_ns: int | None = None,
) -> dict[str, Any]:
    """The ``/gripwatch/errors`` message for a part that could not be planned."""
    where = f"write_error({path!r})"
    return {
        "schema_version": str(SCHEMA_VERSION),
        "path": _str(where, "path", path),
        "stage": _str(where, "stage", stage),
        "message": _str(where, "message", message),
        "name": _str(where, "name", name, optional=True),
        "revision": _int(where, "revision", revision, optional=True),
        "saved_at_ns": _int(where, "saved_at_ns", saved_at_ns, optional=True),
    }


def _plain(value: Any) -> Any:
    # numpy scalars and arrays (anything with .tolist) become plain JSON values
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        return tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def _without_infinity(where: str, value: Any, at: str = "") -> Any:
    """Infinite floats as the strings "inf" / "-inf" (as Config.to_json writes them); NaN
    is refused, naming where it is."""
    if isinstance(value, float) and not math.isfinite(value):
        if math.isnan(value):
            raise ArchiveError(where, f"cannot archive NaN (at {at or 'the top'})")
        return "inf" if value > 0 else "-inf"
    if isinstance(value, Mapping):
        return {k: _without_infinity(where, v, f"{at}/{k}") for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_without_infinity(where, v, f"{at}/{i}") for i, v in enumerate(value)]
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        return _without_infinity(where, tolist(), at)
    return value


def encode(where: str, message: Mapping[str, Any]) -> bytes:
    """Strict JSON as UTF-8 bytes: JSON has no NaN or infinity, which other readers reject.

    An infinite number (an unlimited ``max_opening``) is written as the string ``"inf"``
    (or ``"-inf"``); numpy values are written as plain numbers and lists.

    Raises
    ------
    ArchiveError
        naming ``where`` and the key path when the message holds a NaN, or a value JSON
        cannot represent.
    """
    try:
        text = json.dumps(message, allow_nan=False, default=_plain, separators=(",", ":"))
    except ValueError:  # a non-finite float somewhere: the slow path finds and fixes it
        clean = _without_infinity(where, message)
        text = json.dumps(clean, allow_nan=False, default=_plain, separators=(",", ":"))
    except TypeError as exc:
        raise ArchiveError(where, f"cannot archive the message: {exc}") from exc
    return text.encode("utf-8")
