"""The watcher's decision rules, driven by scripted events and a hand-advanced clock."""

from __future__ import annotations

from gripwatch.config import load_config
from gripwatch.watch.decisions import (
    Change,
    Decider,
    FileSig,
    Gone,
    Known,
    ReadFailed,
    Ready,
    Retry,
    Submit,
    Timing,
    TooLarge,
    Unchanged,
)

QUIET, STABLE, UNCLOSED = 0.2, 0.3, 3.0


def timing(*, closes: bool = True, max_bytes: int = 1_000_000) -> Timing:
    return Timing(
        quiet_s=QUIET, stable_s=STABLE, unclosed_stable_s=UNCLOSED, read_retries=2,
        max_bytes=max_bytes, closes_reported=closes,
    )


class Disk:
    """A scripted folder: signatures by key, and a clock the test moves."""

    def __init__(self, decider: Decider) -> None:
        self.d = decider
        self.sigs: dict[str, FileSig] = {}
        self.now = 0.0
        self.inode = 100

    def write(self, key: str, size: int, change: Change = Change.WRITTEN) -> None:
        old = self.sigs.get(key)
        self.inode += 1
        inode = old.inode if old and change is not Change.ARRIVED else self.inode
        self.sigs[key] = FileSig(size, int(self.now * 1e9), inode)
        self.d.notice(key, change, self.now)

    def run_until(self, t: float) -> list[object]:
        """Advance the clock to ``t``, doing every look when it is due."""
        verdicts: list[object] = []
        while True:
            nxt = self.d.next_due()
            if nxt is None or nxt > t:
                break
            self.now = max(self.now, nxt)
            for key in self.d.due(self.now):
                v = self.d.observed(key, self.sigs.get(key), self.now)
                if v is not None:
                    verdicts.append(v)
        self.now = t
        return verdicts

    def read_and_finish(self, sha256: str) -> Ready:
        """Take the queued read, give it content ``sha256`` and finish its plan."""
        r = self.d.take_ready()
        assert r is not None
        self.d.read_ok(r.key, r.sig, sha256, self.now)
        self.d.finished(r.key)
        return r


def a_stl_ready() -> tuple[Decider, Disk]:
    """``a.stl`` (10 bytes) arrived by rename; at 1 s its read is queued."""
    d = Decider(timing())
    disk = Disk(d)
    disk.write("a.stl", 10, Change.ARRIVED)
    disk.run_until(1.0)
    return d, disk


def test_a_burst_of_saves_gives_one_read_after_the_last_one_is_stable() -> None:
    disk = Disk(Decider(timing()))
    for i in range(20):  # 20 saves, 50 ms apart, each written and closed
        disk.now = i * 0.05
        disk.write("part.stl", 1000 + i)
        disk.d.notice("part.stl", Change.CLOSED, disk.now)
    last = disk.now
    assert disk.run_until(last + QUIET + STABLE - 1e-6) == []
    verdicts = disk.run_until(10.0)
    assert verdicts == [Ready("part.stl", disk.sigs["part.stl"])]
    assert disk.d.take_ready() == Ready("part.stl", disk.sigs["part.stl"])
    assert disk.d.next_due() is None


def test_ready_is_reached_exactly_quiet_plus_stable_after_the_close() -> None:
    disk = Disk(Decider(timing()))
    disk.write("a.stl", 10)
    disk.d.notice("a.stl", Change.CLOSED, 0.0)
    assert disk.run_until(QUIET + STABLE - 1e-6) == []
    assert disk.run_until(QUIET + STABLE) == [Ready("a.stl", disk.sigs["a.stl"])]


def test_a_writer_that_has_not_closed_waits_for_the_close() -> None:
    """Writes with pauses longer than stable_s: no read until the writer closes."""
    disk = Disk(Decider(timing()))
    for i in range(4):  # appends every 0.6 s, the file held open
        disk.now = i * 0.6
        disk.write("slow.stl", 100 * (i + 1))
        assert disk.run_until(disk.now + 0.59) == []
    disk.now = 2.0
    disk.d.notice("slow.stl", Change.CLOSED, disk.now)
    assert disk.run_until(2.0 + QUIET + STABLE) == [Ready("slow.stl", disk.sigs["slow.stl"])]


def test_without_a_close_a_file_is_read_after_the_unclosed_wait() -> None:
    disk = Disk(Decider(timing()))
    disk.write("held.stl", 10)
    assert disk.run_until(QUIET + UNCLOSED - 1e-6) == []
    assert disk.run_until(QUIET + UNCLOSED) == [Ready("held.stl", disk.sigs["held.stl"])]


