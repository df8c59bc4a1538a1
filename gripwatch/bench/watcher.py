"""Watcher benchmarks: save-to-archive latency, throughput, and memory under a backlog.

- latency: a 100k-face part is saved (temporary file renamed into place); the time from
  the rename to its plan being in the MCAP archive and the rerun recording, minus the
  configured wait (``debounce_s + stable_s``). Target: median <= 500 ms.
- throughput: small mesh parts saved at once, 2 workers: parts planned per second from
  the first save to the last plan; 1,000 parts with the archive alone, 200 with the
  archive and the recording (each new part adds a tab to the recording's layout, and
  the whole layout is sent again, so the cost per new part grows with their number).
- memory: 10,000 small parts saved at once into a folder watched by
  ``python -m gripwatch watch`` (1 worker, so nearly all of them wait in the queue);
  the watcher process's peak resident memory. Target: < 500 MB.
- memory growth: 40 small parts saved again and again, each save planned, archived and
  recorded; how much the watcher's resident memory grows per 1,000 saves after the first
  few hundred. A long-running watcher must stay flat: no target is set, but the rerun
  file's chunk index, which rerun keeps in memory, once made it 220 MB.
"""

from __future__ import annotations

import io
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from gripwatch.config import Config, load_config
from gripwatch.watch.records import Output, PlanRecord

__all__ = ["run", "grid_box_stl", "LATENCY_TARGET_MS", "MEMORY_TARGET_MB"]

LATENCY_TARGET_MS = 500.0
MEMORY_TARGET_MB = 500.0


def grid_box_stl(n: int, size_mm: tuple[float, float, float], *, stretch: float = 1.0) -> bytes:
    """A closed box whose faces are n x n grids: ``12 n^2`` triangles, as binary STL.

    Its slice through the com is a rectangle (collinear side segments merge), so the
    planner's share stays small and the benchmark measures the watcher and the mesh path.
    """
    import trimesh

    u = np.linspace(0.0, 1.0, n + 1)
    uu, vv = np.meshgrid(u, u, indexing="ij")
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    quads = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], -1).reshape(-1, 4)
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    verts: list[np.ndarray] = []
    faces: list[np.ndarray] = []
    for axis, (a1, a2) in enumerate(((1, 2), (2, 0), (0, 1))):
        for side in (0.0, 1.0):
            pts = np.zeros(((n + 1) ** 2, 3))
            pts[:, axis], pts[:, a1], pts[:, a2] = side, uu.ravel(), vv.ravel()
            f = tris if side == 1.0 else tris[:, ::-1]  # outward: a1 x a2 = +axis
            faces.append(f + sum(v.shape[0] for v in verts))
            verts.append(pts)
    scale = np.array(size_mm) * np.array([stretch, 1.0, 1.0])
    mesh = trimesh.Trimesh(np.vstack(verts) * scale, np.vstack(faces), process=True)
    return bytes(trimesh.exchange.stl.export_stl(mesh))


class _Clock(Output):
    """Times each plan after the archive and the recording outputs have taken it.

    ``keep`` False: count the plans without keeping their records (memory benchmarks).
    """

    def __init__(self, *, keep: bool = True) -> None:
        self.plans: list[tuple[float, PlanRecord | None]] = []
        self._keep = keep
        self._cv = threading.Condition()

    def plan(self, rec: PlanRecord) -> None:
        with self._cv:
            self.plans.append((time.perf_counter(), rec if self._keep else None))
            self._cv.notify_all()

    def reset(self) -> None:
        with self._cv:
            self.plans.clear()

    def wait(self, count: int, timeout_s: float) -> None:
        end = time.monotonic() + timeout_s
        with self._cv:
            while len(self.plans) < count:
                left = end - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"{len(self.plans)} of {count} plans in {timeout_s:g} s")
                self._cv.wait(left)


