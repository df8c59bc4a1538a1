"""The best grips of one feature pair: least phi and least delta, exact (docs/grip-model.md).

For each pair of contact pieces the candidate directions of ``planner.directions`` are
evaluated exactly with ``planner.lines``; the optimum over a finite candidate set that
contains the true optimum is the true optimum. The unconstrained problem (accessibility
ignored) is solved first with few candidates; only when its optimum is blocked is the
accessible optimum searched, with the vertices that can bound it added as points.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from planner.contact_rows import ContactRows, wedge_side_directions
from planner.directions import (
    onto_arcs,
    opening_delta_directions,
    opening_directions,
    point_pair_directions,
    relevant_edges,
    relevant_vertices,
    width_bounds_matter,
)
from planner.friction import PairAngles, friction_arcs
from planner.geometry import FloatArray, wrap_pi
from planner.lines import Blockers, BoolArray, ContactPiece, evaluate_directions
from planner.pockets import Pockets

__all__ = [
    "AxisChoice",
    "PairProblem",
    "PairSolution",
    "Unconstrained",
    "arcs_psi",
    "better_delta",
    "better_phi",
    "blocked_solution",
    "leaving_vertex_contacts",
    "solve_pair",
]

_BATCH = 2048

# Rounding slack where two arcs' ends meet: the ends are the same direction computed along
# two paths (a notch's side at p and at q, both the direction of the edge from p to q, say)
# and can cross by an ulp, which would leave no direction where one exists
_TOUCH_RAD = 1e-12


@dataclass(frozen=True, slots=True)
class AxisChoice:
    """One grip axis: force direction ``psi_rad`` at p and offset ``c`` from the com."""

    psi_rad: float
    c: float
    phi_rad: float
    a: ContactPiece
    b: ContactPiece

    @property
    def delta(self) -> float:
        return abs(self.c)


@dataclass(frozen=True, slots=True)
class PairProblem:
    """Everything fixed for one feature pair in one mode."""

    pieces_a: tuple[ContactPiece, ...]
    pieces_b: tuple[ContactPiece, ...]
    angles: PairAngles
    sign: int  # +1 squeeze, -1 expand
    min_width: float
    max_width: float
    com: FloatArray
    tol: float
    blockers: Blockers
    # the slice's pockets (None: not used): squeeze contact pairs they rule out are
    # skipped by the batched accessible search
    pockets: Pockets | None = None


@dataclass(frozen=True, slots=True)
class PairSolution:
    best_phi: AxisChoice | None
    best_delta: AxisChoice | None
    phi_perturbed: bool
    delta_perturbed: bool
    reason: str | None
    arcs_psi: tuple[tuple[float, float], ...]


def arcs_psi(angles: PairAngles) -> list[tuple[float, float]]:
    return [(angles.nu_a + lo, angles.nu_a + hi) for lo, hi in friction_arcs(angles)]


def _candidates(
    prob: PairProblem,
    a: ContactPiece,
    b: ContactPiece,
    arcs: list[tuple[float, float]],
    extra_points: FloatArray | None,
    with_width: bool,
) -> FloatArray:
    pts = [a.start, b.start, prob.com]
    if not a.is_point:
        pts.append(a.end)
    if not b.is_point:
        pts.append(b.end)
    points = np.stack(pts)
    if extra_points is not None and len(extra_points):
        points = np.concatenate([points, extra_points])
    psi = [np.array([lo for lo, _ in arcs] + [hi for _, hi in arcs])]
    psi.append(np.array([prob.angles.nu_a + prob.angles.gamma]))
    psi.append(point_pair_directions(points))
    if extra_points is not None:  # the accessible search: the corner wedges' sides too
        sides = wedge_side_directions(ContactRows.stack([a]), ContactRows.stack([b]))[0]
        psi.append(sides[np.isfinite(sides)])
    if with_width and width_bounds_matter(a, b, prob.min_width, prob.max_width):
        for w in (prob.max_width, prob.min_width):
            psi.append(opening_directions(points, a, b, sign=prob.sign, width=w))
            psi.append(opening_delta_directions(arcs, a, b, prob.com, sign=prob.sign, width=w))
    all_psi = np.concatenate(psi)
    theta = wrap_pi(all_psi - prob.angles.nu_a)
    lo = np.array([[x - prob.angles.nu_a for x, _ in arcs]])
    hi = np.array([[y - prob.angles.nu_a for _, y in arcs]])
    theta = onto_arcs(theta[None, :], lo, hi, np.ones(lo.shape, dtype=bool))[0]
    theta = theta[np.isfinite(theta)]
    return np.asarray(np.unique(theta) + prob.angles.nu_a)


def _evaluate(
    prob: PairProblem,
    a: ContactPiece,
    b: ContactPiece,
    psi: FloatArray,
    *,
    accessible: bool,
    with_width: bool,
) -> tuple[BoolArray, FloatArray]:
    """``(ok, c_best)`` per direction, in batches that bound memory."""
    ok = np.zeros(len(psi), dtype=bool)
    c_best = np.full(len(psi), np.nan)
    for start in range(0, len(psi), _BATCH):
        chunk = slice(start, start + _BATCH)
        ev = evaluate_directions(
            psi[chunk],
            a,
            b,
            sign=prob.sign,
            min_width=prob.min_width if with_width else 0.0,
            max_width=prob.max_width if with_width else math.inf,
            com=prob.com,
            tol=prob.tol,
            blockers=prob.blockers if accessible else None,
        )
        ok[chunk] = ev.ok
        c_best[chunk] = ev.c_best
    return ok, c_best


def _choose(
    prob: PairProblem,
    a: ContactPiece,
    b: ContactPiece,
    psi: FloatArray,
    ok: BoolArray,
    c_best: FloatArray,
    phi: FloatArray,
) -> tuple[AxisChoice | None, AxisChoice | None]:
    idx = np.flatnonzero(ok)
    if not len(idx):
        return None, None
    delta = np.abs(c_best[idx])
    # lexicographic with slack: ties in the first key are broken by the second
    i_phi = idx[np.lexsort((delta, np.round(phi[idx] / 1e-12)))[0]]
    i_del = idx[np.lexsort((phi[idx], np.round(delta / max(prob.tol, 1e-300))))[0]]
    return (
        AxisChoice(float(psi[i_phi]), float(c_best[i_phi]), float(phi[i_phi]), a, b),
        AxisChoice(float(psi[i_del]), float(c_best[i_del]), float(phi[i_del]), a, b),
    )


def _best(
    prob: PairProblem,
    a: ContactPiece,
    b: ContactPiece,
    psi: FloatArray,
    *,
    accessible: bool,
    with_width: bool,
) -> tuple[AxisChoice | None, AxisChoice | None]:
    """Least-phi and least-delta axes among the candidate directions (None if none valid).

    With accessibility the candidates are visited best-first: by phi for the friction
    optimum, then by a lower bound on delta (the unconstrained offset nearest the com)
    for the torque optimum; a candidate that cannot beat the best found is never
    evaluated. Without accessibility all candidates are cheap and evaluated at once.
    """
    phi = np.abs(wrap_pi(psi - prob.angles.nu_a) - prob.angles.gamma)
    ok0, c0 = _evaluate(prob, a, b, psi, accessible=False, with_width=with_width)
    if not accessible:
        return _choose(prob, a, b, psi, ok0, c0, phi)
    ok = np.zeros(len(psi), dtype=bool)
    c_best = np.full(len(psi), np.nan)
    done = ~ok0  # unconstrained-invalid directions are invalid
    lower = np.where(ok0, np.abs(c0), np.inf)

    def visit(order: npt.NDArray[np.int64], bound: Callable[[int], bool]) -> None:
        size = 16
        pos = 0
        while pos < len(order):
            take = [i for i in order[pos : pos + size] if not done[i]]
            pos += size
            size = min(size * 4, _BATCH)
            if take and not bound(take[0]):
                return
            if not take:
                continue
            sel = np.asarray(take)
            o, c = _evaluate(prob, a, b, psi[sel], accessible=True, with_width=with_width)
            ok[sel], c_best[sel], done[sel] = o, c, True

    def phi_bound(i: int) -> bool:
        bp, _ = _choose(prob, a, b, psi, ok, c_best, phi)
        return bp is None or phi[i] <= bp.phi_rad + 1e-12

    def delta_bound(i: int) -> bool:
        _, bd = _choose(prob, a, b, psi, ok, c_best, phi)
        return bd is None or lower[i] <= bd.delta + prob.tol

    visit(np.argsort(phi, kind="stable"), phi_bound)
    visit(np.argsort(lower, kind="stable"), delta_bound)
    return _choose(prob, a, b, psi, ok, c_best, phi)


def better_phi(old: AxisChoice | None, new: AxisChoice) -> AxisChoice:
    if old is None:
        return new
    if new.phi_rad < old.phi_rad - 1e-12:
        return new
    if abs(new.phi_rad - old.phi_rad) <= 1e-12 and new.delta < old.delta:
        return new
    return old


def better_delta(old: AxisChoice | None, new: AxisChoice, tol: float) -> AxisChoice:
    if old is None:
        return new
    if new.delta < old.delta - tol:
        return new
    if abs(new.delta - old.delta) <= tol and new.phi_rad < old.phi_rad:
        return new
    return old


def _accessible(prob: PairProblem, choice: AxisChoice) -> bool:
    ev = evaluate_directions(
        np.array([choice.psi_rad]),
        choice.a,
        choice.b,
        sign=prob.sign,
        min_width=prob.min_width,
        max_width=prob.max_width,
        com=prob.com,
        tol=prob.tol,
        blockers=prob.blockers,
        queries=np.array([[choice.c]]),
        queries_only=True,
    )
    return bool(ev.query_free[0, 0])


def _intersect_arc(
    arcs: list[tuple[float, float]], start: float, width: float
) -> list[tuple[float, float]]:
    """The parts of the arcs ``[(lo, hi)]`` inside the circular arc ``[start, start+width]``,
    closed: where they only touch within rounding (``_TOUCH_RAD``), the one direction."""
    out = []
    for lo, hi in arcs:
        for k in range(-2, 3):
            s0 = start + 2.0 * math.pi * k
            a, b = max(lo, s0), min(hi, s0 + width)
            if b >= a - _TOUCH_RAD:
                out.append((a, max(a, b)))
    return out


def leaving_vertex_contacts(
    prob: PairProblem, a: ContactPiece, b: ContactPiece, arcs: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    """The arcs where a jaw at a vertex contact leaves it through the notch, not material.

    At a reflex vertex the material fills more than a half-plane: a jaw path leaving the
    contact into the material wedge is blocked at once. The path leaves p along ``-f`` and
    q along ``+f`` in both modes; touching the notch's sides is allowed (closed arcs).
    """
    for piece, turn in ((a, math.pi), (b, 0.0)):
        if piece.is_point and arcs:
            v = piece.vertices[0]
            notch_start = float(prob.blockers.wedge_start_rad[v] + prob.blockers.wedge_width_rad[v])
            notch_width = 2.0 * math.pi - float(prob.blockers.wedge_width_rad[v])
            arcs = _intersect_arc(arcs, notch_start + turn, notch_width)
    return arcs


def _search(
    prob: PairProblem, arcs: list[tuple[float, float]], *, accessible: bool, with_width: bool
) -> tuple[AxisChoice | None, AxisChoice | None]:
    best_phi: AxisChoice | None = None
    best_delta: AxisChoice | None = None
    for a in prob.pieces_a:
        for b in prob.pieces_b:
            extra = None
            pair_arcs = arcs
            if accessible:
                pair_arcs = leaving_vertex_contacts(prob, a, b, arcs)
                if not pair_arcs:
                    continue
                mask = relevant_vertices(prob.blockers.vertex, a, b, pair_arcs, sign=prob.sign)
                extra = prob.blockers.vertex[mask]
            psi = _candidates(prob, a, b, pair_arcs, extra, with_width)
            local = prob
            if accessible:
                # only edges some line of this pair meets, and only vertices on a jaw path,
                # can block: evaluate against those alone
                edges = relevant_edges(
                    prob.blockers.edge_start, prob.blockers.edge_end, a, b, pair_arcs
                )
                local = replace(prob, blockers=prob.blockers.subset(edges, mask))
            bp, bd = _best(local, a, b, psi, accessible=accessible, with_width=with_width)
            if bp is not None:
                best_phi = better_phi(best_phi, bp)
            if bd is not None:
                best_delta = better_delta(best_delta, bd, prob.tol)
    return best_phi, best_delta


@dataclass(frozen=True, slots=True)
class Unconstrained:
    """The unconstrained optima of a pair and whether each is accessible, when known."""

    best_phi: AxisChoice
    best_delta: AxisChoice
    phi_ok: bool
    delta_ok: bool


def solve_pair(prob: PairProblem, known: Unconstrained | None = None) -> PairSolution:
    """Best-phi and best-delta grips of the pair, with perturbation flags and a reason.

    ``known`` carries the unconstrained optima when they were already computed.
    """
    arcs = arcs_psi(prob.angles)
    arcs_t = tuple(arcs)
    if not prob.pieces_a or not prob.pieces_b:
        return PairSolution(None, None, False, False, "epsilon", arcs_t)
    if known is not None:
        free_phi, free_delta = known.best_phi, known.best_delta
        phi_ok, delta_ok = known.phi_ok, known.delta_ok
    else:
        found_phi, found_delta = _search(prob, arcs, accessible=False, with_width=True)
        if found_phi is None or found_delta is None:
            any_phi, _ = _search(prob, arcs, accessible=False, with_width=False)
            reason = "opening" if any_phi is not None else "friction"
            return PairSolution(None, None, False, False, reason, arcs_t)
        free_phi, free_delta = found_phi, found_delta
        phi_ok = _accessible(prob, free_phi)
        delta_ok = _accessible(prob, free_delta)
    if phi_ok and delta_ok:
        return PairSolution(free_phi, free_delta, False, False, None, arcs_t)
    acc_phi, acc_delta = _search(prob, arcs, accessible=True, with_width=True)
    return blocked_solution(
        Unconstrained(free_phi, free_delta, phi_ok, delta_ok), acc_phi, acc_delta, arcs_t
    )


def blocked_solution(
    free: Unconstrained,
    acc_phi: AxisChoice | None,
    acc_delta: AxisChoice | None,
    arcs: tuple[tuple[float, float], ...],
) -> PairSolution:
    """The pair's solution from its unconstrained optima and its accessible search."""
    if acc_phi is None or acc_delta is None:
        return PairSolution(None, None, False, False, "accessibility", arcs)
    return PairSolution(
        free.best_phi if free.phi_ok else acc_phi,
        free.best_delta if free.delta_ok else acc_delta,
        not free.phi_ok,
        not free.delta_ok,
        None,
        arcs,
    )
