"""The planner against an exhaustive search written independently of it (docs/grip-model.md),
and the invariances any correct planner has (translation, rotation, vertex order, ring start).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from hypothesis import HealthCheck, Phase, given, note, settings
from oracle import build_model
from oracle_cad_shapes import cad_cases
from oracle_compare import DELTA_TOL_REL, PHI_TOL_RAD, disagreements
from oracle_more_shapes import more_cases, nested_cases
from oracle_shapes import Case, cases, rectilinear_cases
from oracle_thin_shapes import thin_cases
from oracle_thread_shapes import thread_cases
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

import planner

# Examples are small already and every failure prints its full input; shrinking would only
# spend the suite's time budget.
NO_SHRINK = (Phase.explicit, Phase.reuse, Phase.generate)
SETTINGS = settings(max_examples=200, deadline=None, derandomize=True, phases=NO_SHRINK,
                    suppress_health_check=[HealthCheck.too_slow])
RECTILINEAR = settings(max_examples=100, deadline=None, derandomize=True, phases=NO_SHRINK,
                       suppress_health_check=[HealthCheck.too_slow])
MORE = settings(max_examples=100, deadline=None, derandomize=True, phases=NO_SHRINK,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
THREADS = settings(max_examples=30, deadline=None, derandomize=True, phases=NO_SHRINK,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
PROPERTY = settings(max_examples=60, deadline=None, derandomize=True, phases=NO_SHRINK,
                    suppress_health_check=[HealthCheck.too_slow])


def _plan(case: Case) -> tuple[Any, dict[str, Any]]:
    note(case.describe())
    params = planner.PlanParams(**case.params)
    return params, planner.plan(case.geometry, params=params, com=case.com).to_json()


def _check_against_the_oracle(case: Case) -> None:
    params, doc = _plan(case)
    model = build_model(case.geometry, com=case.com, corner_angle_deg=params.corner_angle_deg,
                        collinear_tol=params.collinear_tol)
    problems = disagreements(model, doc, params)
    assert not problems, case.describe() + "\n" + "\n".join(problems)


@SETTINGS
@given(cases())
def test_planner_agrees_with_the_oracle(case: Case) -> None:
    _check_against_the_oracle(case)


@RECTILINEAR
@given(rectilinear_cases())
def test_planner_agrees_with_the_oracle_on_rectilinear_parts(case: Case) -> None:
    _check_against_the_oracle(case)


@MORE
@given(more_cases())
def test_planner_agrees_with_the_oracle_on_general_tessellated_and_plate_parts(case: Case) -> None:
    _check_against_the_oracle(case)


@PROPERTY
@given(nested_cases())
def test_planner_agrees_with_the_oracle_on_islands_in_holes_at_any_scale_and_place(
        case: Case) -> None:
    _check_against_the_oracle(case)


@THREADS
@given(thread_cases())
def test_planner_agrees_with_the_oracle_on_thread_sections_with_openings_through_two_vertices(
        case: Case) -> None:
    _check_against_the_oracle(case)


@THREADS
@given(thin_cases())
def test_planner_agrees_with_the_oracle_on_thin_walls(case: Case) -> None:
    _check_against_the_oracle(case)


@THREADS
@given(cad_cases())
def test_planner_agrees_with_the_oracle_on_chamfered_and_filleted_outlines(case: Case) -> None:
    _check_against_the_oracle(case)


# -- invariances ---------------------------------------------------------------------------

def _feature_map(a: dict[str, Any], b: dict[str, Any], fn: Callable[[np.ndarray], np.ndarray],
                 diag: float, what: str) -> dict[str, str]:
    """Feature ids of ``a`` -> ids of ``b`` with the same kind and (mapped) geometry."""
    out = {}
    for f in a["features"]:
        s, e = fn(np.array(f["start"])), fn(np.array(f["end"]))
        hits = [g["id"] for g in b["features"] if g["kind"] == f["kind"] and (
            max(np.linalg.norm(s - g["start"]), np.linalg.norm(e - g["end"])) <= 1e-7 * diag
            or max(np.linalg.norm(s - g["end"]), np.linalg.norm(e - g["start"])) <= 1e-7 * diag)]
        assert len(hits) == 1, f"{what}: feature {f} matches {hits}"
        out[f["id"]] = hits[0]
    assert len(out) == len(b["features"]), f"{what}: feature counts differ"
    return out


def _compare(a: dict[str, Any], b: dict[str, Any], fn_a: Callable[[np.ndarray], np.ndarray],
             diag: float, what: str) -> None:
    """Same pairs (a's geometry mapped by fn_a) with the same best phi, delta, grip count."""
    ids = _feature_map(a, b, fn_a, diag, what)

    def bests(doc: dict[str, Any], rename: Callable[[str], str]) -> dict[Any, Any]:
        out = {}
        for pr in doc["pairs"]:
            key = (pr["mode"], frozenset(rename(x) for x in pr["features"]))
            out[key] = (min((g["phi_deg"] for g in pr["grips"]), default=None),
                        min((g["delta"] for g in pr["grips"]), default=None), len(pr["grips"]))
        return out

    ba, bb = bests(a, ids.__getitem__), bests(b, lambda x: x)
    assert set(ba) == set(bb), f"{what}: pairs differ: {set(ba) ^ set(bb)}"
    for k, (phi, delta, n) in ba.items():
        phi2, delta2, n2 = bb[k]
        assert (phi is None) == (phi2 is None), f"{what}: pair {k}: grips {phi} vs {phi2}"
        if phi is None:
            continue
        assert abs(phi - phi2) <= math.degrees(PHI_TOL_RAD), f"{what}: {k} phi {phi} {phi2}"
        assert abs(delta - delta2) <= DELTA_TOL_REL * diag, f"{what}: {k} delta {delta} {delta2}"
        assert n == n2, f"{what}: {k}: {n} grips vs {n2}"


def _diag(g: BaseGeometry) -> float:
    x0, y0, x1, y1 = g.bounds
    return math.hypot(x1 - x0, y1 - y0)


def _rebuild(g: BaseGeometry, ring_fn: Callable[[list[Any]], list[Any]]) -> BaseGeometry:
    polys = g.geoms if isinstance(g, MultiPolygon) else [g]
    out = [Polygon(ring_fn(list(p.exterior.coords)[:-1]),
                   [ring_fn(list(r.coords)[:-1]) for r in p.interiors]) for p in polys]
    return MultiPolygon(out) if isinstance(g, MultiPolygon) else out[0]


def _moved_com(case: Case, fn: Callable[[np.ndarray], np.ndarray]) -> tuple[float, float] | None:
    if case.com is None:
        return None
    x, y = fn(np.array(case.com))
    return (float(x), float(y))


@PROPERTY
@given(cases())
def test_translation_does_not_change_the_grips(case: Case) -> None:
    shift = np.array([123.25, -57.5]) * _diag(case.geometry)
    moved = Case(affinity.translate(case.geometry, *shift), _moved_com(case, lambda x: x + shift),
                 case.params)
    _, a = _plan(case)
    _, b = _plan(moved)
    _compare(a, b, lambda x: x + shift, _diag(case.geometry), "translation")
    if a["grips"]:
        pa = np.array(a["grips"][0]["p"]) + shift
        # The ranked list may order exact ties differently; the best value may not change.
        key = "friction_use" if case.params["rank_by"] == "friction" else "delta"
        assert math.isclose(a["grips"][0][key], b["grips"][0][key], rel_tol=1e-6,
                            abs_tol=1e-6 * _diag(case.geometry)), (pa, b["grips"][0])


@PROPERTY
@given(cases())
def test_rotation_shifts_directions_only(case: Case) -> None:
    rho = 0.7371  # radians
    c, s = math.cos(rho), math.sin(rho)
    rot = np.array([[c, -s], [s, c]])
    moved = Case(affinity.rotate(case.geometry, rho, origin=(0, 0), use_radians=True),
                 _moved_com(case, lambda x: rot @ x), case.params)
    _, a = _plan(case)
    _, b = _plan(moved)
    _compare(a, b, lambda x: rot @ x, _diag(case.geometry), "rotation")
    ids = _feature_map(a, b, lambda x: rot @ x, _diag(case.geometry), "rotation")
    normals = {f["id"]: f["normal_deg"] for f in b["features"]}
    for f in a["features"]:
        turned = normals[ids[f["id"]]] - f["normal_deg"] - math.degrees(rho)
        assert abs(math.remainder(turned, 360)) < 1e-6, (f, normals[ids[f["id"]]])


@PROPERTY
@given(cases())
def test_vertex_order_and_ring_start_do_not_matter(case: Case) -> None:
    _, a = _plan(case)
    for what, fn in (("reversed", lambda r: r[::-1]), ("rotated start", lambda r: r[2:] + r[:2]),
                     ("reversed and rotated", lambda r: (r[1:] + r[:1])[::-1])):
        moved = Case(_rebuild(case.geometry, fn), case.com, case.params)
        _, b = _plan(moved)
        _compare(a, b, lambda x: x, _diag(case.geometry), what)
