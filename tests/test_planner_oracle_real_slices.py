"""The planner against the oracle on slices of real part files, cut where the pipeline
does not cut them: through any of several heights along x, y or z, and simplified until
the oracle can search them exhaustively (some 40 vertices). These are the shapes CAD
exports give, with float32 coordinates, tessellated arcs and small holes; a random search
over them found two planner faults (see test_planner_found.py)."""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import HealthCheck, Phase, assume, given, note, settings
from hypothesis import strategies as st
from oracle import build_model
from oracle_compare import disagreements
from oracle_more_shapes import _usable
from oracle_shapes import Case
from shapely.geometry import MultiPolygon

import planner
from gripwatch.errors import PartError
from gripwatch.parts.com import center_of_mass
from gripwatch.parts.files import check_signature, format_of, read_part_file
from gripwatch.parts.loading import load_mesh
from gripwatch.parts.slicing import slice_mesh

SHARED_PARTS = Path(__file__).resolve().parents[1].parent / "shared" / "parts"
PART_FILES = sorted(p.name for p in SHARED_PARTS.glob("*.*") if p.suffix.lower() != ".md")


@functools.cache
def _mesh(name: str) -> tuple[Any, ...]:
    path = SHARED_PARTS / name
    fmt = format_of(path)
    data = read_part_file(path, max_file_mb=200.0)
    loaded = load_mesh(path, data, fmt, units="mm",
                       binary_stl=check_signature(path, data, fmt) == "stl-binary")
    mass = center_of_mass(path, loaded.vertices, loaded.faces, override=None)
    return path, mass.vertices, mass.faces, mass.closed, np.asarray(mass.com3, float)


@functools.cache
def _slice(name: str, axis: str, height: float, simplify: float) -> Any:
    """The slice at ``height`` (a fraction of the part's extent along ``axis``) through the
    com's other coordinates, simplified by ``simplify`` of the diagonal; None if empty."""
    path, vertices, faces, closed, com3 = _mesh(name)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    k = "xyz".index(axis)
    at = com3.copy()
    at[k] = lo[k] + height * (hi[k] - lo[k])
    try:
        cut = slice_mesh(path, vertices, faces, com3=at, up_axis=axis, closed=closed,
                         simplify_tolerance=simplify * float(np.linalg.norm(hi - lo)))
    except PartError:
        return None
    polys = list(cut.polygons)
    return (polys[0] if len(polys) == 1 else MultiPolygon(polys)), cut.com2


@st.composite
def real_slices(draw: st.DrawFn) -> Case:
    assert PART_FILES, f"no part files in {SHARED_PARTS}: the tests need ../shared/parts"
    got = _slice(draw(st.sampled_from(PART_FILES)), draw(st.sampled_from("xyz")),
                 draw(st.sampled_from([0.1, 0.25, 0.33, 0.5, 0.61, 0.8, 0.93])),
                 draw(st.sampled_from([0.01, 0.02, 0.04, 0.08])))
    assume(got is not None and _usable(got[0], 40))
    geom, com2 = got
    minx, miny, maxx, maxy = geom.bounds
    diag = math.hypot(maxx - minx, maxy - miny)
    com = (float(com2[0]), float(com2[1])) if draw(st.booleans()) else None
    params = {"mu": draw(st.sampled_from([0.0, 0.25, 0.5, 1.0, 1.3])),
              "epsilon": draw(st.sampled_from([0.0, 0.005, 0.02])) * diag,
              "max_opening": draw(st.sampled_from([10.0, 0.8, 0.4])) * diag,
              "min_opening": draw(st.sampled_from([0.0, 0.0, 0.05])) * diag,
              "corner_angle_deg": draw(st.sampled_from([0.0, 20.0, 45.0])),
              "mode": draw(st.sampled_from(["squeeze", "expand", "both"])),
              "rank_by": draw(st.sampled_from(["friction", "torque"]))}
    return Case(geom, com, params)


@settings(max_examples=60, deadline=None, derandomize=True,
          phases=(Phase.explicit, Phase.reuse, Phase.generate),
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(real_slices())
def test_planner_agrees_with_the_oracle_on_slices_of_real_parts(case: Case) -> None:
    note(case.describe())
    params = planner.PlanParams(**case.params)
    doc = planner.plan(case.geometry, params=params, com=case.com).to_json()
    model = build_model(case.geometry, com=case.com, corner_angle_deg=params.corner_angle_deg)
    problems = disagreements(model, doc, params)
    assert not problems, case.describe() + "\n" + "\n".join(problems)
