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
import numpy.typing as npt

from planner.access_batch import Shared, evaluate_pairs
from planner.contact_pairs import PiecePairs, Relevance, padded, relevance
from planner.directions import bounds_active
from planner.geometry import FloatArray, take_rows
from planner.grip_geometry import point_on_piece
from planner.opening import chord_directions
from planner.pair_solver import AxisChoice, PairProblem

__all__ = ["Cone", "accessibility_cones", "cones_of"]

# Reported ranges are pulled in by this much so that rounding never puts an end outside.
_MARGIN_RAD = 1e-9
# events this close to the optimum are the optimum's own line, up to rounding
_SAME_RAD = 1e-12


@dataclass(frozen=True, slots=True)
class Cone:
    """Apex ``(2,)`` and the range of axis directions ``d`` (radians, ccw from +x)."""

    apex: FloatArray
    theta_min_rad: float
    theta_max_rad: float


def _offset(points: FloatArray, com: FloatArray, psi: FloatArray | float) -> FloatArray:
    """Offsets from the com of lines through ``points`` ``(..., 2)`` with direction ``psi``
    (broadcast against the points' leading shape)."""
    rel = np.asarray(points) - com
    return np.asarray(-np.sin(psi) * rel[..., 0] + np.cos(psi) * rel[..., 1])


@dataclass(frozen=True, slots=True)
class _Task:
    """One pencil of lines: through ``apex``, around the optimum ``item`` of ``pp`` row."""

    item: int
    row: int
    apex: FloatArray
    others: FloatArray  # (n, 2): the points whose lines through the apex are events
    arc: tuple[float, float]


def _tasks(
    items: list[tuple[PairProblem, AxisChoice, tuple[tuple[float, float], ...]]],
    rel: Relevance,
    rows: list[int],
) -> list[_Task]:
    """The pencils to test: one per point binding each optimum (see module docstring);
    ``rows[i]`` is item i's contact pair in ``rel`` (-1: none)."""
    pp, verts = rel.pp, rel.verts
    tasks: list[_Task] = []
    for i, row in enumerate(rows):
        if row < 0:
            continue
        prob, choice, _ = items[i]
        arcs = [
            (float(lo), float(hi))
            for lo, hi, ok in zip(pp.arc_lo[row], pp.arc_hi[row], pp.arc_ok[row], strict=True)
            if ok
        ]
        arc = next(
            ((lo, hi) for lo, hi in arcs if lo - 1e-12 <= choice.psi_rad <= hi + 1e-12), None
        )
        if arc is None:
            continue
        a, b = choice.a, choice.b
        points = np.concatenate(
            [prob.blockers.vertex[verts[row]], np.stack([a.start, a.end, b.start, b.end])]
        )
        c_pts = _offset(points, prob.com, choice.psi_rad)
        binding = np.flatnonzero(np.abs(c_pts - choice.c) <= 10.0 * prob.tol)
        apexes = [points[k] for k in binding] or [_contact_point(choice, prob.com)]
        seen: set[tuple[float, float]] = set()
        for apex in apexes:
            key = (round(float(apex[0]), 12), round(float(apex[1]), 12))
            if key in seen:
                continue
            seen.add(key)
            others = points[np.hypot(*(points - apex).T) > prob.tol]
            tasks.append(_Task(i, row, np.asarray(apex, dtype=np.float64), others, arc))
    return tasks


