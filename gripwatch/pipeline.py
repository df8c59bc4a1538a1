"""From a part file to its plan result: read, slice (meshes) or parse (GeoJSON), plan.

The one path every command and the watcher use, so a part plans the same way everywhere.
Everything here is picklable and pure CPU, to run in worker processes.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import MultiPolygon

import planner
from gripwatch.config import Config, load_config
from gripwatch.errors import GripwatchError, PartError
from gripwatch.parts.files import EXTENSIONS, read_part_file
from planner.gc_pause import collector_paused

__all__ = [
    "PlanOutput",
    "plan_bytes",
    "plan_part",
    "plan_file",
    "read_part_bytes",
    "GEOJSON_SUFFIXES",
]

GEOJSON_SUFFIXES = (".geojson", ".json")


@dataclass(frozen=True, slots=True)
class PlanOutput:
    """A plan result (docs/result-format.md) and, for meshes, the mesh in part coordinates."""

    result: dict[str, Any]
    mesh: tuple[np.ndarray, np.ndarray] | None


def read_part_bytes(path: Path, config: Config) -> bytes:
    """Read a part file, refusing missing, empty or oversized files with a clear error
    (the messages of docs/parts.md, for meshes and GeoJSON slices alike)."""
    suffix = path.suffix.lower()
    # before reading a file of a type never planned; a missing path or a folder is
    # named as such by read_part_file
    if path.is_file() and suffix not in GEOJSON_SUFFIXES and suffix not in EXTENSIONS:
        known = ", ".join([*EXTENSIONS, *GEOJSON_SUFFIXES])
        shown = f"'{suffix}'" if suffix else "no extension"
        raise PartError(path, f"unknown file type {shown}: expected one of {known}", stage="read")
    return read_part_file(path, max_file_mb=config.part.max_file_mb)


def _part_info(path: Path, data: bytes, fmt: str, **extra: Any) -> dict[str, Any]:
    return {
        "name": path.stem,
        "path": str(path.resolve()),
        "format": fmt,
        "sha256": hashlib.sha256(data).hexdigest(),
        "bytes": len(data),
        **extra,
    }


def _plan_geojson(path: Path, data: bytes, config: Config) -> PlanOutput:
    from gripwatch.parts.geojson import read_geojson_slice

    part = read_geojson_slice(path, data, config.part)
    try:
        result = planner.plan(
            part.polygons,
            params=config.planner,
            com=part.com,
            units=part.units,
            threads=config.compute.plan_threads,
        ).to_json()
    except GripwatchError as exc:
        raise PartError(path, str(exc), stage="plan") from exc
    result["warnings"] = [*part.warnings, *result["warnings"]]
    result["part"] = _part_info(
        path, data, "geojson", up_axis=None, com3=None, com_source=part.com_source
    )
    return PlanOutput(result, None)


def _set_part_points(matrix: np.ndarray, grips: list[dict[str, Any]]) -> None:
    """Give every grip its contacts in part coordinates, ``p3`` and ``q3``: one matrix
    product for all of them (a part of 100k faces has some 30k grips)."""
    if not grips:
        return
    plane = np.array([[*g["p"], *g["q"]] for g in grips], dtype=np.float64).reshape(-1, 2)
    homogeneous = np.column_stack([plane, np.zeros(len(plane)), np.ones(len(plane))])
    part = (homogeneous @ matrix.T)[:, :3].tolist()
    for g, p3, q3 in zip(grips, part[0::2], part[1::2], strict=True):
        g["p3"], g["q3"] = p3, q3


def _plan_mesh(path: Path, data: bytes, config: Config) -> PlanOutput:
    from gripwatch.parts import slice_part

    part = slice_part(path, config.part, data=data)
    try:
        res = planner.plan(
            MultiPolygon(list(part.polygons)),
            params=config.planner,
            com=part.com2,
            mass_kg=part.mass_kg,
            units=part.units,
            threads=config.compute.plan_threads,
        )
    except GripwatchError as exc:
        raise PartError(path, f"the slice cannot be planned: {exc}", stage="plan") from exc
    result = res.to_json()
    m = np.asarray(part.part_from_plane, dtype=np.float64)
    result["slice"]["part_from_plane"] = [[float(v) for v in row] for row in m]
    result["params"]["simplify_tolerance"] = part.simplify_tolerance
    _set_part_points(m, [*result["grips"], *(g for p in result["pairs"] for g in p["grips"])])
    result["warnings"] = [*part.warnings, *result["warnings"]]
    result["part"] = _part_info(
        path,
        data,
        part.format,
        up_axis=part.up_axis,
        com3=[float(v) for v in part.com3],
        com_source=part.com_source,
    )
    return PlanOutput(result, (np.asarray(part.vertices), np.asarray(part.faces)))


@collector_paused()  # the result's dicts and lists: see planner.gc_pause
def plan_bytes(path: Path, data: bytes, config: Config) -> PlanOutput:
    """Plan the given content of ``path`` (it is not read again).

    Raises
    ------
    PartError
        naming the file, with ``stage`` one of read, load, com, slice, plan.
    """
    path = Path(path)
    if path.suffix.lower() in GEOJSON_SUFFIXES:
        return _plan_geojson(path, data, config)
    return _plan_mesh(path, data, config)


def plan_part(path: Path, config: Config) -> PlanOutput:
    """Read and plan one part file."""
    path = Path(path)
    return plan_bytes(path, read_part_bytes(path, config), config)


def plan_file(path: str | Path, **params: Any) -> dict[str, Any]:
    """Plan one part file and return its result JSON.

    Keyword arguments: planner parameters as in docs/grip-model.md (``mu``, ``epsilon``,
    ``max_opening``, ``min_opening``, ``corner_angle_deg``, ``rank_by``, ``mode``) and
    ``config``, a TOML file for the other settings.
    """
    config = load_config(params.pop("config", None))
    config = config.with_planner(**params)
    return plan_part(Path(path), config).result
