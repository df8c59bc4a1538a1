"""A bounded pool of planning processes with a per-part timeout.

Each worker is a process of its own with a pipe to the watcher, so one part that takes
too long (or crashes its process) is dealt with alone: a worker past
``[watch].part_timeout_s`` is killed and replaced, a worker that died is replaced, and
the other workers go on. Workers are started with ``spawn`` (the watcher has threads;
forking it would copy their locks) and ignore SIGINT and SIGTERM, so a stop signal sent
to the whole process group (Ctrl-C in a terminal, ``systemctl stop``, ``docker stop``)
reaches the watcher only, which then finishes or cancels their work itself. A worker
ignores them from its first instruction on (when the pool runs on the main thread), so a
signal during its start, while it imports the planner, cannot end it either.

The pool never blocks the watcher: :meth:`WorkerPool.collect` gathers what is finished
and :meth:`WorkerPool.wait_handles` gives the objects to wait on.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import signal
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from math import inf
from pathlib import Path
from typing import Any

from gripwatch.config import Config
from gripwatch.errors import GripwatchError

__all__ = ["PlanFn", "WireFn", "Done", "Failed", "WorkerPool", "WorkerStartError"]

_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}

# plan_fn(path, data, config) -> an object with .result (dict) and .mesh
PlanFn = Callable[[Path, bytes, Config], Any]
# wire_fn(result) -> (the result the watcher gets, its archive bytes or None)
WireFn = Callable[[dict[str, Any]], tuple[dict[str, Any], bytes | None]]


class WorkerStartError(GripwatchError):
    """Planning processes die before they are ready (the planner cannot be imported)."""

    def __init__(self, attempts: int, exitcode: int | None) -> None:
        self.attempts = attempts
        self.exitcode = exitcode
        super().__init__(
            f"planning processes died {attempts} times while starting (last exit code "
            f"{exitcode}); see the messages above"
        )


@dataclass(frozen=True, slots=True)
class Done:
    """A job planned: its result JSON and mesh, and the seconds it took in the worker.

    ``result_json`` is the result encoded for the archive when the pool has a ``wire``
    function (then ``result`` may be a light copy: ``gripwatch.watch.payload``).
    """

    job_id: int
    result: dict[str, Any]
    mesh: Any
    seconds: float
    result_json: bytes | None = None


@dataclass(frozen=True, slots=True)
class Failed:
    """A job that did not plan: the stage ("read", "load", ..., "timeout") and why.

    ``detail`` holds a traceback when the failure was not a GripwatchError (a bug).
    """

    job_id: int
    stage: str
    message: str
    seconds: float
    detail: str = ""


def _worker_main(
    conn: Any,
    plan_fn: PlanFn,
    config: Config,
    warm_up: Callable[[], None] | None,
    wire: WireFn | None,
) -> None:
    """A worker's loop: plan each (job_id, path, data, name) and send back a plain tuple.

    ``name`` (the part's name, or None) goes into the result's ``part.name``, before
    ``wire`` encodes it.

    Exceptions are sent as (stage, message) strings: GripwatchError subclasses carry
    constructor arguments that do not survive pickling.
    """
    for sig in _STOP_SIGNALS:  # already ignored since the exec, when _spawn could
        signal.signal(sig, signal.SIG_IGN)
    if warm_up is not None:
        warm_up()  # before "ready": a part's timeout must not pay for imports
    try:
        conn.send(("ready",))
    except (BrokenPipeError, OSError):
        return  # the watcher is gone (killed while this worker started)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        job_id, path, data, name = msg
        t0 = time.perf_counter()
        try:
            out = plan_fn(Path(path), data, config)
            result, result_json = out.result, None
            if name is not None and isinstance(result.get("part"), dict):
                result["part"]["name"] = name
            if wire is not None:
                result, result_json = wire(result)
            reply: tuple[Any, ...] = ("ok", job_id, result, out.mesh, result_json)
        except GripwatchError as exc:
            stage = str(getattr(exc, "stage", "plan"))
            problem = str(getattr(exc, "problem", exc))
            reply = ("error", job_id, stage, problem, "")
        except Exception as exc:  # a bug in planning must become an error record, not a dead pool
            message = f"internal error: {type(exc).__name__}: {exc}"
            reply = ("error", job_id, "plan", message, traceback.format_exc())
        try:
            conn.send((*reply, time.perf_counter() - t0))
        except (BrokenPipeError, OSError):
            return  # the watcher is gone


@contextmanager
def _children_ignore_stop_signals() -> Iterator[None]:
    """A process started inside ignores SIGINT and SIGTERM from its first instruction.

    An ignored signal stays ignored across fork and exec (a blocked one does not:
    multiprocessing's spawn clears the mask), and Python leaves an ignored SIGINT alone
    at start. Meanwhile the watcher's thread blocks both, so one that arrives waits and
    reaches the watcher's own handler once it is back. Only the main thread can change
    handlers; elsewhere (a service run on a thread) the worker ignores them a little
    later, once its bootstrap has imported this module.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
    handlers = {sig: signal.signal(sig, signal.SIG_IGN) for sig in _STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


@dataclass(slots=True)
class _Worker:
    process: Any
    conn: Any
    ready: bool = False
    job_id: int | None = None
    deadline: float = 0.0
    started: float = 0.0
    pending: tuple[int, str, bytes, str | None] | None = None  # waits for this worker's start


class WorkerPool:
    """``workers`` planning processes; :meth:`submit` to an idle one, :meth:`collect`.

    Parameters
    ----------
    plan_fn : a picklable module-level function ``(path, data, config) -> output``.
    config : passed to every call.
    workers : number of processes, >= 1.
    timeout_s : a job running longer is killed (and its worker replaced).
    warm_up : a picklable function each worker runs once before taking jobs (imports).
    wire : a picklable function each worker applies to a result before sending it back
        (``gripwatch.watch.payload.split_result``: archive bytes made in the worker).
    clock : monotonic seconds.
    """

    def __init__(
        self,
        plan_fn: PlanFn,
        config: Config,
        *,
        workers: int,
        timeout_s: float,
        warm_up: Callable[[], None] | None = None,
        wire: WireFn | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if workers < 1:
            raise ValueError(f"workers must be at least 1, got {workers}")
        self._plan_fn = plan_fn
        self._config = config
        self._size = workers
        self._timeout_s = timeout_s
        self._warm_up = warm_up
        self._wire = wire
        self._clock = clock
        self._ctx = multiprocessing.get_context("spawn")
        self._workers: list[_Worker] = []
        self.replaced = 0  # workers killed or dead and started anew
        self._start_failures = 0  # consecutive deaths before "ready"

    # -- life cycle -------------------------------------------------------------------

    def start(self) -> None:
        """Start the processes (they become idle once they have imported the planner)."""
        while len(self._workers) < self._size:
            self._workers.append(self._spawn())

    def _spawn(self) -> _Worker:
        parent, child = self._ctx.Pipe(duplex=True)
        proc = self._ctx.Process(
            target=_worker_main,
            args=(child, self._plan_fn, self._config, self._warm_up, self._wire),
            name="gripwatch-worker",
            daemon=True,
        )
        with _children_ignore_stop_signals():
            proc.start()
        child.close()
        return _Worker(proc, parent)

    def close(
        self, *, grace_s: float, cancel: Callable[[], bool] = lambda: False
    ) -> list[Done | Failed]:
        """Let jobs in flight finish for up to ``grace_s`` (or until ``cancel()`` says
        so), cancel the rest, stop all.

        Returns what finished (and a "cancelled" failure for each job cut off).
        """
        out: list[Done | Failed] = []
        end = self._clock() + grace_s
        while self.busy() and self._clock() < end and not cancel():
            self.wait(min(0.1, max(0.0, end - self._clock())))
            out.extend(self.collect())
        for w in self._workers:
            if w.job_id is not None:
                out.append(
                    Failed(
                        w.job_id,
                        "cancelled",
                        "the watcher stopped before it finished",
                        self._clock() - w.started,
                    )
                )
                w.process.kill()
            else:
                try:
                    w.conn.send(None)
                except (BrokenPipeError, OSError):
                    w.process.kill()
        for w in self._workers:
            w.process.join(5.0)
            if w.process.is_alive():
                w.process.kill()
                w.process.join()
            w.conn.close()
        self._workers = []
        return out

    # -- jobs -------------------------------------------------------------------------

    def all_ready(self) -> bool:
        """Every process has started and imported the planner."""
        return len(self._workers) == self._size and all(w.ready for w in self._workers)

    def idle(self) -> int:
        """Workers ready for a job."""
        return sum(1 for w in self._workers if w.ready and w.job_id is None)

    def busy(self) -> int:
        """Jobs in flight."""
        return sum(1 for w in self._workers if w.job_id is not None)

    def submit(self, job_id: int, path: Path, data: bytes, name: str | None = None) -> None:
        """Give a job to an idle worker (call only when :meth:`idle` > 0); ``name`` goes
        into the result's ``part.name``."""
        for i, w in enumerate(self._workers):
            if w.ready and w.job_id is None:
                job = (job_id, str(path), data, name)
                if not self._send(w, job):
                    # it died while idle (killed, out of memory): the job waits for its
                    # replacement's start, then has its full time
                    self._stop(w)
                    w = self._workers[i] = self._spawn()
                    self.replaced += 1
                    w.job_id, w.started, w.deadline, w.pending = job_id, self._clock(), inf, job
                return
        raise RuntimeError("submit() called with no idle worker")

    def _send(self, w: _Worker, job: tuple[int, str, bytes, str | None]) -> bool:
        """Hand ``job`` to ``w``; False when its process is gone."""
        try:
            w.conn.send(job)
        except (BrokenPipeError, OSError):
            return False
        w.job_id, w.started, w.pending = job[0], self._clock(), None
        w.deadline = w.started + self._timeout_s
        return True

    def next_deadline(self) -> float | None:
        """The earliest time a job in flight times out."""
        times = [w.deadline for w in self._workers if w.job_id is not None]
        return min(times) if times else None

    def wait_handles(self) -> list[Any]:
        """Objects for ``multiprocessing.connection.wait``: replies and process deaths."""
        return [h for w in self._workers for h in (w.conn, w.process.sentinel)]

    def wait(self, timeout_s: float) -> None:
        """Block until a worker has something to say or ``timeout_s`` passes."""
        handles = self.wait_handles()
        if handles:
            multiprocessing.connection.wait(handles, timeout_s)
        else:
            time.sleep(timeout_s)

    def collect(self) -> list[Done | Failed]:
        """Replies that arrived, jobs that timed out, workers that died; never blocks."""
        out: list[Done | Failed] = []
        now = self._clock()
        for i, w in enumerate(self._workers):
            outcome, alive = self._poll(w, now)
            if outcome is not None:
                out.append(outcome)
            if not alive:
                self._workers[i] = self._spawn()
                self.replaced += 1
        return out

    def _poll(self, w: _Worker, now: float) -> tuple[Done | Failed | None, bool]:
        try:
            if w.conn.poll():
                msg = w.conn.recv()
                if msg[0] == "ready":
                    w.ready = True
                    self._start_failures = 0
                    if w.pending is not None and not self._send(w, w.pending):
                        raise EOFError  # died right after its start: handled below
                    return None, True
                w.job_id = None
                if msg[0] == "ok":
                    return Done(msg[1], msg[2], msg[3], msg[5], msg[4]), True
                return Failed(msg[1], msg[2], msg[3], msg[5], msg[4]), True
        except (EOFError, OSError):
            pass  # the process died; handled below
        else:
            if w.process.is_alive():
                if w.job_id is not None and now >= w.deadline:
                    job = w.job_id
                    self._stop(w)
                    return Failed(
                        job,
                        "timeout",
                        f"planning took longer than "
                        f"{self._timeout_s:g} s (watch.part_timeout_s); cancelled",
                        now - w.started,
                    ), False
                return None, True
        w.process.join(1.0)  # its pipe closes a moment before it has an exit code
        code = w.process.exitcode
        dead_job = w.job_id
        self._stop(w)
        if not w.ready:
            self._start_failures += 1
            if self._start_failures >= 3:
                raise WorkerStartError(self._start_failures, w.process.exitcode)
        if dead_job is None:
            return None, False
        return Failed(
            dead_job, "plan", f"the planning process died (exit code {code})", now - w.started
        ), False

    @staticmethod
    def _stop(w: _Worker) -> None:
        w.process.kill()
        w.process.join(5.0)
        w.conn.close()