def _test_directions(
    tasks: list[_Task],
    items: list[tuple[PairProblem, AxisChoice, tuple[tuple[float, float], ...]]],
    pp: PiecePairs,
) -> FloatArray:
    """Per task ``(T, L)``: the events along its pencil in its arc, sorted, with the
    midpoints between them interleaved (NaN pads the end)."""
    first = items[0][0]
    rows = np.array([t.row for t in tasks], dtype=np.int64)
    a, b = pp.a.take(rows), pp.b.take(rows)
    apex = np.array([t.apex for t in tasks]).reshape(-1, 2)
    # opening-bound events through each apex, for the pairs whose bounds can bind
    opening = np.full((len(tasks), 8), np.nan)
    binds = bounds_active(a, b, first.min_width, first.max_width)
    for col, w, rows_w in ((0, first.max_width, binds[0]), (4, first.min_width, binds[1])):
        active = np.flatnonzero(rows_w)
        if len(active):
            sub_a, sub_b, sign = a.take(active), b.take(active), pp.sign[rows][active]
            found = chord_directions(apex[active][:, None, :], sub_a, sub_b, sign, w)
            opening[active, col : col + 4] = found
    # the events along each pencil, one row per task (NaN pads the rows)
    n_pts = max(len(t.others) for t in tasks)
    rel = np.full((len(tasks), n_pts, 2), np.nan)
    for k, t in enumerate(tasks):
        rel[k, : len(t.others)] = t.others - t.apex
    through = np.arctan2(rel[..., 1], rel[..., 0])
    lo = np.array([t.arc[0] for t in tasks])[:, None]
    hi = np.array([t.arc[1] for t in tasks])[:, None]
    with np.errstate(invalid="ignore"):
        ev = np.concatenate([through, through + math.pi, opening], axis=1)
        ev = lo + (ev - lo) % (2.0 * math.pi)  # unwrap into the arc
        # the arc's own ends go in as they are: unwrapped, hi can round one ulp above
        # itself and drop out, and the run would then stop at the last event before it
        ev = np.where((ev >= lo) & (ev <= hi), ev, np.nan)
    psi = np.array([items[t.item][1].psi_rad for t in tasks])[:, None]
    ev = _merged(_unique_rows(np.concatenate([lo, hi, ev], axis=1)), psi)
    n_ev = int(np.isfinite(ev).sum(axis=1).max())
    ev = ev[:, :n_ev]
    out = np.empty((len(tasks), 2 * n_ev - 1))
    out[:, 0::2] = ev
    out[:, 1::2] = 0.5 * (ev[:, 1:] + ev[:, :-1])
    return out


def _unique_rows(values: FloatArray) -> FloatArray:
    """Each row's distinct values, sorted, NaN after them (``np.unique`` per row)."""
    out = np.sort(values, axis=1)
    out[:, 1:][out[:, 1:] == out[:, :-1]] = np.nan
    return np.sort(out, axis=1)


def _merged(events: FloatArray, psi: FloatArray) -> FloatArray:
    """Rows of sorted ``events`` (NaN after them) with ``psi`` ``(T, 1)`` in place of those
    within ``_SAME_RAD`` of it.

    The optimum often lies on an event (the line through the apex and a second binding
    point), which then comes twice, as the optimum and as that line, a few ulps apart;
    validity at the copy is decided by rounding, and an invalid copy would end the run at
    the optimum although it goes on beyond."""
    with np.errstate(invalid="ignore"):
        far = np.where(np.abs(events - psi) > _SAME_RAD, events, np.nan)
    return np.sort(np.concatenate([far, psi], axis=1), axis=1)


