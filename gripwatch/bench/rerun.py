"""Speed of the rerun log: one plan of a 100k-face part written to an ``.rrd`` file.

The part is a tube (trimesh ``annulus``, 12,500 sections: 100,000 faces, 50,000 vertices).
Its result is what the planner returns for it: the slice through the com is two rings of
12,500 vertices (outer and hole), 25,000 edge features, and 200 diametral grips across the
outer wall, each from its own pair. The first call is a warm-up (it registers the part and
sends the layout); the median is over the calls after it, each a new revision with the
mesh, flushed to disk.
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import trimesh

from gripwatch.rerun_log import PlanLogger
from gripwatch.sinks import Recording, SinkOptions

__all__ = ["SECTIONS", "TARGET_MS", "run", "tube_case"]

TARGET_MS = 50.0
SECTIONS = 12_500  # 8 faces per section: 100,000 faces
_GRIPS = 200
_R_OUT, _R_IN, _HEIGHT = 30.0, 20.0, 10.0


def _ring_features(ring: int, pts: npt.NDArray[np.float64]) -> list[dict[str, Any]]:
    alpha_deg = math.degrees(math.atan(0.5))
    ends = np.roll(pts, -1, axis=0)
    d = ends - pts
    normal_deg = (np.degrees(np.arctan2(d[:, 1], d[:, 0])) + 90.0) % 360.0
    return [
        {
            "id": f"r{ring}e{i}",
            "kind": "edge",
            "ring": ring,
            "start": pts[i].tolist(),
            "end": ends[i].tolist(),
            "normal_deg": float(normal_deg[i]),
            "half_angle_deg": alpha_deg,
        }
        for i in range(len(pts))
    ]


def tube_case() -> tuple[dict[str, Any], tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]]:
    """(plan result, (vertices, faces)) of the 100k-face tube."""
    mesh = trimesh.creation.annulus(r_min=_R_IN, r_max=_R_OUT, height=_HEIGHT, sections=SECTIONS)
    angles = np.linspace(0.0, 2.0 * math.pi, SECTIONS, endpoint=False)
    outer = np.stack([_R_OUT * np.cos(angles), _R_OUT * np.sin(angles)], axis=1)
    hole = np.stack([_R_IN * np.cos(angles[::-1]), _R_IN * np.sin(angles[::-1])], axis=1)
    features = _ring_features(0, outer) + _ring_features(1, hole)
    grips, pairs = [], []
    for k in range(_GRIPS):
        i = k * (SECTIONS // 2) // _GRIPS  # edge i and its opposite edge
        j = i + SECTIONS // 2
        p = (outer[i] + outer[i + 1]) / 2
        q = (outer[j] + outer[(j + 1) % SECTIONS]) / 2
        d = q - p
        grip = {
            "rank": k + 1,
            "features": [f"r0e{i}", f"r0e{j}"],
            "mode": "squeeze",
            "p": p.tolist(),
            "q": q.tolist(),
            "p3": [*p.tolist(), 0.0],
            "q3": [*q.tolist(), 0.0],
            "theta_deg": math.degrees(math.atan2(d[1], d[0])),
            "objective": "both",
            "perturbed": False,
            "phi_deg": 0.0,
            "friction_use": 0.0,
            "mu_required": 0.0,
            "delta": 0.0,
            "torque": None,
            "width": float(np.linalg.norm(d)),
        }
        grips.append(grip)
        pairs.append(
            {
                "features": grip["features"],
                "mode": "squeeze",
                "beta_deg": 0.0,
                "gamma_deg": 0.0,
                "grips": [grip],
                "reason": None,
                "cones": [],
            }
        )
    result = {
        "schema_version": "1",
        "units": "mm",
        "mass_kg": None,
        "params": {
            "mu": 0.5,
            "epsilon": 0.5,
            "max_opening": 150.0,
            "min_opening": 0.0,
            "corner_angle_deg": 20.0,
            "rank_by": "friction",
            "mode": "squeeze",
            "collinear_tol": 1e-9,
            "simplify_tolerance": 0.0,
        },
        "slice": {
            "rings": [
                {"id": 0, "polygon": 0, "kind": "outer", "points": outer.tolist()},
                {"id": 1, "polygon": 0, "kind": "hole", "points": hole.tolist()},
            ],
            "com": [0.0, 0.0],
            "com_in_material": False,
            "area": math.pi * (_R_OUT**2 - _R_IN**2),
            "part_from_plane": np.eye(4).tolist(),
        },
        "features": features,
        "corners": [],
        "counts": {
            "pairs_total": len(features) * (len(features) - 1) // 2,
            "pairs_friction_ok": len(pairs),
            "grips": len(grips),
        },
        "pairs": pairs,
        "grips": grips,
        "grippable": True,
        "warnings": ["com is not in the material: it lies in a hole of the slice"],
        "part": {
            "name": "tube",
            "path": "/bench/tube.stl",
            "format": "stl",
            "sha256": "0" * 64,
            "bytes": 0,
            "up_axis": "z",
            "com3": [0.0, 0.0, 0.0],
            "com_source": "mass_properties",
        },
    }
    return result, (np.asarray(mesh.vertices), np.asarray(mesh.faces))


def run(*, quick: bool = False) -> list[dict[str, Any]]:
    """Median time to log one revision (mesh, slice, grips, summary, flush) to an .rrd."""
    result, mesh = tube_case()
    repeats = 5 if quick else 21
    times_ms: list[float] = []
    base_ns = 1_700_000_000_000_000_000
    with (
        tempfile.TemporaryDirectory() as tmp,
        Recording(SinkOptions(rrd=str(Path(tmp) / "bench.rrd"))) as recording,
    ):
        logger = PlanLogger(recording)
        logger.log_plan(result, revision=0, saved_at_ns=base_ns, mesh=mesh)
        for revision in range(1, repeats + 1):
            t0 = time.perf_counter()
            logger.log_plan(
                result,
                revision=revision,
                saved_at_ns=base_ns + revision,
                mesh=mesh,
                previous=result,
            )
            times_ms.append((time.perf_counter() - t0) * 1e3)
    case = f"log one plan of a {len(mesh[1]):,}-face part to .rrd"
    return [
        {
            "section": "rerun",
            "case": case,
            "metric": "median_ms",
            "value": statistics.median(times_ms),
            "target": TARGET_MS,
        }
    ]
