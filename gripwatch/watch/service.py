"""The watcher service: observer, decisions, worker pool and outputs on one thread.

One control thread owns all state. The observer thread only queues notices and wakes
it; the control thread then applies them to the :class:`Decider`, looks at (``stat``)
the files that are due, reads a ready file when a worker is free (once: the sha256 and
the planner get the same bytes), submits it, and hands every plan, error and event to
the outputs in order. It waits on one ``multiprocessing.connection.wait`` call for the
wake-up pipe, the workers' replies and their deaths, so it sleeps when nothing happens.

Revisions are counted per part name within the session (``gripwatch.watch.reporter``):
revision n is the n-th saved content of that part that was planned or failed.
``saved_at_ns`` is the file's mtime.
"""

from __future__ import annotations

import contextlib
import hashlib
import multiprocessing.connection
import os
import queue
import stat
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from gripwatch.config import Config
from gripwatch.parts.files import too_big
from gripwatch.watch.decisions import (
    Change,
    Decider,
    FileSig,
    Gone,
    ReadFailed,
    Ready,
    Retry,
    Submit,
    Timing,
    TooLarge,
    Unchanged,
)
from gripwatch.watch.links import LinkIndex
from gripwatch.watch.observer import Notice, NoticeHandler, RootGuard, make_observer
from gripwatch.watch.paths import PathRules, part_name
from gripwatch.watch.payload import split_result
from gripwatch.watch.reads import Unstable, file_sig, read_stable
from gripwatch.watch.records import EventRecord, NoteRecord, Output
from gripwatch.watch.reporter import Reporter
from gripwatch.watch.unseen import Unseen
from gripwatch.watch.workers import Done, Failed, PlanFn, WorkerPool

__all__ = ["WatchService", "default_plan_fn", "import_mesh_code"]

_TICK_S = 0.5  # the longest sleep: outputs get a tick at least this often
WORKERS_READY_S = 60.0  # the longest wait for the planning processes before "watching"


def default_plan_fn() -> PlanFn:
    """The real planner: ``gripwatch.pipeline.plan_bytes``."""
    from gripwatch.pipeline import plan_bytes

    return plan_bytes


def import_mesh_code() -> None:
    """Import what planning a mesh needs (run in each worker before its first part)."""
    import gripwatch.parts  # noqa: F401


def _not_planned(name: str, resumable: bool) -> str:
    then = "; it is planned at the next start" if resumable else ""
    return f"{name}: not planned, the watcher stopped first{then}"


@dataclass(frozen=True, slots=True)
class _Job:
    key: str
    name: str
    path: Path
    sha256: str
    sig: FileSig
    submitted: float


