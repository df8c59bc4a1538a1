"""Which files are parts, and how watchdog's events become the watcher's notices."""

from __future__ import annotations

from pathlib import Path

from watchdog.events import (
    DirCreatedEvent,
    DirDeletedEvent,
    DirMovedEvent,
    EventsLostEvent,
    FileClosedEvent,
    FileClosedNoWriteEvent,
    FileCreatedEvent,
    FileDeletedEvent,
    FileModifiedEvent,
    FileMovedEvent,
    FileOpenedEvent,
)

from gripwatch.config import load_config
from gripwatch.watch.decisions import Change
from gripwatch.watch.observer import Notice, NoticeHandler
from gripwatch.watch.paths import PathRules, part_name


def handler(root: Path) -> tuple[NoticeHandler, list[Notice]]:
    got: list[Notice] = []
    return NoticeHandler(PathRules.from_settings(root, load_config().watch), got.append), got


def test_parts_and_ignored_files(tmp_path: Path) -> None:
    rules = PathRules.from_settings(tmp_path, load_config().watch)
    r = str(tmp_path)
    assert rules.key_of(f"{r}/bracket.STL") == "bracket.STL"  # extensions in any case
    assert rules.key_of(f"{r}/sub/deep/x.step") == "sub/deep/x.step"
    for ignored in ("~$bracket.stl", "bracket.stl.tmp", ".~lock.bracket.stl#", "x.stl.part",
                    ".hidden.stl", ".git/x.stl", "bracket.stl~", "notes.txt", "x.stl.swp"):
        assert rules.key_of(f"{r}/{ignored}") is None, ignored
    assert rules.key_of(f"{tmp_path.parent}/elsewhere.stl") is None
    assert part_name("sub/bracket.stl") == "sub/bracket" and part_name("a.b.stl") == "a.b"


def test_a_save_through_a_temporary_file_is_an_arrival(tmp_path: Path) -> None:
    h, got = handler(tmp_path)
    h.dispatch(FileCreatedEvent(f"{tmp_path}/part.stl.tmp"))
    h.dispatch(FileClosedEvent(f"{tmp_path}/part.stl.tmp"))
    h.dispatch(FileMovedEvent(f"{tmp_path}/part.stl.tmp", f"{tmp_path}/part.stl"))
    assert got == [Notice("file", "part.stl", Change.ARRIVED)]


def test_moves_between_in_and_out_of_the_watch(tmp_path: Path) -> None:
    h, got = handler(tmp_path)
    h.dispatch(FileMovedEvent(f"{tmp_path}/a.stl", f"{tmp_path}/b.stl"))
    h.dispatch(FileMovedEvent(f"{tmp_path}/b.stl", f"{tmp_path}/b.stl.bak"))
    h.dispatch(FileMovedEvent("", f"{tmp_path}/c.stl"))  # moved in from elsewhere
    h.dispatch(FileMovedEvent(f"{tmp_path}/c.stl", ""))  # moved out
    assert got == [Notice("moved", "a.stl", dest="b.stl"),
                   Notice("file", "b.stl", Change.VANISHED),
                   Notice("file", "c.stl", Change.ARRIVED),
                   Notice("file", "c.stl", Change.VANISHED)]


def test_writes_closes_deletes_and_what_is_left_out(tmp_path: Path) -> None:
    h, got = handler(tmp_path)
    p = f"{tmp_path}/a.stl"
    for event in (FileCreatedEvent(p), FileModifiedEvent(p), FileOpenedEvent(p),
                  FileClosedNoWriteEvent(p), FileClosedEvent(p), FileDeletedEvent(p)):
        h.dispatch(event)
    assert [n.change for n in got] == [Change.WRITTEN, Change.WRITTEN, Change.CLOSED,
                                       Change.VANISHED]


def test_folder_events_and_lost_events(tmp_path: Path) -> None:
    h, got = handler(tmp_path)
    h.dispatch(DirCreatedEvent(f"{tmp_path}/new"))
    h.dispatch(DirDeletedEvent(f"{tmp_path}/old"))
    h.dispatch(DirMovedEvent(f"{tmp_path}/x", f"{tmp_path}/y"))
    h.dispatch(DirMovedEvent(f"{tmp_path}/z", ""))
    h.dispatch(DirCreatedEvent(f"{tmp_path}/.git"))
    h.dispatch(EventsLostEvent(str(tmp_path), is_directory=True))
    assert got == [Notice("dir_new", "new"), Notice("dir_gone", "old"),
                   Notice("dir_gone", "x"), Notice("dir_new", "y"), Notice("dir_gone", "z"),
                   Notice("lost")]


def test_a_link_leads_one_hop_on_with_folder_links_on_its_way_followed(tmp_path: Path) -> None:
    # Through a folder link the hop was filed under a name no event carries ("dir/b3.stl"),
    # so a save to the real file did not plan the link again.
    import os

    root = tmp_path.resolve()
    (root / "deep" / "er").mkdir(parents=True)
    for name in ("deep/er/b3.stl", "deep/b2.stl", "b2.stl"):
        (root / name).write_text("solid x\nendsolid x\n")
    os.symlink("deep/er", root / "dir")
    os.symlink("dir/b3.stl", root / "y.stl")
    os.symlink("dir/../b2.stl", root / "x.stl")  # ".." after a folder link: deep/b2.stl
    os.symlink("y.stl", root / "yy.stl")  # a link to a link: one hop
    rules = PathRules.from_settings(root, load_config().watch)
    assert [rules.link_target(k) for k in ("y.stl", "x.stl", "yy.stl", "b2.stl")] == [
        "deep/er/b3.stl", "deep/b2.stl", "y.stl", None
    ]
