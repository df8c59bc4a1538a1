"""Part speed: load + com + slice (+ plan), for the shared part files and generated meshes.

Each case runs in a fresh subprocess, so peak memory is the case's own: the file is read
once, ``slice_part`` runs a few times on the same bytes (median wall time), then the
slice is planned with the default planner parameters. A case that does not finish within
the budget is reported with a ``None`` value and a note.

The generated parts are spur-gear plates with a bore and six lightening holes, their
walls meshed in bands like a remeshed or scanned part: 10k, 100k and 1M faces whose
outline has about 2 * sqrt(faces) corners (200, 630, 2000), as a finely tessellated real
part would, rather than a million-vertex circle. (The slice also holds the point where
the plane cuts each wall quad's diagonal, collinear with its neighbours: twice as many.)
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import trimesh
from shapely.geometry.polygon import orient

__all__ = ["run", "gear_plate", "TARGETS_MS", "TARGET_PEAK_MB"]

TARGETS_MS = {100_000: 300.0, 1_000_000: 3000.0}  # load + com + slice + plan
TARGET_PEAK_MB = {1_000_000: 1500.0}
_SHARED = Path(__file__).resolve().parents[2].parent / "shared" / "parts"

_CHILD = r"""
import json, resource, statistics, sys, time
from pathlib import Path
import shapely
from gripwatch.config import load_config
from gripwatch.parts import slice_part
path, repeats = Path(sys.argv[1]), int(sys.argv[2])
config = load_config()
data = path.read_bytes()
slice_ms = []
for _ in range(repeats):
    t = time.perf_counter()
    part = slice_part(path, config.part, data=data)
    slice_ms.append((time.perf_counter() - t) * 1000.0)