@contextmanager
def _outputs(folder: Path, config: Config, clock: _Clock, *, recording: bool) -> Iterator[Any]:
    """A service with the archive (and, if ``recording``, the .rrd) and ``clock`` last."""
    from gripwatch.archive import ArchiveWriter
    from gripwatch.watch.outputs import ArchiveOutput
    from gripwatch.watch.service import WatchService
    from gripwatch.watch.session import open_session

    rec = folder.parent / "rec"
    if recording:
        with open_session(
            folder,
            config,
            args=None,
            recordings=rec,
            command="bench",
            extra_outputs=[clock],
            live=False,
            out=io.StringIO(),
        ) as session:
            yield session.service
        return
    with ArchiveWriter(rec, session={"config": config.to_json(), "command": "bench"}) as w:
        yield WatchService(folder, config, outputs=[ArchiveOutput(w), clock], out=io.StringIO())


def _run_session(
    folder: Path, config: Config, clock: _Clock, play: Any, *, recording: bool = True
) -> None:
    with _outputs(folder, config, clock, recording=recording) as service:
        failure: list[BaseException] = []

        def serve() -> None:
            try:
                service.run()
            except BaseException as exc:  # re-raised below
                failure.append(exc)
                service.ready.set()

        thread = threading.Thread(target=serve, name="bench-watcher")
        thread.start()
        service.ready.wait()
        try:
            if not failure:
                _warm_up(folder, config, clock)
                play()
        finally:
            service.request_stop()
            thread.join()
        if failure:
            raise failure[0]


def _warm_up(folder: Path, config: Config, clock: _Clock) -> None:
    """Plan one part per worker first: each imports the mesh code on its first part."""
    workers = config.watch.workers
    for i in range(workers):
        (folder / "warm-up" / f"w{i}.stl").parent.mkdir(exist_ok=True)
        (folder / "warm-up" / f"w{i}.stl").write_bytes(_small_part(i))
    clock.wait(workers, 120.0)
    time.sleep(0.5)
    clock.reset()


def _latency(config: Config, quick: bool) -> dict[str, Any]:
    repeats = 3 if quick else 7
    latencies: list[float] = []
    worker_s: list[float] = []
    faces = 0
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "export"
        folder.mkdir()
        clock = _Clock()
        contents = [
            grid_box_stl(91, (80.0, 60.0, 20.0), stretch=1 + 0.01 * i) for i in range(repeats)
        ]
        faces = 12 * 91 * 91

        def play() -> None:
            for i, data in enumerate(contents):
                tmp_file = folder / "part.stl.tmp"
                tmp_file.write_bytes(data)
                tmp_file.replace(folder / "part.stl")
                done_at = time.perf_counter()
                clock.wait(i + 1, 120.0)
                t, rec = clock.plans[i]
                assert rec is not None
                latencies.append(t - done_at)
                worker_s.append(rec.seconds)
                time.sleep(0.5)

        _run_session(folder, config, clock, play)
    wait_s = config.watch.debounce_s + config.watch.stable_s
    value = statistics.median(latencies) * 1e3 - wait_s * 1e3
    return {
        "section": "watcher",
        "case": f"saved {faces:,}-face part -> plan in archive and .rrd, minus the "
        f"{wait_s * 1e3:.0f} ms stability wait (planning alone "
        f"{statistics.median(worker_s) * 1e3:.0f} ms)",
        "metric": "median_ms",
        "value": value,
        "target": LATENCY_TARGET_MS,
    }


def _small_part(i: int) -> bytes:
    import trimesh

    box = trimesh.creation.box(extents=(10.0 + (i % 50) * 0.1, 8.0, 4.0))
    return bytes(trimesh.exchange.stl.export_stl(box))