def cones_of(
    items: list[tuple[PairProblem, AxisChoice, tuple[tuple[float, float], ...]]],
    known: tuple[Relevance, list[int]] | None = None,
) -> list[list[Cone]]:
    """The cones of every perturbed optimum ``(problem, choice, friction arcs)``; all
    problems share their blockers, com, tolerance and opening bounds.

    ``known``: the accessible search's ``Relevance`` and each item's problem index in it,
    so that its contact pairs and relevant blockers are not worked out again.
    """
    out: list[list[Cone]] = [[] for _ in items]
    if known is None:
        probs = [replace(prob, pieces_a=(ch.a,), pieces_b=(ch.b,)) for prob, ch, _ in items]
        rel = relevance(probs)
        owners = list(range(len(items)))
    else:
        rel, owners = known
    found = [rel.row_of(j, choice) for j, (_, choice, _) in zip(owners, items, strict=True)]
    rows = [-1 if r is None else r for r in found]
    tasks = _tasks(items, rel, rows)
    if not tasks:
        return out
    pp, verts, edges = rel.pp, rel.verts, rel.edges
    first = items[0][0]
    shared = Shared(first)
    test = _test_directions(tasks, items, pp)
    n_t, width = test.shape
    n_test = np.isfinite(test).sum(axis=1)
    psi_opt = np.array([items[t.item][1].psi_rad for t in tasks])
    at = np.argmin(np.where(np.isfinite(test), np.abs(test - psi_opt[:, None]), np.inf), axis=1)
    task_rows = np.array([t.row for t in tasks], dtype=np.int64)
    apex = np.array([t.apex for t in tasks]).reshape(-1, 2)
    e_idx, v_idx = padded(edges, task_rows), padded(verts, task_rows)
    ok = np.zeros((n_t, width), dtype=bool)
    tested = np.zeros((n_t, width), dtype=bool)
    cols = np.arange(width)
    # only the run of valid directions around the optimum matters: test outwards from it
    # in growing windows until an invalid direction (or the arc's end) closes each side
    active = np.ones(n_t, dtype=bool)
    reach = 1
    while active.any():
        lo = np.maximum(at - reach, 0)
        hi = np.minimum(at + reach, n_test - 1)
        want = active[:, None] & (cols >= lo[:, None]) & (cols <= hi[:, None]) & ~tested
        ti, col = np.nonzero(want)
        step = max(1, 1_500_000 // (1 + e_idx.shape[1] + v_idx.shape[1]))
        for s in range(0, len(ti), step):
            t_s, c_s = ti[s : s + step], col[s : s + step]
            psi = test[t_s, c_s]
            blockers = first.blockers.for_rows(
                take_rows(e_idx, t_s), take_rows(v_idx, t_s), origin=first.com
            )
            apex_c = _offset(apex[t_s], first.com, psi)[:, None]
            res = evaluate_pairs(shared, pp, task_rows[t_s], psi, blockers, apex_c)
            ok[t_s, c_s] = res.query_free[:, 0]
        tested |= want
        # a side stays open while the run fills the window up to an untested direction
        valid_before = np.concatenate([np.zeros((n_t, 1), dtype=np.int64), np.cumsum(ok, 1)], 1)
        rows_t = np.arange(n_t)
        left_full = valid_before[rows_t, at + 1] - valid_before[rows_t, lo] == at - lo + 1
        right_full = valid_before[rows_t, hi + 1] - valid_before[rows_t, at] == hi - at + 1
        active &= ok[rows_t, at] & ((left_full & (lo > 0)) | (right_full & (hi < n_test - 1)))
        reach *= 2
    for k, t in enumerate(tasks):
        prob, choice, _ = items[t.item]
        run = _run(test[k], ok[k], choice.psi_rad)
        if run is None:
            continue
        shift = 0.0 if prob.sign > 0 else math.pi  # cones give the axis d = (q - p) / |q - p|
        lo = (run[0] + shift + math.pi) % (2.0 * math.pi) - math.pi
        out[t.item].append(Cone(t.apex, lo, lo + (run[1] - run[0])))
    return out


def _run(test: FloatArray, ok: npt.NDArray[np.bool_], psi: float) -> tuple[float, float] | None:
    """The run of valid directions around ``psi`` from the tests (events interleaved with
    the midpoints between them), pulled in by the margin."""
    n = int(np.isfinite(test).sum())
    at = int(np.argmin(np.abs(test[:n] - psi)))
    if not ok[at]:
        return None
    i = at
    while i > 0 and ok[i - 1]:
        i -= 1
    j = at
    while j < n - 1 and ok[j + 1]:
        j += 1
    # events sit at even places, midpoints at odd ones; validity is the same all along the
    # open stretch between two events, so a run ending at a midpoint reaches on to the
    # next event (excluded: rounding can put a closed end's own test just outside)
    a_lo = float(test[i - 1] if i % 2 else test[i])
    a_hi = float(test[j + 1] if j % 2 else test[j])
    if a_hi - a_lo > 2 * _MARGIN_RAD:
        a_lo, a_hi = a_lo + _MARGIN_RAD, a_hi - _MARGIN_RAD
    return a_lo, a_hi


def accessibility_cones(
    prob: PairProblem, choice: AxisChoice, arcs_psi: tuple[tuple[float, float], ...]
) -> list[Cone]:
    """The cones through the points binding a perturbed optimum ``choice``."""
    return cones_of([(prob, choice, arcs_psi)])[0]


def _contact_point(choice: AxisChoice, com: FloatArray) -> FloatArray:
    return point_on_piece(choice.a, choice.psi_rad, choice.c, com)