out = {"faces": int(len(part.faces)), "slice_ms": statistics.median(slice_ms),
       "vertices": sum(len(p.exterior.coords) - 1 + sum(len(r.coords) - 1 for r in p.interiors)
                       for p in part.polygons),
       "slice_peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}
print(json.dumps(out), flush=True)
try:
    import planner
    plan = planner.plan
except (ImportError, AttributeError):
    plan = None
if plan is not None:
    t = time.perf_counter()
    plan(shapely.MultiPolygon(list(part.polygons)), params=config.planner, com=part.com2,
         mass_kg=part.mass_kg, units=part.units, threads=config.compute.plan_threads)
    out["plan_ms"] = (time.perf_counter() - t) * 1000.0
    from planner.chunks import resolve_threads
    out["threads"] = resolve_threads(config.compute.plan_threads)
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps(out), flush=True)
"""


def gear_plate(faces: int) -> trimesh.Trimesh:
    """A closed gear plate (mm) of about ``faces`` triangles; see the module docstring."""
    boundary = max(24, int(2 * math.sqrt(faces)))
    n_outer, n_hole = int(boundary * 0.6), max(8, int(boundary * 0.4 / 7))
    t = np.linspace(0.0, 2 * math.pi, n_outer, endpoint=False)
    r = 50.0 + 3.0 * np.tanh(4.0 * np.sin(24 * t))  # 24 rounded teeth
    s = np.linspace(0.0, 2 * math.pi, n_hole, endpoint=False)
    holes = [np.c_[12 * np.cos(s), 12 * np.sin(s)]]
    holes += [
        np.c_[30 * math.cos(a) + 7 * np.cos(s), 30 * math.sin(a) + 7 * np.sin(s)]
        for a in np.arange(6) * math.pi / 3
    ]
    profile = orient(shapely.Polygon(np.c_[r * np.cos(t), r * np.sin(t)], holes), 1.0)
    rings = [np.asarray(ring.coords)[:-1] for ring in (profile.exterior, *profile.interiors)]
    layers = max(1, round(faces / (2 * sum(len(ring) for ring in rings))))
    caps = trimesh.creation.extrude_polygon(profile, 20.0)
    heights = caps.vertices[caps.faces][:, :, 2]
    vertices = [np.asarray(caps.vertices)]
    tris = [np.asarray(caps.faces)[np.all(heights == heights[:, :1], axis=1)]]
    offset = len(caps.vertices)
    z = np.linspace(0.0, 20.0, layers + 1)
    for ring in rings:  # outer ring counter-clockwise, holes clockwise: walls face out
        m = len(ring)
        vertices.append(np.concatenate([np.c_[ring, np.full(m, h)] for h in z]))
        i, j = np.arange(m), (np.arange(m) + 1) % m
        band = offset + np.arange(layers)[:, None] * m
        a, b, c, d = band + i, band + j, band + m + j, band + m + i
        tris += [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]
        offset += m * (layers + 1)
    return trimesh.Trimesh(np.concatenate(vertices), np.concatenate(tris), process=False)


def _child(path: Path, repeats: int, timeout_s: float) -> tuple[dict[str, Any] | None, str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    try:
        done = subprocess.run(
            [sys.executable, "-c", _CHILD, str(path), str(repeats)],
            capture_output=True,
            text=True,
            timeout=timeout_s,
            env=env,
            check=False,
        )
        stdout, note = done.stdout, "" if done.returncode == 0 else done.stderr[-300:]
    except subprocess.TimeoutExpired as exc:
        raw = exc.stdout or b""
        stdout = raw.decode() if isinstance(raw, bytes) else raw
        note = f"planning did not finish within {timeout_s:g} s"
    lines = [line for line in stdout.splitlines() if line.startswith("{")]
    return (json.loads(lines[-1]) if lines else None), note


def _rows(
    case: str, faces_hint: int, result: dict[str, Any] | None, note: str
) -> list[dict[str, Any]]:
    faces = int(result["faces"]) if result else faces_hint
    base = {"section": "parts", "case": case, "faces": faces}
    if result is None:
        return [{**base, "metric": "median_ms", "value": None, "target": None, "note": note}]
    plan_ms = result.get("plan_ms")
    total = result["slice_ms"] + plan_ms if plan_ms is not None else None
    what = "load+com+slice+plan" if plan_ms is not None else "load+com+slice"
    extra = f"; {note}" if note else ""
    rows = [
        {
            **base,
            "metric": "median_ms",
            "value": total,
            "target": TARGETS_MS.get(faces_hint),
            "note": f"{what}; slice has {result['vertices']} vertices{extra}",
        },
        {
            **base,
            "metric": "slice_median_ms",
            "value": result["slice_ms"],
            "target": None,
            "note": "load+com+slice",
        },
        {
            **base,
            "metric": "plan_ms",
            "value": plan_ms,
            "target": None,
            "note": f"planner.plan on the slice, {result['threads']} threads"
            if plan_ms is not None
            else note,
        },
    ]
    peak = result.get("peak_mb", result["slice_peak_mb"])
    rows.append(
        {
            **base,
            "metric": "peak_rss_mb",
            "value": peak,
            "target": TARGET_PEAK_MB.get(faces_hint),
            "note": "whole subprocess",
        }
    )
    return rows


def run(*, quick: bool = False, budget_s: float = 300.0) -> list[dict[str, Any]]:
    """Rows ``{"section", "case", "faces", "metric", "value", "target", "note"}``.

    Parameters
    ----------
    quick : fewer repeats, small shared parts and the 10k and 100k generated meshes only
    budget_s : wall-time limit per case (its subprocess is stopped after it)
    """
    rows: list[dict[str, Any]] = []
    repeats = 3 if quick else 5
    shared = sorted(p for p in _SHARED.glob("*.*") if p.suffix.lower() != ".md")
    if not _SHARED.is_dir():  # an installed gripwatch: the files sit beside a source checkout
        rows.append(
            {
                "section": "parts",
                "case": "shared part files",
                "faces": 0,
                "metric": "files",
                "value": 0,
                "target": None,
                "note": f"{_SHARED} not found (the real part files are ../shared/parts beside "
                "a source checkout); only the generated meshes are measured",
            }
        )
    if quick:
        shared = [p for p in shared if p.stat().st_size < 100_000]
    for path in shared:
        result, note = _child(path, repeats, budget_s)
        rows += _rows(path.name, 0, result, note)
    sizes = [10_000, 100_000] if quick else [10_000, 100_000, 1_000_000]
    with tempfile.TemporaryDirectory() as folder:
        for size in sizes:
            path = Path(folder) / f"gear-{size // 1000}k.stl"
            stl = gear_plate(size).export(file_type="stl")
            path.write_bytes(stl if isinstance(stl, bytes) else str(stl).encode())
            result, note = _child(path, repeats, budget_s)
            rows += _rows(f"{path.name} (generated)", size, result, note)
    return rows
