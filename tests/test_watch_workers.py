"""The planning pool with real worker processes: stop signals meant for the watcher, and
workers that die while idle."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gripwatch.config import load_config
from gripwatch.watch.workers import Done, Failed, WorkerPool


@dataclass(frozen=True)
class _Out:
    result: dict[str, Any]
    mesh: Any = None


def plan_after_stop_signals(path: Path, data: bytes, config: Any) -> _Out:
    """Stands in for a plan in flight when ``kill -TERM -PGID`` (systemd, docker) or a
    terminal's Ctrl-C reaches the whole process group, the worker included."""
    os.kill(os.getpid(), signal.SIGTERM)
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(0.3)  # the signals are delivered by now
    return _Out({"pid": os.getpid(), "data": data.decode()})


def plan_then_die_idle(path: Path, data: bytes, config: Any) -> _Out:
    """Answers, then the process dies a moment later, idle (as if killed or out of memory)."""
    threading.Timer(0.2, os._exit, (9,)).start()
    return _Out({"pid": os.getpid(), "data": data.decode()})


@contextmanager
def _one_worker(plan_fn: Any, *, timeout_s: float = 60.0) -> Iterator[WorkerPool]:
    """A pool of one worker, started, closed at once when the block ends."""
    pool = WorkerPool(plan_fn, load_config(), workers=1, timeout_s=timeout_s)
    pool.start()
    try:
        yield pool
    finally:
        pool.close(grace_s=0.0)


@contextmanager
def _first_done(plan_fn: Any) -> Iterator[tuple[WorkerPool, Done]]:
    """One worker, started, and the outcome of its first job (data b"first")."""
    with _one_worker(plan_fn) as pool:
        _until_idle(pool)
        pool.submit(1, Path("a.geojson"), b"first")
        done = _outcome(pool)
        # the old pool ignored SIGINT only: "the planning process died (exit code -15)"
        assert isinstance(done, Done), done
        assert (done.job_id, done.result["data"]) == (1, "first")
        yield pool, done


def _until_idle(pool: WorkerPool, timeout_s: float = 60.0) -> None:
    end = time.monotonic() + timeout_s
    while pool.idle() == 0:
        assert time.monotonic() < end, "no worker became ready"
        pool.wait(0.1)
        assert pool.collect() == []


def _outcome(pool: WorkerPool, timeout_s: float = 60.0) -> Done | Failed:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        pool.wait(0.1)
        got = pool.collect()
        if got:
            (outcome,) = got
            return outcome
    raise AssertionError("no outcome")


def test_stop_signals_to_a_worker_do_not_end_its_plan() -> None:
    with _first_done(plan_after_stop_signals) as (pool, done):
        assert pool.replaced == 0
        pool.submit(2, Path("b.geojson"), b"second")  # the same process, still alive
        again = _outcome(pool)
        assert isinstance(again, Done) and again.result["pid"] == done.result["pid"]


def test_a_job_for_a_worker_that_died_idle_is_planned_by_its_replacement() -> None:
    with _first_done(plan_then_die_idle) as (pool, first):
        time.sleep(1.0)  # it dies; nothing has looked at the pool since
        # the old pool's submit raised BrokenPipeError here, and the watcher ended (exit 0)
        pool.submit(2, Path("b.geojson"), b"second")
        second = _outcome(pool)
        assert isinstance(second, Done), second
        assert (second.job_id, second.result["data"]) == (2, "second")
        assert second.result["pid"] != first.result["pid"]
        assert pool.replaced == 1


def test_a_broken_pipe_that_is_not_stdout_is_a_bug_with_its_traceback() -> None:
    # A command meets a broken pipe of its own (here a stand-in for the pipe to a dead
    # worker) while its standard output is fine: it used to exit 0 without a word.
    code = (
        "import os, sys\n"
        "import gripwatch.commands.history as history\n"
        "from gripwatch.cli import main\n"
        "def run(args):\n"
        "    r, w = os.pipe(); os.close(r); os.write(w, b'x')\n"
        "history.run = run\n"
        "sys.exit(main(['history', 'x.mcap']))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 1
    assert "Traceback" in done.stderr and "BrokenPipeError" in done.stderr


def _children() -> set[int]:
    pids: set[int] = set()
    for task in Path("/proc/self/task").iterdir():
        pids |= {int(p) for p in (task / "children").read_text().split()}
    return pids


def test_a_worker_signalled_while_it_starts_still_starts() -> None:
    # Ctrl-C reaches the whole process group: a worker still importing the planner used
    # to die of it, with a KeyboardInterrupt traceback on the terminal.
    before = _children()
    with _one_worker(plan_then_die_idle) as pool:
        (pid,) = _children() - before
        for sig in (signal.SIGINT, signal.SIGTERM):
            os.kill(pid, sig)  # at once: long before its imports are done
        _until_idle(pool)
        assert pool.replaced == 0
        status = Path(f"/proc/{pid}/status").read_text()
        ignored = int(next(ln for ln in status.splitlines() if ln.startswith("SigIgn:"))
                      .split()[1], 16)
        assert ignored & (1 << (signal.SIGINT - 1)) and ignored & (1 << (signal.SIGTERM - 1))


def plan_forever(path: Path, data: bytes, config: Any) -> _Out:
    """A pathological part: planning never ends."""
    time.sleep(600)
    return _Out({})


def test_a_timeout_reads_once_in_the_live_view() -> None:
    # the view read "planning took too long: planning took longer than 1 s (...)"
    from gripwatch.watch.live_view import error_text

    with _one_worker(plan_forever, timeout_s=1.0) as pool:
        _until_idle(pool)
        pool.submit(1, Path("stuck.geojson"), b"")
        failed = _outcome(pool)
    assert isinstance(failed, Failed) and failed.stage == "timeout"
    sentence = "planning took longer than 1 s (watch.part_timeout_s); cancelled"
    assert failed.message == sentence  # archived as is, stage timeout
    assert error_text(failed.stage, failed.message) == sentence
