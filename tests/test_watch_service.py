"""The watcher end to end in-process: real watchdog observer, real folders, real files,
real worker processes running a real (small) GeoJSON planner."""

from __future__ import annotations

import hashlib
import io
import json
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import pytest
from watch_support import Collect, plan_with_delay, running, square, write_atomic

from gripwatch.config import Config, load_config
from gripwatch.watch.service import WatchService
from gripwatch.watch.unseen import Unseen


def config(**watch: object) -> Config:
    base = load_config()
    part = {k: watch.pop(k) for k in ("max_file_mb",) if k in watch}
    return replace(base, watch=replace(base.watch, **watch), part=replace(base.part, **part))


def service(root: Path, out: Collect, **watch: object) -> WatchService:
    return WatchService(root, config(**watch), outputs=[out], plan_fn=plan_with_delay,
                        out=io.StringIO())


def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def settle(out: Collect, seconds: float = 1.5) -> None:
    """Give the watcher time to do anything more it would do (used before 'nothing else')."""
    time.sleep(seconds)


def test_a_burst_of_20_saves_in_a_second_gives_one_plan_of_the_final_content(
    tmp_path: Path,
) -> None:
    out = Collect()
    part = tmp_path / "part.geojson"
    with running(service(tmp_path, out)):
        for i in range(20):
            part.write_bytes(square(i + 1, tag=f"s{i}"))
            time.sleep(0.045)
        final = part.read_bytes()
        out.wait_for(lambda o: len(o.plans) >= 1)
        settle(out)
    assert [p.content_hash for p in out.plans] == [sha(final)]
    assert out.plans[0].result["slice"]["area"] == 400.0
    assert out.plans[0].revision == 1
    # one event for the one content read; the watcher's own read caused nothing more
    assert [(e.kind, e.content_hash) for e in out.events] == [("created", sha(final))]
    assert out.errors == [] and out.closed


def test_temp_then_rename_saves_are_each_planned_once(tmp_path: Path) -> None:
    out = Collect()
    part = tmp_path / "bracket.geojson"
    contents = [square(10 + i, tag=f"r{i}") for i in range(3)]
    with running(service(tmp_path, out)):
        for i, data in enumerate(contents):
            write_atomic(part, data)
            out.wait_for(lambda o, n=i + 1: len(o.plans) >= n)
        settle(out)
    assert [p.content_hash for p in out.plans] == [sha(c) for c in contents]
    assert [p.revision for p in out.plans] == [1, 2, 3]
    assert [e.kind for e in out.events] == ["created", "modified", "modified"]
    assert all(e.path == part for e in out.events)  # the .tmp files never show up
    assert [p.change.first for p in out.plans] == [True, False, False]


