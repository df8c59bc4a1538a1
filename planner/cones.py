"""Accessibility cones (the paper's section 3.3.1) around a perturbed optimum.

A cone is an apex and a range of axis directions such that every axis through the apex
with a direction in the range is a valid grip of the pair. The apex is a point the
perturbed optimum's axis passes through and that binds it: a vertex the jaw must clear,
or a contact piece's end. The range is the whole run of valid directions through the apex
that contains the optimum: along the pencil of lines through the apex, validity changes
only at lines through a second point, at an opening bound or at a friction cone's edge,
so testing those directions and the midpoints between them finds the run exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from planner.directions import (
    opening_directions,
    point_pair_directions,
    relevant_edges,
    relevant_vertices,
    width_bounds_matter,
)
from planner.geometry import FloatArray
from planner.grip_geometry import point_on_piece
from planner.lines import evaluate_directions
from planner.pair_solver import AxisChoice, PairProblem, leaving_vertex_contacts

__all__ = ["Cone", "accessibility_cones"]

# Reported ranges are pulled in by this much so that rounding never puts an end outside.
_MARGIN_RAD = 1e-9


@dataclass(frozen=True, slots=True)
class Cone:
    """Apex ``(2,)`` and the range of axis directions ``d`` (radians, ccw from +x)."""

    apex: FloatArray
    theta_min_rad: float
    theta_max_rad: float


def _offset(points: FloatArray, com: FloatArray, psi: FloatArray | float) -> FloatArray:
    """Offsets from the com of lines through ``points`` ``(..., 2)`` with direction ``psi``
    (a point and many directions, or many points and one direction)."""
    rel = np.asarray(points) - com
    return np.asarray(-np.sin(psi) * rel[..., 0] + np.cos(psi) * rel[..., 1])


def _run(
    prob: PairProblem,
    choice: AxisChoice,
    apex: FloatArray,
    others: FloatArray,
    arc: tuple[float, float],
) -> tuple[float, float] | None:
    lo, hi = arc
    events = [np.array([lo, hi, choice.psi_rad])]
    pair_dirs = point_pair_directions(np.concatenate([apex[None, :], others]))
    # keep only lines through the apex: the first len(others) of each orientation
    n = len(others)
    half = len(pair_dirs) // 2
    events.append(pair_dirs[:n])
    events.append(pair_dirs[half : half + n])
    widths = (prob.max_width, prob.min_width)
    for w in widths if width_bounds_matter(choice.a, choice.b, *widths[::-1]) else ():
        events.append(
            opening_directions(apex[None, :], choice.a, choice.b, sign=prob.sign, width=w)
        )
    ev = np.concatenate(events)
    # unwrap into the arc
    ev = lo + (ev - lo) % (2.0 * math.pi)
    ev = np.unique(ev[(ev >= lo) & (ev <= hi)])
    ev = np.unique(np.concatenate([ev, [choice.psi_rad]]))
    mids = 0.5 * (ev[1:] + ev[:-1])
    test = np.empty(len(ev) + len(mids))
    test[0::2] = ev
    test[1::2] = mids
    q = _offset(apex, prob.com, test)[:, None]
    res = evaluate_directions(
        test,
        choice.a,
        choice.b,
        sign=prob.sign,
        min_width=prob.min_width,
        max_width=prob.max_width,
        com=prob.com,
        tol=prob.tol,
        blockers=prob.blockers,
        queries=q,
        queries_only=True,
    )
    ok = res.query_free[:, 0]
    at = int(np.argmin(np.abs(test - choice.psi_rad)))
    if not ok[at]:
        return None
    i = at
    while i > 0 and ok[i - 1]:
        i -= 1
    j = at
    while j < len(test) - 1 and ok[j + 1]:
        j += 1
    a_lo, a_hi = float(test[i]), float(test[j])
    if a_hi - a_lo > 2 * _MARGIN_RAD:
        a_lo, a_hi = a_lo + _MARGIN_RAD, a_hi - _MARGIN_RAD
    return a_lo, a_hi


def accessibility_cones(
    prob: PairProblem, choice: AxisChoice, arcs_psi: tuple[tuple[float, float], ...]
) -> list[Cone]:
    """The cones through the points binding a perturbed optimum ``choice``."""
    a, b = choice.a, choice.b
    # the directions a jaw at a vertex contact can leave it by bound the cones too; then
    # only edges some line of the pair meets, and vertices on a jaw path, are events or
    # blockers along the pencil through an apex (see pair_solver)
    pair_arcs = leaving_vertex_contacts(prob, a, b, list(arcs_psi))
    arc = next(
        ((lo, hi) for lo, hi in pair_arcs if lo - 1e-12 <= choice.psi_rad <= hi + 1e-12), None
    )
    if arc is None:
        return []
    mask = relevant_vertices(prob.blockers.vertex, a, b, pair_arcs, sign=prob.sign)
    edges = relevant_edges(prob.blockers.edge_start, prob.blockers.edge_end, a, b, pair_arcs)
    prob = replace(prob, blockers=prob.blockers.subset(edges, mask))
    ends = [a.start, a.end, b.start, b.end]
    points = np.concatenate([prob.blockers.vertex, np.stack(ends)])
    c_pts = _offset(points, prob.com, choice.psi_rad)
    binding = np.flatnonzero(np.abs(c_pts - choice.c) <= 10.0 * prob.tol)
    apexes: list[FloatArray] = [points[i] for i in binding]
    if not apexes:
        apexes = [_contact_point(choice, prob.com)]
    cones: list[Cone] = []
    seen: set[tuple[float, float]] = set()
    for apex in apexes:
        key = (round(float(apex[0]), 12), round(float(apex[1]), 12))
        if key in seen:
            continue
        seen.add(key)
        others = points[np.hypot(*(points - apex).T) > prob.tol]
        run = _run(prob, choice, apex, others, arc)
        if run is None:
            continue
        shift = 0.0 if prob.sign > 0 else math.pi  # cones give the axis d = (q - p) / |q - p|
        lo = (run[0] + shift + math.pi) % (2.0 * math.pi) - math.pi
        cones.append(Cone(np.asarray(apex, dtype=np.float64), lo, lo + (run[1] - run[0])))
    return cones


def _contact_point(choice: AxisChoice, com: FloatArray) -> FloatArray:
    return point_on_piece(choice.a, choice.psi_rad, choice.c, com)
