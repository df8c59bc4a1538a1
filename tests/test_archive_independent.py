"""A second, independent MCAP implementation reads the archive: rerun's Rust ``rerun mcap``.

rerun-sdk is a dependency, so its ``rerun`` executable sits next to the interpreter in
every environment gripwatch is installed in (CI included). ``mcap check`` and ``mcap
info`` parse the file's structure; ``mcap convert`` decodes every message (the
protobuf SceneUpdate field by field, the JSON payloads as raw bytes) into an .rrd file,
read back here with rerun's own reader.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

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
from rerun.chunk import RrdReader

from gripwatch.archive import ArchiveWriter, read_archive


def _rerun() -> Path:
    beside = Path(sys.executable).parent / "rerun"
    found = beside if beside.exists() else shutil.which("rerun")
    if found is None:
        pytest.fail(
            f"no rerun executable beside {sys.executable} or on PATH: is rerun-sdk installed?"
        )
    return Path(found)


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "RUST_LOG": "error"}
    return subprocess.run(
        [str(_rerun()), "mcap", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )


def _channel_table(info_stdout: str) -> dict[str, tuple[int, str, str]]:
    """``rerun mcap info``'s channel rows: topic -> (messages, schema name, encoding)."""
    rows: dict[str, tuple[int, str, str]] = {}
    pattern = re.compile(
        r"^\s*\d+\s+(/\S+)\s+(\d+)\s+.*?\s(\S+)\s+(jsonschema / json|protobuf)\s*$"
    )
    for line in info_stdout.splitlines():
        m = pattern.match(line)
        if m:
            rows[m.group(1)] = (int(m.group(2)), m.group(3), m.group(4))
    return rows


def _archive(tmp_path: Path) -> Path:
    with ArchiveWriter(tmp_path / "run.mcap", session=session()) as w:
        w.write_event(path="/p/trap.stl", content_hash=HASH_A, size=1, kind="created")
        write_revisions(w, trapezoid_revisions())
        w.write_plan(
            u_result(),
            path="/p/u.stl",
            name="bracket_ü",
            content_hash=HASH_A,
            revision=1,
            saved_at_ns=T0_NS + 7,
        )
    return w.paths[0]


def test_rerun_mcap_check_and_info_accept_the_file(tmp_path: Path) -> None:
    path = _archive(tmp_path)
    check = _run("check", str(path))
    assert check.returncode == 0, check.stderr
    statuses = {
        m.group(2): m.group(1)
        for m in re.finditer(r"^(\w+)\s+\d+\s+\d+\s+(/\S+)", check.stdout, flags=re.M)
    }
    assert statuses == {
        t: "ok"
        for t in (
            "/gripwatch/session",
            "/gripwatch/events",
            "/gripwatch/plans",
            "/gripwatch/errors",
            "/gripwatch/scene",
        )
    }
    info = _run("info", str(path))
    assert info.returncode == 0, info.stderr
    assert _channel_table(info.stdout) == {
        "/gripwatch/session": (1, "gripwatch.Session", "jsonschema / json"),
        "/gripwatch/events": (1, "gripwatch.Event", "jsonschema / json"),
        "/gripwatch/plans": (4, "gripwatch.Plan", "jsonschema / json"),
        "/gripwatch/errors": (1, "gripwatch.Error", "jsonschema / json"),
        "/gripwatch/scene": (4, "foxglove.SceneUpdate", "protobuf"),
    }


def _converted(path: Path, out: Path) -> dict[str, list[tuple[int, Any]]]:
    """entity path -> [(log time, message)] from ``rerun mcap convert``, in log-time order."""
    done = _run("convert", "-o", str(out), str(path))
    assert done.returncode == 0, done.stderr
    rows: dict[str, list[tuple[int, Any]]] = {}
    for chunk in RrdReader(str(out)).stream():
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        times = batch.column("message_log_time").cast("int64").to_pylist()
        if "McapMessage:data" in batch.column_names:
            values = [json.loads(bytes(v[0])) for v in batch.column("McapMessage:data").to_pylist()]
        else:
            values = [v[0] for v in batch.column("foxglove.SceneUpdate:message").to_pylist()]
        rows.setdefault(chunk.entity_path, []).extend(zip(times, values, strict=True))
    return {k: sorted(v, key=lambda tv: tv[0]) for k, v in rows.items()}


def test_rerun_decodes_every_message_to_the_values_written(tmp_path: Path) -> None:
    path = _archive(tmp_path)
    rows = _converted(path, tmp_path / "run.rrd")
    plans = [m for _t, m in rows["/gripwatch/plans"]]
    revisions = trapezoid_revisions()
    assert [p["result"] for p in plans] == [
        *(r["result"] for r in revisions if "result" in r),
        u_result(),
    ]
    assert [(p["name"], p["revision"], p["saved_at_ns"]) for p in plans] == [
        ("trap", 1, T0_NS),
        ("trap", 2, T0_NS + 60_000_000_000),
        ("trap", 4, T0_NS + 180_000_000_000),
        ("bracket_ü", 1, T0_NS + 7),
    ]
    (error,) = [m for _t, m in rows["/gripwatch/errors"]]
    assert (error["stage"], error["revision"]) == ("load", 3)
    (sess,) = [m for _t, m in rows["/gripwatch/session"]]
    assert sess["config"] == session()["config"]
    # the SceneUpdate, decoded by rerun's protobuf reader from the schema in the file
    scene = rows["/gripwatch/scene"][-1][1]
    (entity,) = scene["entities"]
    assert entity["id"] == "bracket_ü" and entity["frame_id"] == "plane"
    outline = entity["lines"][0]
    assert outline["type"]["name"] == "LINE_LOOP"
    assert [[p["x"], p["y"]] for p in outline["points"]] == u_result()["slice"]["rings"][0][
        "points"
    ]
    best = entity["lines"][-1]
    assert best["type"]["name"] == "LINE_LIST"
    assert [[p["x"], p["y"]] for p in best["points"]] == [
        u_result()["grips"][0]["p"],
        u_result()["grips"][0]["q"],
    ]


def test_rerun_recovers_the_same_messages_from_an_unclosed_file(tmp_path: Path) -> None:
    """Cut inside the last plan's chunk, as a kill would: both readers agree on what is left."""
    with ArchiveWriter(tmp_path / "full.mcap", session=session()) as w:
        for k in range(1, 6):
            write_u_plan(w, revision=k, saved_at_ns=T0_NS + k)
        size_before_last = w.paths[0].stat().st_size
        write_u_plan(w, revision=6, saved_at_ns=T0_NS + 6)
        size_after_last = w.paths[0].stat().st_size
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(w.paths[0].read_bytes()[: (size_before_last + size_after_last) // 2])
    ours = read_archive([cut])
    assert [p.revision for p in ours.plans] == [1, 2, 3, 4, 5]
    assert ours.notes == [
        f"{cut}: not closed (writer killed or disk full?), 11 complete messages recovered"
    ]
    theirs = _run("info", "--recover", str(cut))
    assert theirs.returncode == 0, theirs.stderr
    table = _channel_table(theirs.stdout)
    assert {t: n for t, (n, _s, _e) in table.items() if n} == {
        "/gripwatch/session": 1,
        "/gripwatch/plans": 5,
        "/gripwatch/scene": 5,
    }