def _throughput(config: Config, quick: bool, *, recording: bool) -> dict[str, Any]:
    # With the recording every new part adds a tab to the viewer layout, which is sent
    # again in full, so that case is measured on fewer parts (see the module docstring).
    n = (100 if quick else 200) if recording else (200 if quick else 1000)
    config = replace(config, watch=replace(config.watch, workers=2))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "export"
        folder.mkdir()
        clock = _Clock()
        contents = [_small_part(i) for i in range(n)]
        started: list[float] = []

        def play() -> None:
            started.append(time.perf_counter())
            for i, data in enumerate(contents):
                (folder / f"p{i:04d}.stl").write_bytes(data)
            clock.wait(n, 600.0)

        _run_session(folder, config, clock, play, recording=recording)
    elapsed = clock.plans[-1][0] - started[0]
    sinks = "archive and .rrd" if recording else "archive only"
    return {
        "section": "watcher",
        "case": f"{n:,} small parts saved at once, 2 workers, {sinks}",
        "metric": "parts_per_s",
        "value": n / elapsed,
        "target": None,
    }


def _status_mb(field: str, pid: int | str = "self") -> float:
    """A memory figure of /proc/PID/status (``VmHWM`` the peak, ``VmRSS`` now), in MB."""
    with open(f"/proc/{pid}/status", encoding="ascii") as f:
        for line in f:
            if line.startswith(f"{field}:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _memory(quick: bool) -> dict[str, Any]:
    n = 2000 if quick else 10_000
    with tempfile.TemporaryDirectory() as tmp:
        folder, rec = Path(tmp) / "export", Path(tmp) / "rec"
        folder.mkdir()
        cfg = Path(tmp) / "bench.toml"
        cfg.write_text("[watch]\nworkers = 1\n")
        env = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join(
                [str(Path(__file__).resolve().parents[2]), os.environ.get("PYTHONPATH", "")]
            ),
        }
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "gripwatch",
                "watch",
                str(folder),
                "--recordings",
                str(rec),
                "--config",
                str(cfg),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            env=env,
        )
        try:
            stdout = proc.stdout
            if stdout is None:
                raise RuntimeError("the watcher's output is not a pipe")
            for line in stdout:
                if line.startswith("watching "):
                    break
            threading.Thread(target=stdout.read, daemon=True).start()  # keep the pipe open
            data = _small_part(0)
            for i in range(n):
                (folder / f"q{i:05d}.stl").write_bytes(data)
            time.sleep(3.0)  # every file debounced, looked at twice and queued
            peak = _status_mb("VmHWM", proc.pid)
        finally:
            proc.send_signal(signal.SIGTERM)
            proc.wait(120)
    return {
        "section": "watcher",
        "case": f"watcher process with {n:,} saved parts queued",
        "metric": "peak_rss_mb",
        "value": peak,
        "target": MEMORY_TARGET_MB,
    }


def _memory_growth(config: Config, quick: bool) -> dict[str, Any]:
    names, rounds, settle_rounds = 40, (15 if quick else 35), 5
    config = replace(config, watch=replace(config.watch, workers=2))
    contents = [_small_part(i) for i in range(50)]
    rss: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "export"
        folder.mkdir()
        clock = _Clock(keep=False)

        def play() -> None:
            for r in range(rounds):
                for k in range(names):  # every name gets a content it did not have
                    (folder / f"p{k:02d}.stl").write_bytes(contents[(r * names + k) % 50])
                clock.wait((r + 1) * names, 120.0)
                if r + 1 in (settle_rounds, rounds):
                    rss.append(_status_mb("VmRSS"))

        _run_session(folder, config, clock, play)
    saves = (rounds - settle_rounds) * names
    return {
        "section": "watcher",
        "case": f"watcher memory growth over {saves:,} saves of {names} parts, archived "
        f"and recorded ({rss[0]:.0f} -> {rss[1]:.0f} MB)",
        "metric": "mb_per_1000_saves",
        "value": (rss[1] - rss[0]) * 1000 / saves,
        "target": None,
    }


def run(*, quick: bool = False) -> list[dict[str, Any]]:
    """The watcher benchmarks as rows ``{section, case, metric, value, target}``."""
    config = load_config()
    # growth first: memory the others free but keep would hide or fake a growth
    growth = _memory_growth(config, quick)
    return [
        _latency(config, quick),
        _throughput(config, quick, recording=True),
        _throughput(config, quick, recording=False),
        _memory(quick),
        growth,
    ]