def test_the_polling_observer_reports_no_closes_so_stability_alone_decides() -> None:
    disk = Disk(Decider(timing(closes=False)))
    disk.write("p.stl", 10)
    assert disk.run_until(QUIET + STABLE) == [Ready("p.stl", disk.sigs["p.stl"])]


def test_polling_timing_uses_the_longer_stability_wait() -> None:
    config = load_config()
    polled = Timing.from_settings(config.watch, config.part, polling=True)
    native = Timing.from_settings(config.watch, config.part, polling=False)
    assert polled.stable_s == config.watch.polling_stable_s > native.stable_s
    assert (polled.closes_reported, native.closes_reported) == (False, True)
    assert native.max_bytes == int(config.part.max_file_mb * 1_000_000)


def test_temp_then_rename_is_one_arrival_read_once() -> None:
    disk = Disk(Decider(timing()))
    disk.write("part.stl", 10)  # arrives by rename: content complete, no close follows
    disk.sigs["part.stl"] = FileSig(10, 0, 7)
    disk.d.notice("part.stl", Change.ARRIVED, 0.0)
    assert disk.run_until(QUIET + STABLE) == [Ready("part.stl", FileSig(10, 0, 7))]


def test_a_change_during_the_stability_wait_restarts_it() -> None:
    disk = Disk(Decider(timing()))
    disk.write("a.stl", 10, Change.ARRIVED)
    assert disk.run_until(QUIET + 0.1) == []  # first look done, candidate recorded
    disk.sigs["a.stl"] = FileSig(20, 1, 999)  # changed without an event (lost event)
    assert disk.run_until(QUIET + STABLE) == []  # second look sees a new signature
    assert disk.run_until(QUIET + 2 * STABLE) == [Ready("a.stl", FileSig(20, 1, 999))]


def test_newest_content_supersedes_a_queued_older_one() -> None:
    d = Decider(timing())
    disk = Disk(d)
    disk.write("a.stl", 10, Change.ARRIVED)
    disk.write("b.stl", 10, Change.ARRIVED)
    assert len(disk.run_until(1.0)) == 2
    assert d.queued() == 2
    disk.write("a.stl", 30, Change.ARRIVED)  # a new save of a, its old read still queued
    assert d.queued() == 1  # withdrawn at once
    assert d.take_ready() == Ready("b.stl", disk.sigs["b.stl"])
    assert disk.run_until(2.0) == [Ready("a.stl", disk.sigs["a.stl"])]
    assert d.take_ready() == Ready("a.stl", disk.sigs["a.stl"])


def test_a_file_with_work_in_flight_waits_for_it() -> None:
    d, disk = a_stl_ready()
    r = d.take_ready()
    assert isinstance(d.read_ok("a.stl", r.sig, "h1", disk.now), Submit)
    disk.write("a.stl", 20, Change.ARRIVED)
    disk.run_until(2.0)
    assert d.queued() == 1 and d.take_ready() is None  # held: a's plan is in flight
    d.finished("a.stl")
    assert d.take_ready() == Ready("a.stl", disk.sigs["a.stl"])


def test_unchanged_content_is_reported_and_not_planned() -> None:
    d, disk = a_stl_ready()
    r = d.take_ready()
    assert d.read_ok("a.stl", r.sig, "h1", disk.now) == Submit("a.stl", r.sig, "h1", "created")
    d.finished("a.stl")
    disk.write("a.stl", 10, Change.ARRIVED)  # saved again, same bytes
    disk.run_until(2.0)
    r2 = d.take_ready()
    assert d.read_ok("a.stl", r2.sig, "h1", disk.now) == Unchanged("a.stl", r2.sig, "h1")
    assert d.in_flight() == 0
    disk.write("a.stl", 11, Change.ARRIVED)
    disk.run_until(3.0)
    r3 = d.take_ready()
    assert d.read_ok("a.stl", r3.sig, "h2", disk.now).kind == "modified"


def test_a_scan_of_a_file_as_last_read_does_not_read_it_again() -> None:
    """Looks without a write event (a scan, an own read) never read the same file twice."""
    d, disk = a_stl_ready()
    disk.read_and_finish("h1")
    d.notice("a.stl", Change.SEEN, disk.now)
    assert disk.run_until(5.0) == []
    assert d.next_due() is None and d.queued() == 0