class WatchService:
    """Watch ``root`` and plan every part saved into it, once per saved content.

    Parameters
    ----------
    root : the export folder (must exist).
    config : all settings; ``[watch]`` and ``[part].max_file_mb`` are used here.
    outputs : receive every record, in this order (archive first, then the viewer...).
    plan_fn : the planning function run in the workers; default the real pipeline (its
        workers import the mesh code before they take their first part).
    polling : use the polling observer; None means ``config.watch.polling``.
    out : where the single ``watching DIR`` line goes.
    resumable : whether a next start will find the folder; the demo's goes with it, and
        a part left unplanned at the stop is not said to be planned at the next start.
    """

    def __init__(
        self,
        root: str | Path,
        config: Config,
        *,
        outputs: Sequence[Output],
        plan_fn: PlanFn | None = None,
        polling: bool | None = None,
        out: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
        resumable: bool = True,
    ) -> None:
        self._root_given = Path(root)
        if not self._root_given.is_dir():
            from gripwatch.errors import PartError

            problem = "is not a folder" if self._root_given.exists() else "no such folder"
            raise PartError(root, problem, stage="read")
        self.config = config
        self.rules = PathRules.from_settings(root, config.watch)
        self.polling = config.watch.polling if polling is None else polling
        self.decider = Decider(
            Timing.from_settings(config.watch, config.part, polling=self.polling)
        )
        self.reporter = Reporter(outputs)
        self.counts = self.reporter.counts
        self._plan_fn = plan_fn
        self._out = out if out is not None else sys.stdout
        self._clock = clock
        self._resumable = resumable  # False: the folder goes with the session (the demo)
        self._inbox: queue.SimpleQueue[Notice] = queue.SimpleQueue()
        self._wake_r = self._wake_w = -1  # the wake-up pipe, open while run() runs
        self._stop = False
        self._cancel = False
        self._jobs: dict[int, _Job] = {}
        self._deleted_after: dict[str, EventRecord] = {}  # deleted while being planned
        self._next_job = 1
        self._noted_skips: set[str] = set()  # keys not watched after all, said once
        self._unseen = Unseen()  # files and folders that could not be looked at
        self._links = LinkIndex(self.rules)
        self._guard: RootGuard | None = None  # while run() runs
        self.ready = threading.Event()  # set once the observer runs

    # -- control from other threads and signal handlers --------------------------------

    def request_stop(self, *, cancel: bool = False) -> None:
        """Ask the service to stop (safe from a signal handler or another thread).

        A second request, or ``cancel``, cancels plans in flight instead of letting
        them finish.
        """
        if self._stop:
            cancel = True
        self._stop = True
        self._cancel = self._cancel or cancel
        self._wake()

    def _wake(self) -> None:
        fd = self._wake_w
        if fd < 0:
            return  # the service has stopped: nothing left to wake
        with contextlib.suppress(BlockingIOError):  # full: a wake-up is already pending
            os.write(fd, b"x")

    def _emit(self, notice: Notice) -> None:
        self._inbox.put(notice)
        self._wake()

    # -- main loop ---------------------------------------------------------------------

    def run(self) -> int:
        """Watch until :meth:`request_stop`; returns 0. Closes the outputs at the end."""
        default = self._plan_fn is None
        plan_fn = default_plan_fn() if self._plan_fn is None else self._plan_fn
        watch = self.config.watch
        pool = WorkerPool(
            plan_fn,
            self.config,
            workers=watch.workers,
            timeout_s=watch.part_timeout_s,
            warm_up=import_mesh_code if default else None,
            wire=split_result,
            clock=self._clock,
        )
        observer = make_observer(polling=self.polling, poll_interval_s=watch.poll_interval_s)
        wake_r, wake_w = os.pipe()
        os.set_blocking(wake_r, False)
        os.set_blocking(wake_w, False)
        self._wake_r, self._wake_w = wake_r, wake_w
        try:
            pool.start()
            self._guard = RootGuard(
                observer, NoticeHandler(self.rules, self._emit), str(self.rules.root)
            )
            observer.start()
            self._await_workers(pool)
            print(f"watching {self.rules.root}", file=self._out, flush=True)
            self.ready.set()
            if watch.scan_at_start:
                self._scan("", self._clock())
            while not self._stop:
                self._step(pool)
        finally:
            if observer.is_alive():
                observer.stop()
                observer.join()
            try:
                outcomes = pool.close(grace_s=watch.shutdown_grace_s, cancel=lambda: self._cancel)
                self._outcomes(outcomes)
                for key in self.decider.pending():  # never handed to a worker
                    if self._stat(key) is not None:  # not for a file deleted meanwhile
                        note = _not_planned(part_name(key), self._resumable)
                        self._send("note", NoteRecord(key, note))
            finally:
                self.reporter.close()
                self._wake_r = self._wake_w = -1  # before closing: the numbers get reused
                os.close(wake_r)
                os.close(wake_w)
        return 0

    def _step(self, pool: WorkerPool) -> None:
        now = self._clock()
        deadlines = [t for t in (self.decider.next_due(), pool.next_deadline()) if t is not None]
        timeout = min([_TICK_S] + [max(0.0, t - now) for t in deadlines])
        multiprocessing.connection.wait([self._wake_r, *pool.wait_handles()], timeout)
        self._drain_wake()
        if self._stop:
            return
        now = self._clock()
        self._take_notices(now)
        self._outcomes(pool.collect())
        self._looks(now)
        if self._guard is not None:
            self._root_changed(self._guard.check(now), now)
        self._dispatch(pool, self._clock())
        self.reporter.tick(now)

    def _drain_wake(self) -> None:
        try:
            while os.read(self._wake_r, 4096):
                pass
        except BlockingIOError:
            pass  # drained

    def _root_changed(self, change: str | None, now: float) -> None:
        """Say that the watched folder went ("gone"), came back or was replaced."""
        if change is None:
            return
        root = self.rules.root
        text = {
            "gone": f"the watched folder {root} is gone; waiting for it to be back",
            "back": f"the watched folder {root} is back",
            "replaced": f"the watched folder {root} was replaced by a new one; watching it",
        }[change]
        self._send("note", NoteRecord("", text))
        if change == "gone":  # the polling observer says nothing of its files until later
            for key in self.decider.tracked():
                self.decider.notice(key, Change.VANISHED, now)
        else:
            self._scan("", now, vanish_missing=True)

    # -- notices -----------------------------------------------------------------------

    def _take_notices(self, now: float) -> None:
        while True:
            try:
                n = self._inbox.get_nowait()
            except queue.Empty:
                return
            if n.what == "file" and n.change is not None:
                for key in [n.key, *self._links.to(n.key)]:
                    self.decider.notice(key, n.change, now)
                    self._status(key, "waiting")
            elif n.what == "moved":
                for key in self._links.to(n.key):  # they now lead nowhere ...
                    self.decider.notice(key, Change.VANISHED, now)
                for key in self._links.to(n.dest):  # ... and these to new content
                    self.decider.notice(key, Change.ARRIVED, now)
                known = self.decider.moved(n.key, n.dest, now)
                if known is not None:
                    self.counts["moved"] += 1
                    self._send(
                        "event",
                        EventRecord(
                            n.key,
                            part_name(n.key),
                            self.rules.path_of(n.key),
                            "moved",
                            known.sha256,
                            known.sig.size,
                            self.rules.path_of(n.dest),
                            part_name(n.dest),
                        ),
                    )
            elif n.what == "dir_new":
                self._scan(n.key, now)
            elif n.what == "dir_gone":
                prefix = n.key + "/"
                for key in self.decider.tracked():
                    if key.startswith(prefix):
                        self.decider.notice(key, Change.VANISHED, now)
            elif n.what == "root_gone":
                if self._guard is not None and self._guard.lost():
                    self._root_changed("gone", now)
            elif n.what == "lost":
                self._send("note", NoteRecord("", "file events were lost; rescanning"))
                self._scan("", now, vanish_missing=True)

    def _scan(self, under: str, now: float, *, vanish_missing: bool = False) -> None:
        refused: list[tuple[str, str]] = []
        found = set(self.rules.walk(under, unreadable=lambda *r: refused.append(r)))
        for dkey, text in self._unseen.folders_refused(under, refused):
            self._send("note", NoteRecord(dkey, text))
        for key in sorted(found):
            self.decider.notice(key, Change.SEEN, now)
        if vanish_missing:
            for key in self.decider.tracked():
                if key not in found:
                    self.decider.notice(key, Change.VANISHED, now)

    # -- looks -------------------------------------------------------------------------

    def _looks(self, now: float) -> None:
        for key in self.decider.due(now):
            skip = self.rules.why_not_watched(key)
            if skip is not None:
                self.decider.forget(key)
                if key not in self._noted_skips:  # once: a link is looked at on every event
                    self._noted_skips.add(key)
                    self._send("note", NoteRecord(*skip))
                continue
            self._links.look(key)
            verdict = self.decider.observed(key, self._stat(key), now)
            if isinstance(verdict, Gone):
                self._links.forget(key)
                self.counts["deleted"] += 1
                known = verdict.known
                deleted = EventRecord(
                    key,
                    part_name(key),
                    self.rules.path_of(key),
                    "deleted",
                    known.sha256 if known else "",
                    known.sig.size if known else 0,
                )
                if any(job.key == key for job in self._jobs.values()):
                    self._deleted_after[key] = deleted  # said after its plan in flight
                else:
                    self._send("event", deleted)
            elif isinstance(verdict, TooLarge):
                limit_mb = verdict.max_bytes / 1_000_000
                # the change is seen, though its content is never read: no hash, no size
                path = self.rules.path_of(key)
                self._send("event", EventRecord(key, part_name(key), path, verdict.kind, "", 0))
                self._error_now(key, verdict.sig, "read", too_big(verdict.sig.size, limit_mb))
            elif isinstance(verdict, Ready):
                self._status(key, "queued")

    def _stat(self, key: str) -> FileSig | None:
        try:
            st = os.stat(self.rules.path_of(key))
        except (FileNotFoundError, NotADirectoryError):
            return None
        except OSError as exc:  # a symlink loop, a folder without permission: say so once
            text = self._unseen.file_refused(key, str(exc.strerror))
            if text is not None:
                self._send("note", NoteRecord(key, text))
            return None
        self._unseen.file_seen(key)
        if not stat.S_ISREG(st.st_mode):
            return None
        return file_sig(st)

    # -- reads and jobs ----------------------------------------------------------------

    def _dispatch(self, pool: WorkerPool, now: float) -> None:
        while pool.idle() > 0:
            ready = self.decider.take_ready()
            if ready is None:
                return
            key = ready.key
            try:
                sig, data = read_stable(self.rules.path_of(key))
            except Unstable:
                self._read_failed(
                    key,
                    self.decider.read_failed(key, "the file kept changing while it was read", now),
                )
                continue
            except OSError as exc:
                self._read_failed(
                    key,
                    self.decider.read_failed(key, f"cannot read it: {exc.strerror or exc}", now),
                )
                continue
            sha = hashlib.sha256(data).hexdigest()
            verdict = self.decider.read_ok(key, sig, sha, now)
            name, path = part_name(key), self.rules.path_of(key)
            if isinstance(verdict, Unchanged):
                self.counts["unchanged"] += 1
                self._send("event", EventRecord(key, name, path, "unchanged", sha, sig.size))
            elif isinstance(verdict, Submit):
                self._send("event", EventRecord(key, name, path, verdict.kind, sha, sig.size))
                job_id = self._next_job
                self._next_job += 1
                self._jobs[job_id] = _Job(key, name, path, sha, sig, now)
                pool.submit(job_id, path, data, name)
                self._status(key, "planning")

    def _read_failed(self, key: str, verdict: Retry | ReadFailed) -> None:
        if isinstance(verdict, ReadFailed):
            sig = self._stat(key) or FileSig(0, 0, 0)
            self._error_now(key, sig, "read", f"{verdict.problem} (tried {verdict.attempts} times)")

    def _outcomes(self, outcomes: list[Done | Failed]) -> None:
        for o in outcomes:
            job = self._jobs.pop(o.job_id)
            self.decider.finished(job.key)
            if isinstance(o, Done):
                self.reporter.plan(
                    key=job.key, name=job.name, path=job.path, sha256=job.sha256,
                    size=job.sig.size, saved_at_ns=job.sig.mtime_ns, done=o,
                )
            elif o.stage == "cancelled":
                self._send("note", NoteRecord(job.key, _not_planned(job.name, self._resumable)))
            else:
                self.reporter.error(
                    key=job.key, name=job.name, path=job.path, saved_at_ns=job.sig.mtime_ns,
                    stage=o.stage, message=o.message, sha256=job.sha256, detail=o.detail,
                )
            deleted = self._deleted_after.pop(job.key, None)
            if deleted is not None:
                self._send("event", deleted)

    def _await_workers(self, pool: WorkerPool) -> None:
        """Wait (up to WORKERS_READY_S) until the planning processes have loaded: saves
        queued before then were superseded by the next save of the same part, so a save
        made right after "watching" could go unplanned. Changes seen meanwhile wait."""
        end = time.monotonic() + WORKERS_READY_S
        while not self._stop and not pool.all_ready() and time.monotonic() < end:
            pool.wait(0.1)
            pool.collect()  # no job yet: only readiness, and a start that fails raises

    def _error_now(self, key: str, sig: FileSig, stage: str, message: str) -> None:
        self.reporter.error(
            key=key, name=part_name(key), path=self.rules.path_of(key),
            saved_at_ns=sig.mtime_ns, stage=stage, message=message,
        )

    # -- outputs -----------------------------------------------------------------------

    def _send(self, method: str, rec: Any) -> None:
        self.reporter.send(method, rec)

    def _status(self, key: str, status: str) -> None:
        self.reporter.status(key, part_name(key), status)
