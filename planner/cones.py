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
class _Tasks:
    """The pencils of lines to test, one per row k: through ``apex[k]``, around the optimum
    of item ``item[k]`` (direction ``psi[k]``) on contact pair ``row[k]``, within its
    friction arc ``arc[k]``. ``rel[k]`` holds the vectors from the apex to the points
    whose lines through it are events (NaN pads)."""

    item: npt.NDArray[np.int64]
    row: npt.NDArray[np.int64]
    psi: FloatArray  # (T,)
    apex: FloatArray  # (T, 2)
    arc: FloatArray  # (T, 2)
    rel: FloatArray  # (T, P, 2)


def _tasks(
    items: list[tuple[PairProblem, AxisChoice, tuple[tuple[float, float], ...]]],
    rel: Relevance,
    rows: list[int],
) -> _Tasks | None:
    """The pencils to test: one per point binding each optimum (see module docstring);
    ``rows[i]`` is item i's contact pair in ``rel`` (-1: none)."""
    item = np.array([i for i, r in enumerate(rows) if r >= 0], dtype=np.int64)
    if not len(item):
        return None
    pp, first = rel.pp, items[0][0]
    row = np.array([rows[i] for i in item.tolist()], dtype=np.int64)
    choices = [items[i][1] for i in item.tolist()]
    psi = np.array([ch.psi_rad for ch in choices])
    # the optimum's friction arc: the first that holds it
    lo, hi = take_rows(pp.arc_lo, row), take_rows(pp.arc_hi, row)
    holds = take_rows(pp.arc_ok, row) & (lo - 1e-12 <= psi[:, None]) & (psi[:, None] <= hi + 1e-12)
    k = np.argmax(holds, axis=1)
    arc = np.stack([lo[np.arange(len(k)), k], hi[np.arange(len(k)), k]], axis=1)
    # the points: the pair's relevant vertices (NaN pads), then its pieces' ends
    vertex = np.concatenate([first.blockers.vertex, np.full((1, 2), np.nan)])
    ends = np.array([[ch.a.start, ch.a.end, ch.b.start, ch.b.end] for ch in choices])
    points = np.concatenate([vertex.take(padded(rel.verts, row), axis=0), ends], axis=1)
    c = np.array([ch.c for ch in choices])
    with np.errstate(invalid="ignore"):
        binding = np.abs(_offset(points, first.com, psi[:, None]) - c[:, None]) <= 10.0 * first.tol
    local: list[int] = []
    apexes: list[FloatArray] = []
    for n in np.flatnonzero(holds.any(axis=1)).tolist():
        found = [points[n, m] for m in np.flatnonzero(binding[n]).tolist()]
        seen: set[tuple[float, float]] = set()
        for apex in found or [_contact_point(choices[n], first.com)]:
            key = (round(float(apex[0]), 12), round(float(apex[1]), 12))
            if key not in seen:
                seen.add(key)
                local.append(n)
                apexes.append(np.asarray(apex, dtype=np.float64))
    if not local:
        return None
    at = np.array(local, dtype=np.int64)
    apex = np.array(apexes).reshape(-1, 2)
    to_points = points.take(at, axis=0) - apex[:, None, :]
    with np.errstate(invalid="ignore"):
        far = np.hypot(to_points[..., 0], to_points[..., 1]) > first.tol
    rel_points = np.where(far[..., None], to_points, np.nan)
    return _Tasks(item[at], row[at], psi[at], apex, arc[at], rel_points)


def _test_directions(
    tasks: _Tasks,
    items: list[tuple[PairProblem, AxisChoice, tuple[tuple[float, float], ...]]],
    pp: PiecePairs,
) -> FloatArray:
    """Per task ``(T, L)``: the events along its pencil in its arc, sorted, with the
    midpoints between them interleaved (NaN pads the end)."""
    first = items[0][0]
    rows, apex = tasks.row, tasks.apex
    a, b = pp.a.take(rows), pp.b.take(rows)
    # opening-bound events through each apex, for the pairs whose bounds can bind
    opening = np.full((len(rows), 8), np.nan)
    binds = bounds_active(a, b, first.min_width, first.max_width)
    for col, w, rows_w in ((0, first.max_width, binds[0]), (4, first.min_width, binds[1])):
        active = np.flatnonzero(rows_w)
        if len(active):
            sub_a, sub_b, sign = a.take(active), b.take(active), pp.sign[rows][active]
            found = chord_directions(apex[active][:, None, :], sub_a, sub_b, sign, w)
            opening[active, col : col + 4] = found
    # the events along each pencil, one row per task (NaN pads the rows)
    lo, hi = tasks.arc[:, 0:1], tasks.arc[:, 1:2]
    with np.errstate(invalid="ignore"):
        through = np.arctan2(tasks.rel[..., 1], tasks.rel[..., 0])
        ev = np.concatenate([through, through + math.pi, opening], axis=1)
        ev = lo + (ev - lo) % (2.0 * math.pi)  # unwrap into the arc
        # the arc's own ends go in as they are: unwrapped, hi can round one ulp above
        # itself and drop out, and the run would then stop at the last event before it
        ev = np.where((ev >= lo) & (ev <= hi), ev, np.nan)
    ev = _merged(_unique_rows(np.concatenate([lo, hi, ev], axis=1)), tasks.psi[:, None])
    n_ev = int(np.isfinite(ev).sum(axis=1).max())
    ev = ev[:, :n_ev]
    out = np.empty((len(rows), 2 * n_ev - 1))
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
    if tasks is None:
        return out
    pp, verts, edges = rel.pp, rel.verts, rel.edges
    first = items[0][0]
    shared = Shared(first)
    test = _test_directions(tasks, items, pp)
    n_t, width = test.shape
    n_test = np.isfinite(test).sum(axis=1)
    at = np.argmin(np.where(np.isfinite(test), np.abs(test - tasks.psi[:, None]), np.inf), axis=1)
    task_rows, apex = tasks.row, tasks.apex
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
    for k, i in enumerate(tasks.item.tolist()):
        prob, choice, _ = items[i]
        run = _run(test[k], ok[k], choice.psi_rad)
        if run is None:
            continue
        shift = 0.0 if prob.sign > 0 else math.pi  # cones give the axis d = (q - p) / |q - p|
        lo = (run[0] + shift + math.pi) % (2.0 * math.pi) - math.pi
        out[i].append(Cone(apex[k].copy(), lo, lo + (run[1] - run[0])))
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