def test_a_changed_signature_during_the_read_looks_again_without_counting_a_failure() -> None:
    d, disk = a_stl_ready()
    d.take_ready()
    assert d.read_ok("a.stl", FileSig(11, 5, 5), "h", disk.now) == Retry("a.stl", 0)
    disk.sigs["a.stl"] = FileSig(11, 5, 5)
    assert disk.run_until(3.0) == [Ready("a.stl", FileSig(11, 5, 5))]


def test_failed_reads_are_retried_then_reported_once() -> None:
    d, disk = a_stl_ready()
    outcomes = []
    for _ in range(3):
        assert d.take_ready() is not None
        outcomes.append(d.read_failed("a.stl", "busy", disk.now))
        disk.run_until(disk.now + 1.0)
    assert outcomes == [Retry("a.stl", 1), Retry("a.stl", 2), ReadFailed("a.stl", "busy", 3)]
    assert disk.run_until(10.0) == [] and d.queued() == 0  # not retried forever
    disk.write("a.stl", 12, Change.ARRIVED)  # a new save is read again
    assert disk.run_until(11.0) == [Ready("a.stl", disk.sigs["a.stl"])]


def test_delete_is_reported_only_for_a_file_seen_and_a_quick_recreate_is_a_save() -> None:
    d, disk = a_stl_ready()
    r = disk.read_and_finish("h1")
    known = d._entries["a.stl"].known
    # delete then re-create within the quiet time (the polling observer's view of a save)
    del disk.sigs["a.stl"]
    d.notice("a.stl", Change.VANISHED, disk.now)
    disk.write("a.stl", 10, Change.WRITTEN)
    d.notice("a.stl", Change.CLOSED, disk.now)
    assert disk.run_until(2.0) == [Ready("a.stl", disk.sigs["a.stl"])]
    r2 = d.take_ready()
    assert d.read_ok("a.stl", r2.sig, "h1", disk.now) == Unchanged("a.stl", r2.sig, "h1")
    del disk.sigs["a.stl"]
    d.notice("a.stl", Change.VANISHED, disk.now)
    assert disk.run_until(3.0) == [Gone("a.stl", Known("h1", r2.sig))]
    assert known is not None and known.sig == r.sig
    # a temporary file created and removed before its first look leaves no record
    disk.write("b.stl", 5)
    del disk.sigs["b.stl"]
    d.notice("b.stl", Change.VANISHED, disk.now)
    assert disk.run_until(4.0) == []
    assert d.tracked() == []


def test_gone_carries_the_last_content_read() -> None:
    d, disk = a_stl_ready()
    r = disk.read_and_finish("h1")
    del disk.sigs["a.stl"]
    d.notice("a.stl", Change.VANISHED, disk.now)
    (gone,) = disk.run_until(2.0)
    assert isinstance(gone, Gone) and gone.known is not None
    assert (gone.key, gone.known.sha256, gone.known.sig) == ("a.stl", "h1", r.sig)


def test_a_rename_between_parts_moves_the_state_and_reads_the_new_name() -> None:
    d, disk = a_stl_ready()
    disk.read_and_finish("h1")
    disk.sigs["b.stl"] = disk.sigs.pop("a.stl")
    known = d.moved("a.stl", "b.stl", disk.now)
    assert known is not None and known.sha256 == "h1"
    assert disk.run_until(2.0) == [Ready("b.stl", disk.sigs["b.stl"])]
    assert d.tracked() == ["b.stl"]


def test_a_file_above_the_limit_is_refused_once_per_content() -> None:
    d = Decider(timing(max_bytes=100))
    disk = Disk(d)
    disk.write("big.stl", 500, Change.ARRIVED)
    assert disk.run_until(1.0) == [TooLarge("big.stl", disk.sigs["big.stl"], 100)]
    d.notice("big.stl", Change.SEEN, disk.now)
    assert disk.run_until(2.0) == []
    disk.write("big.stl", 50, Change.ARRIVED)  # trimmed below the limit
    assert disk.run_until(3.0) == [Ready("big.stl", disk.sigs["big.stl"])]


def test_ten_thousand_files_are_queued_in_order() -> None:
    d = Decider(timing())
    disk = Disk(d)
    for i in range(10_000):
        disk.write(f"p{i:05d}.stl", 10 + i, Change.ARRIVED)
    verdicts = disk.run_until(1.0)
    assert len(verdicts) == 10_000 and d.queued() == 10_000
    taken = [d.take_ready().key for _ in range(3)]
    assert taken == ["p00000.stl", "p00001.stl", "p00002.stl"]
