"""Replay: archived items in save order, each plan paired with its part's previous plan."""

from __future__ import annotations

from pathlib import Path

from archive_samples import HASH_A, T0_NS, session, trapezoid_revisions, u_result

from gripwatch.archive import ArchiveWriter, read_archive
from gripwatch.replay import ReplayError, ReplayPlan, iter_replay, part_name


def _ident(rev: dict[str, object]) -> dict[str, object]:
    return {k: rev[k] for k in ("path", "name", "revision", "saved_at_ns")}


def test_items_come_in_save_order_across_files_and_write_order(tmp_path: Path) -> None:
    """Two sessions wrote the revisions out of order (a slow worker); replay sorts them."""
    r1, r2, r3, r4 = trapezoid_revisions()
    with ArchiveWriter(tmp_path / "a.mcap", session=session()) as a:
        a.write_plan(r4["result"], content_hash=r4["content_hash"], **_ident(r4))
        a.write_plan(r1["result"], content_hash=r1["content_hash"], **_ident(r1))
    with ArchiveWriter(tmp_path / "b.mcap", session=session()) as b:
        b.write_error(**_ident(r3), **r3["error"])
        b.write_plan(r2["result"], content_hash=r2["content_hash"], **_ident(r2))
    items = list(iter_replay(read_archive([tmp_path / "a.mcap", tmp_path / "b.mcap"])))
    assert [(type(i).__name__, i.revision) for i in items] == [
        ("ReplayPlan", 1), ("ReplayPlan", 2), ("ReplayError", 3), ("ReplayPlan", 4)]
    plans = [i for i in items if isinstance(i, ReplayPlan)]
    assert [p.result for p in plans] == [r1["result"], r2["result"], r4["result"]]
    # the error at revision 3 does not reset the comparison: 4 is compared with 2
    assert [p.previous for p in plans] == [None, r1["result"], r2["result"]]
    assert [p.file.name for p in plans] == ["a.mcap", "b.mcap", "a.mcap"]


def test_error_without_save_time_is_placed_at_its_archive_time(tmp_path: Path) -> None:
    with ArchiveWriter(tmp_path / "e.mcap", session=session()) as w:
        w.write_plan(u_result(), path="/p/u.stl", name="u", content_hash=HASH_A, revision=1,
                     saved_at_ns=T0_NS)  # saved long before it was archived
        w.write_error(path="/p/u.stl", stage="read", message="/p/u.stl: locked by CAD")
    archive = read_archive(w.paths)
    plan_item, error_item = iter_replay(archive)
    assert isinstance(plan_item, ReplayPlan) and isinstance(error_item, ReplayError)
    (archived_error,) = archive.errors
    assert error_item.saved_at_ns == archived_error.log_time_ns > T0_NS
    assert (error_item.name, error_item.revision) == ("u", None)  # name from the file stem


def test_part_filter_and_names(tmp_path: Path) -> None:
    with ArchiveWriter(tmp_path / "m.mcap", session=session()) as w:
        for k, name in enumerate(["u", "v", "u", "v"], start=1):
            w.write_plan(u_result(), path=f"/p/{name}.stl", name=name, content_hash=HASH_A,
                         revision=k, saved_at_ns=T0_NS + k)
    archive = read_archive(w.paths)
    only_v = list(iter_replay(archive, part="v"))
    assert [(i.name, i.revision) for i in only_v] == [("v", 2), ("v", 4)]
    assert isinstance(only_v[1], ReplayPlan) and only_v[1].previous == u_result()
    assert isinstance(only_v[0], ReplayPlan) and only_v[0].previous is None
    assert part_name(None, "/designs/export/Halter ü.step") == "Halter ü"
    assert part_name("bracket", "/designs/export/x.stl") == "bracket"