def test_a_slow_writer_appending_over_two_seconds_is_planned_once_from_the_complete_file(
    tmp_path: Path,
) -> None:
    """Pauses (0.6 s) longer than stable_s (0.3 s): only the writer's close says it is done."""
    out = Collect()
    data = square(7, tag="slow" + "x" * 400)
    chunks = [data[i:i + len(data) // 4 + 1] for i in range(0, len(data), len(data) // 4 + 1)]
    with running(service(tmp_path, out)):
        with open(tmp_path / "slow.geojson", "wb") as f:
            for chunk in chunks:
                f.write(chunk)
                f.flush()
                time.sleep(0.6)
        out.wait_for(lambda o: len(o.plans) >= 1)
        settle(out)
    assert len(chunks) == 4
    assert [p.content_hash for p in out.plans] == [sha(data)]
    assert out.errors == []  # a partial read would have failed to parse


def test_200_parts_times_5_revisions_none_lost(tmp_path: Path) -> None:
    """Rounds 1, 2, 4 are overwritten within milliseconds; round 3 stays until planned
    (seconds); round 5 stays.

    Every content that stayed longer than the stability wait (plus dispatch slack) is
    planned, every final content is planned, nothing is planned twice or from a content
    that lived shorter than stable_s.
    """
    out = Collect()
    names = [f"p{i:03d}" for i in range(200)]
    written: dict[tuple[str, int], float] = {}
    revision_of: dict[str, int] = {}
    cfg = config()
    with running(service(tmp_path, out)):
        for rev in range(1, 6):
            for name in names:
                data = square(1 + rev, tag=f"{name}-" + "x" * rev)  # sizes differ by rev
                revision_of[sha(data)] = rev
                (tmp_path / f"{name}.geojson").write_bytes(data)
                written[(name, rev)] = time.monotonic()
            if rev == 3:  # stays until every part's round-3 content is planned
                out.wait_for(lambda o: sum(revision_of[p.content_hash] == 3 for p in o.plans)
                             >= len(names), timeout_s=60)
        out.wait_for(lambda o: {p.name for p in o.plans if revision_of[p.content_hash] == 5}
                     >= set(names), timeout_s=60)
        settle(out)
    planned: dict[str, list[int]] = {}
    for p in out.plans:
        assert p.result["part"]["sha256"] == p.content_hash
        planned.setdefault(p.name, []).append(revision_of[p.content_hash])
    wait_s = cfg.watch.debounce_s + cfg.watch.stable_s
    for name in names:
        revs = planned[name]
        assert revs == sorted(set(revs)), (name, revs)  # in order, none twice
        for rev in range(1, 6):
            lived = (written.get((name, rev + 1), float("inf")) - written[(name, rev)])
            if lived > wait_s + 1.5:
                assert rev in revs, (name, rev, lived)
            if lived < cfg.watch.stable_s:
                assert rev not in revs, (name, rev, lived)
        assert revs[-1] == 5 and 3 in revs
    assert out.errors == []


def test_a_corrupt_file_gives_an_error_and_the_service_goes_on(tmp_path: Path) -> None:
    out = Collect()
    part = tmp_path / "part.geojson"
    with running(service(tmp_path, out)):
        write_atomic(part, b'{"type": "Feature", "geometry": ')  # truncated export
        out.wait_for(lambda o: len(o.errors) >= 1)
        write_atomic(part, square(4))
        write_atomic(tmp_path / "other.geojson", square(2))
        out.wait_for(lambda o: len(o.plans) >= 2)
    (err,) = out.errors
    assert (err.name, err.stage, err.revision) == ("part", "read", 1)
    assert "not valid JSON" in err.message
    assert sorted((p.name, p.revision) for p in out.plans) == [("other", 1), ("part", 2)]


def test_a_link_pointing_outside_the_folder_is_not_followed(tmp_path: Path) -> None:
    watched, outside = tmp_path / "watched", tmp_path / "outside"
    watched.mkdir()
    outside.mkdir()
    (outside / "secret.geojson").write_bytes(square(9))
    (watched / "inside.geojson").write_bytes(square(3))
    out = Collect()
    with running(service(watched, out)):
        out.wait_for(lambda o: len(o.plans) >= 1)
        os.symlink(outside / "secret.geojson", watched / "link.geojson")
        os.symlink(watched / "inside.geojson", watched / "alias.geojson")  # inside: followed
        os.symlink(outside, watched / "linked_dir")  # a folder link: not descended
        out.wait_for(lambda o: len(o.plans) >= 2 and len(o.notes) >= 1)
        (outside / "secret.geojson").write_bytes(square(10))
        settle(out)
    assert sorted(p.name for p in out.plans) == ["alias", "inside"]
    assert [n.key for n in out.notes] == ["link.geojson"]
    assert str(outside / "secret.geojson") in out.notes[0].text


@pytest.mark.parametrize("polling", [False, True])
def test_a_save_to_a_links_target_plans_the_link_again_too(tmp_path: Path, polling: bool) -> None:
    # inotify reports a save to the target only: the link used to keep its old plan there
    out = Collect()
    target = tmp_path / "target.geojson"
    target.write_bytes(square(3))
    os.symlink("target.geojson", tmp_path / "link.geojson")
    with running(service(tmp_path, out, polling=polling)):
        out.wait_for(lambda o: len(o.plans) >= 2)
        target.write_bytes(square(4))
        out.wait_for(lambda o: len(o.plans) >= 4)
        write_atomic(target, square(5))
        out.wait_for(lambda o: len(o.plans) >= 6)
        target.unlink()
        out.wait_for(lambda o: len(o.events) >= 8)
        settle(out)
    areas = {
        name: [p.result["slice"]["area"] for p in out.plans if p.name == name]
        for name in ("link", "target")
    }
    assert areas == {"link": [9.0, 16.0, 25.0], "target": [9.0, 16.0, 25.0]}
    assert sorted(e.name for e in out.events if e.kind == "deleted") == ["link", "target"]


@pytest.mark.parametrize("polling", [False, True])
def test_links_follow_a_target_made_again_and_a_chain_re_pointed(
    tmp_path: Path, polling: bool
) -> None:
    # A link was forgotten once its target was deleted, and a link to a link kept the
    # end of the chain it first saw after the middle link was re-pointed.
    out = Collect()
    (tmp_path / "t.geojson").write_bytes(square(3))
    (tmp_path / "u.geojson").write_bytes(square(4))
    os.symlink("t.geojson", tmp_path / "l.geojson")
    os.symlink("l.geojson", tmp_path / "ll.geojson")
    with running(service(tmp_path, out, polling=polling)):
        out.wait_for(lambda o: len(o.plans) >= 4)
        (tmp_path / "t.geojson").unlink()
        out.wait_for(lambda o: sum(e.kind == "deleted" for e in o.events) >= 3)
        (tmp_path / "t.geojson").write_bytes(square(5))
        out.wait_for(lambda o: len(o.plans) >= 7)
        os.symlink("u.geojson", tmp_path / "l.tmp")  # as ln -sfn re-points a link
        os.replace(tmp_path / "l.tmp", tmp_path / "l.geojson")
        out.wait_for(lambda o: len(o.plans) >= 9)
        (tmp_path / "u.geojson").write_bytes(square(6))
        out.wait_for(lambda o: len(o.plans) >= 12)
        settle(out)
    areas = {
        name: [p.result["slice"]["area"] for p in out.plans if p.name == name]
        for name in ("t", "u", "l", "ll")
    }
    assert areas == {
        "t": [9.0, 25.0],
        "u": [16.0, 36.0],
        "l": [9.0, 25.0, 16.0, 36.0],
        "ll": [9.0, 25.0, 16.0, 36.0],
    }


def test_unchanged_resave_deletes_and_renames_are_recorded(tmp_path: Path) -> None:
    out = Collect()
    a = tmp_path / "a.geojson"
    with running(service(tmp_path, out)):
        a.write_bytes(square(3))
        out.wait_for(lambda o: len(o.plans) >= 1)
        write_atomic(a, square(3))  # same bytes saved again
        out.wait_for(lambda o: any(e.kind == "unchanged" for e in o.events))
        a.rename(tmp_path / "b.geojson")
        out.wait_for(lambda o: len(o.plans) >= 2)
        (tmp_path / "b.geojson").unlink()
        out.wait_for(lambda o: any(e.kind == "deleted" for e in o.events))
    kinds = [(e.kind, e.name) for e in out.events]
    assert kinds == [("created", "a"), ("unchanged", "a"), ("moved", "a"), ("created", "b"),
                     ("deleted", "b")]
    moved = out.events[2]
    assert moved.dest_path == tmp_path / "b.geojson" and moved.content_hash == sha(square(3))
    assert [(p.name, p.revision) for p in out.plans] == [("a", 1), ("b", 1)]


def test_same_stem_in_two_subfolders_are_two_parts_and_scan_at_start_finds_them(
    tmp_path: Path,
) -> None:
    for sub, side in (("left", 2), ("right", 3)):
        (tmp_path / sub).mkdir()
        (tmp_path / sub / "bracket.geojson").write_bytes(square(side))
    (tmp_path / ".hidden").mkdir()
    (tmp_path / ".hidden" / "x.geojson").write_bytes(square(1))
    (tmp_path / "~$lock.geojson").write_bytes(b"lock")
    (tmp_path / "notes.txt").write_text("not a part")
    out = Collect()
    with running(service(tmp_path, out)):
        out.wait_for(lambda o: len(o.plans) >= 2)
        (tmp_path / "new").mkdir()
        (tmp_path / "new" / "bracket.geojson").write_bytes(square(4))
        out.wait_for(lambda o: len(o.plans) >= 3)
        settle(out, 1.0)
    areas = {p.name: p.result["slice"]["area"] for p in out.plans}
    assert areas == {"left/bracket": 4.0, "right/bracket": 9.0, "new/bracket": 16.0}
    assert all(p.revision == 1 for p in out.plans)


def test_without_scan_at_start_existing_parts_wait_for_their_next_save(tmp_path: Path) -> None:
    (tmp_path / "old.geojson").write_bytes(square(2))
    out = Collect()
    with running(service(tmp_path, out, scan_at_start=False)):
        (tmp_path / "new.geojson").write_bytes(square(3))
        out.wait_for(lambda o: len(o.plans) >= 1)
        settle(out, 1.0)
    assert [p.name for p in out.plans] == ["new"]


def test_a_part_past_the_timeout_is_cancelled_and_the_others_go_on(tmp_path: Path) -> None:
    out = Collect()
    with running(service(tmp_path, out, part_timeout_s=2.0, workers=1)) as svc:
        (tmp_path / "stuck.geojson").write_bytes(square(5, sleep_s=60))
        out.wait_for(lambda o: len(o.events) >= 1)
        for i in range(3):
            (tmp_path / f"ok{i}.geojson").write_bytes(square(i + 1))
        out.wait_for(lambda o: len(o.errors) >= 1 and len(o.plans) >= 3, timeout_s=60)
    (err,) = out.errors
    assert (err.name, err.stage) == ("stuck", "timeout")
    assert "part_timeout_s" in err.message
    assert sorted(p.name for p in out.plans) == ["ok0", "ok1", "ok2"]
    assert svc.counts["errors"] == 1


def test_a_file_above_max_file_mb_is_refused_without_reading(tmp_path: Path) -> None:
    out = Collect()
    with running(service(tmp_path, out, max_file_mb=0.001)):
        (tmp_path / "huge.geojson").write_bytes(square(3, tag="x" * 2000))
        (tmp_path / "small.geojson").write_bytes(square(3))
        out.wait_for(lambda o: len(o.errors) >= 1 and len(o.plans) >= 1)
    (err,) = out.errors
    assert (err.name, err.stage) == ("huge", "read")
    size = (tmp_path / "huge.geojson").stat().st_size
    # the words of `plan` (docs/parts.md), not words of its own
    assert err.message == (f"file is {size / 1e6:.4g} MB, over the 0.001 MB limit "
                           "(part.max_file_mb)")
    # the huge one was never read: its event has no content
    assert sorted((e.name, e.kind, e.content_hash) for e in out.events) == [
        ("huge", "created", ""), ("small", "created", sha(square(3)))]


def test_the_polling_observer_plans_a_save_once(tmp_path: Path) -> None:
    out = Collect()
    part = tmp_path / "p.geojson"
    svc = service(tmp_path, out, polling=True, poll_interval_s=0.2, polling_stable_s=0.6)
    with running(svc):
        write_atomic(part, square(2))
        out.wait_for(lambda o: len(o.plans) >= 1)
        write_atomic(part, square(3))
        out.wait_for(lambda o: len(o.plans) >= 2)
        settle(out, 1.0)
    assert [p.result["slice"]["area"] for p in out.plans] == [4.0, 9.0]
    assert [e.kind for e in out.events] == ["created", "modified"]


@pytest.mark.parametrize("kind", ["geojson"])
def test_plan_results_carry_the_part_name_and_json_round_trips(tmp_path: Path, kind: str) -> None:
    out = Collect()
    (tmp_path / "sub").mkdir()
    with running(service(tmp_path, out)):
        (tmp_path / "sub" / f"x.{kind}").write_bytes(square(2))
        out.wait_for(lambda o: len(o.plans) >= 1)
    (plan,) = out.plans
    assert plan.result["part"]["name"] == "sub/x"
    assert json.loads(json.dumps(plan.result)) == plan.result
    assert plan.saved_at_ns == (tmp_path / "sub" / "x.geojson").stat().st_mtime_ns


@pytest.mark.parametrize(("grace_s", "planned"), [(30.0, True), (0.0, False)])
def test_stopping_finishes_or_cancels_work_in_flight(
    tmp_path: Path, grace_s: float, planned: bool
) -> None:
    out = Collect()
    svc = service(tmp_path, out, shutdown_grace_s=grace_s)
    with running(svc):
        (tmp_path / "slow.geojson").write_bytes(square(3, sleep_s=2.0))
        out.wait_for(lambda o: len(o.events) >= 1)  # read and handed to a worker
    assert out.closed
    if planned:
        assert [p.name for p in out.plans] == ["slow"] and out.notes == []
    else:
        assert out.plans == [] and out.errors == []
        assert [n.key for n in out.notes] == ["slow.geojson"]
        assert "planned at the next start" in out.notes[0].text


def test_a_folder_moved_out_deletes_its_parts_and_a_renamed_folder_renames_them(
    tmp_path: Path,
) -> None:
    watched, away = tmp_path / "watched", tmp_path / "away"
    watched.mkdir()
    for sub in ("old", "keep"):
        (watched / sub).mkdir()
        (watched / sub / "p.geojson").write_bytes(square(2 if sub == "old" else 3))
    out = Collect()
    with running(service(watched, out)):
        out.wait_for(lambda o: len(o.plans) >= 2)
        (watched / "old").rename(away)  # out of the watch: no file events of its own
        out.wait_for(lambda o: any(e.kind == "deleted" for e in o.events))
        (watched / "keep").rename(watched / "kept")
        out.wait_for(lambda o: len(o.plans) >= 3)
        settle(out, 1.0)
    kinds = [(e.kind, e.name) for e in out.events[2:]]
    assert kinds == [("deleted", "old/p"), ("moved", "keep/p"), ("created", "kept/p")]
    assert sorted(p.name for p in out.plans) == ["keep/p", "kept/p", "old/p"]


def test_a_part_that_crashes_its_worker_is_an_error_and_the_worker_is_replaced(
    tmp_path: Path,
) -> None:
    out = Collect()
    with running(service(tmp_path, out, workers=1)):
        (tmp_path / "crash.geojson").write_bytes(square(2, exit_code=3))
        out.wait_for(lambda o: len(o.errors) >= 1)
        (tmp_path / "fine.geojson").write_bytes(square(2))
        out.wait_for(lambda o: len(o.plans) >= 1)
    (err,) = out.errors
    assert (err.name, err.stage, err.message) == (
        "crash", "plan", "the planning process died (exit code 3)")
    assert [p.name for p in out.plans] == ["fine"]


def test_a_second_stop_request_cancels_work_in_flight_at_once(tmp_path: Path) -> None:
    out = Collect()
    svc = service(tmp_path, out, shutdown_grace_s=60.0)
    with running(svc):
        (tmp_path / "slow.geojson").write_bytes(square(3, sleep_s=8.0))
        out.wait_for(lambda o: len(o.events) >= 1)
        svc.request_stop()  # the first: finish what is in flight ...
        time.sleep(0.5)
        svc.request_stop()  # ... the second: cancel it
    assert out.plans == [] and [n.key for n in out.notes] == ["slow.geojson"]


def test_names_it_cannot_carry_and_paths_it_cannot_look_at_are_notes(tmp_path: Path) -> None:
    # a symlink loop and a file name that is not UTF-8 used to end the watcher
    out = Collect()
    with running(service(tmp_path, out)):
        os.symlink("loop.geojson", tmp_path / "loop.geojson")
        with open(os.fsencode(tmp_path) + b"/bad\xffname.geojson", "wb") as f:
            f.write(square(4))
        (tmp_path / "good.geojson").write_bytes(square(3))
        out.wait_for(lambda o: len(o.plans) >= 1 and len(o.notes) >= 2)
        settle(out)
    assert [p.name for p in out.plans] == ["good"]
    assert sorted(n.text for n in out.notes) == [
        "cannot look at loop.geojson: Too many levels of symbolic links",
        "ignored bad\\xffname.geojson: its file name is not valid UTF-8; rename it to have it "
        "watched",
    ]
    assert out.errors == []


def test_parts_still_queued_when_the_watcher_stops_are_each_said_not_planned(
    tmp_path: Path,
) -> None:
    # Only the part in flight used to get its line; the queued ones vanished without one.
    out = Collect()
    svc = service(tmp_path, out, workers=1, shutdown_grace_s=0.2)
    with running(svc):
        for name in ("a", "b", "c"):
            (tmp_path / f"{name}.geojson").write_bytes(square(3, tag=name, sleep_s=5.0))
        deadline = time.monotonic() + 30
        while svc.decider.queued() != 2 and time.monotonic() < deadline:
            time.sleep(0.05)  # one part in the worker (once it has started), two waiting
        assert svc.decider.queued() == 2
    said = sorted(n.text for n in out.notes)
    assert said == [f"{name}: not planned, the watcher stopped first; it is planned at the next "
                    "start" for name in ("a", "b", "c")]
    assert out.plans == [] and out.errors == []


@contextmanager
def _a_planned_then_deleted(folder: Path, out: Collect, *, polling: bool) -> Iterator[None]:
    """A service watching ``folder``, with part ``a`` planned and then the folder deleted."""
    import shutil

    folder.mkdir()
    svc = WatchService(folder, config(poll_interval_s=0.2), outputs=[out],
                       plan_fn=plan_with_delay, polling=polling, out=io.StringIO())
    with running(svc):
        write_atomic(folder / "a.geojson", square(2))
        out.wait_for(lambda o: len(o.plans) >= 1)
        shutil.rmtree(folder)
        yield


@pytest.mark.parametrize("polling", [False, True])
def test_a_watched_folder_deleted_and_made_again_is_watched_again(
    tmp_path: Path, polling: bool
) -> None:
    # The designer deletes the export folder and exports into a new one of the same name:
    # the watcher used to go on running, said nothing, and never saw another save.
    folder, out = tmp_path / "export", Collect()
    with _a_planned_then_deleted(folder, out, polling=polling):
        out.wait_for(lambda o: any("is gone" in n.text for n in o.notes))
        # its part is deleted while the folder is gone (the polling observer used to say
        # so only once the folder was back)
        out.wait_for(lambda o: any(e.kind == "deleted" for e in o.events))
        folder.mkdir()
        out.wait_for(lambda o: any("is back" in n.text for n in o.notes))
        write_atomic(folder / "b.geojson", square(3))
        out.wait_for(lambda o: len(o.plans) >= 2)
        write_atomic(folder / "b.geojson", square(4))  # and its next save too
        out.wait_for(lambda o: len(o.plans) >= 3)
    assert [(p.name, p.result["slice"]["area"]) for p in out.plans] == [
        ("a", 4.0), ("b", 9.0), ("b", 16.0)]
    assert [n.text for n in out.notes] == [
        f"the watched folder {folder} is gone; waiting for it to be back",
        f"the watched folder {folder} is back",
    ]
    assert [(e.name, e.kind) for e in out.events if e.kind == "deleted"] == [("a", "deleted")]


@pytest.mark.parametrize("polling", [False, True])
def test_a_watched_folder_replaced_between_two_looks_is_watched_again(
    tmp_path: Path, polling: bool
) -> None:
    # Deleted and made again at once: the folder looked the same to a check of whether
    # it is there, and inotify stayed on the deleted one for good.
    folder, out = tmp_path / "export", Collect()
    with _a_planned_then_deleted(folder, out, polling=polling):
        folder.mkdir()
        write_atomic(folder / "b.geojson", square(3))
        out.wait_for(lambda o: len(o.plans) >= 2)
    assert [(p.name, p.result["slice"]["area"]) for p in out.plans] == [("a", 4.0), ("b", 9.0)]
    assert ("a", "deleted") in [(e.name, e.kind) for e in out.events]
    gone = f"the watched folder {folder} is gone; waiting for it to be back"
    assert [n.text for n in out.notes] in (
        [gone, f"the watched folder {folder} is back"],  # inotify saw the folder go
        [f"the watched folder {folder} was replaced by a new one; watching it"],  # a new inode
        [],  # the polling observer, when it saw the new folder's file before the check
    )


def test_parts_still_settling_when_the_watcher_stops_are_said_not_planned(
    tmp_path: Path,
) -> None:
    # Saved, but not yet past debounce and stability when the stop came: no line at all.
    out = Collect()
    svc = service(tmp_path, out, debounce_s=30.0)
    with running(svc):
        (tmp_path / "late.geojson").write_bytes(square(3))
        (tmp_path / "gone.geojson").write_bytes(square(3))
        deadline = time.monotonic() + 30
        while len(svc.decider.pending()) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        (tmp_path / "gone.geojson").unlink()  # deleted meanwhile: nothing to plan later
    assert [n.text for n in out.notes] == [
        "late: not planned, the watcher stopped first; it is planned at the next start"]
    assert out.plans == [] and out.errors == []


def test_a_stop_signal_before_the_service_exists_stops_it_once_attached(
    tmp_path: Path,
) -> None:
    # `gripwatch watch` stopped while it opened its archive and recording used to die
    # of the signal (status -15, an unfinished archive): the handler was not in place yet.
    import signal

    from gripwatch.watch.session import StopSignals

    (tmp_path / "a.geojson").write_bytes(square(2))
    out = Collect()
    stops = StopSignals()
    stops(signal.SIGTERM, None)  # as the handler is called, before any service exists
    svc = service(tmp_path, out)
    stops.attach(svc)
    t0 = time.monotonic()
    assert svc.run() == 0
    assert time.monotonic() - t0 < 30
    assert out.closed and out.plans == []
    assert [n.text for n in out.notes] == [
        "a: not planned, the watcher stopped first; it is planned at the next start"]


def test_a_part_deleted_while_it_is_planned_is_said_deleted_after_its_plan(
    tmp_path: Path,
) -> None:
    # The plan of the content saved before the delete used to come after "deleted", as
    # if the part had come back.
    from gripwatch.watch.records import EventRecord, PlanRecord

    out = Collect()
    with running(service(tmp_path, out)):
        (tmp_path / "slow.geojson").write_bytes(square(3, sleep_s=3.0))
        out.wait_for(lambda o: len(o.events) >= 1)  # read and handed to a worker
        (tmp_path / "slow.geojson").unlink()
        out.wait_for(lambda o: len(o.events) >= 2 and len(o.plans) >= 1)
    said = [(type(r).__name__, getattr(r, "kind", None)) for r in out.order
            if isinstance(r, EventRecord | PlanRecord)]
    assert said == [("EventRecord", "created"), ("PlanRecord", None), ("EventRecord", "deleted")]


def test_unreadable_folders_are_said_once_while_they_stay_so() -> None:
    """The scans' findings by hand (as root, permissions refuse nothing to make them):
    a folder is said once; while the watched folder itself cannot be listed the notes
    under it are kept; a folder listed again is said again when it is refused later."""
    unseen = Unseen()
    texts: list[str] = []
    denied = "Permission denied"
    for under, refused in (
        ("", [("secret", denied)]),
        ("", [("secret", denied)]),  # still so: not said again
        ("", [("", denied)]),  # the root refused: nothing under it was listed
        ("", [("secret", denied)]),  # the root is back, secret/ never was: not said again
        ("", []),  # secret/ listed again
        ("", [("secret", denied)]),  # and refused anew: said
        ("a", [("a/b", denied)]),  # a scan of a subfolder
        ("a", []),
        ("", [("secret", denied)]),  # a scan of a/ forgets only what is under a/
    ):
        texts += [text for _, text in unseen.folders_refused(under, refused)]
    assert texts == [
        "cannot look into secret/: Permission denied; its parts are not watched",
        "cannot look into the watched folder: Permission denied; its parts are not watched",
        "cannot look into secret/: Permission denied; its parts are not watched",
        "cannot look into a/b/: Permission denied; its parts are not watched",
    ]
