"""The planner's independent truth: exhaustive search over grip axes (docs/grip-model.md).

For every pair of contact features passing the friction test, the search tries axis
directions densely across the pair's friction range and, per direction, every offset where
the axis changes combinatorially (through any vertex, contact-region endpoint, the com,
where the opening limits bind) plus one offset inside every interval between them. It adds
the axes through every two such special points, refines the best direction found by
bisection towards the balanced axis (phi) and by zooming (delta), and re-checks each answer
with :func:`oracle_model.check_grip`. Results are therefore valid grips, so their values are
upper bounds of the true optima, and equal to them whenever the optimum lies on one of the
special axes (which the paper's construction says it does).

Only meant for small slices (a dozen or two vertices); nothing here imports ``planner``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from oracle_lines import LineEvaluator
from oracle_model import (
    ANG_TOL,
    REL_TOL,
    Feature,
    Measures,
    OracleParams,
    SliceModel,
    build_model,
    check_grip,
    measures,
    pair_angles,
    wrap,
)

__all__ = [
    "ANG_TOL", "REL_TOL", "Feature", "Grip", "Measures", "OracleParams", "PairTruth",
    "SliceModel", "build_model", "check_grip", "measures", "pair_angles", "search", "wrap",
]

GRID = 96          # directions per friction interval
BISECT_STEPS = 44  # halvings of the phi gap
ZOOM_ROUNDS = 3    # delta refinement rounds around the best direction


@dataclass(frozen=True, slots=True)
class Grip:
    p: tuple[float, float]
    q: tuple[float, float]
    m: Measures


@dataclass(frozen=True)
class PairTruth:
    """What the oracle found on one unordered pair in one mode (a.index < b.index)."""

    a: Feature
    b: Feature
    mode: str
    beta_rad: float
    gamma_rad: float
    best_phi: Grip | None      # least phi, ties least delta
    best_delta: Grip | None    # least delta, ties least phi
    free_phi: tuple[float, float] | None    # (phi, delta) ignoring accessibility
    free_delta: tuple[float, float] | None  # (delta, phi) ignoring accessibility


@dataclass
class _Pair:
    a: Feature
    b: Feature
    beta: float
    gamma: float
    intervals: list[tuple[float, float]]
    special: np.ndarray
    cand: list[tuple[np.ndarray, ...]]


def friction_intervals(ha: float, hb: float, beta: float) -> list[tuple[float, float]]:
    """Force directions relative to a's normal within both cones (arcs, radians)."""
    out = []
    for k in (-1, 0, 1):
        lo = max(-ha, beta - hb + 2 * math.pi * k)
        hi = min(ha, beta + hb + 2 * math.pi * k)
        if lo <= hi + ANG_TOL:
            out.append((lo, max(lo, hi)))
    return out


def _region_ends(model: SliceModel, f: Feature, eps: float) -> list[np.ndarray]:
    """Endpoints of the parts of ``f`` at least ``eps`` from every corner."""
    s, e = np.asarray(f.start), np.asarray(f.end)
    if f.kind == "reflex":
        return [s]
    u = e - s
    length = float(np.linalg.norm(u))
    u = u / length
    cuts = [(0.0, 0.0)]
    for k in model.corners:
        along = float((k - s) @ u)
        h2 = float(np.sum((k - s) ** 2)) - along**2
        if eps > 0 and h2 < eps**2:
            r = math.sqrt(eps**2 - h2)
            cuts.append((along - r, along + r))
    cuts.sort()
    ends: list[float] = []
    pos = 0.0
    for lo, hi in cuts:
        if lo > pos:
            ends += [pos, min(lo, length)]
        pos = max(pos, hi)
        if pos >= length:
            break
    if pos < length:
        ends += [pos, length]
    return [s + t * u for t in ends if 0.0 <= t <= length]


def _circle_points(centre: np.ndarray, radius: float, f: Feature) -> list[np.ndarray]:
    if f.kind == "reflex" or not math.isfinite(radius) or radius <= 0:
        return []
    s, e = np.asarray(f.start), np.asarray(f.end)
    u = e - s
    a = float(u @ u)
    b = float(2 * u @ (s - centre))
    cc = float((s - centre) @ (s - centre)) - radius**2
    disc = b * b - 4 * a * cc
    if disc < 0:
        return []
    roots = [(-b - math.sqrt(disc)) / (2 * a), (-b + math.sqrt(disc)) / (2 * a)]
    return [s + t * u for t in roots if 0.0 <= t <= 1.0]


class _Search:
    def __init__(self, model: SliceModel, params: OracleParams, mode: str) -> None:
        self.model, self.params, self.mode = model, params, mode
        self.ev = LineEvaluator(model, params)
        alpha = params.alpha_rad
        feats = model.features
        ends = [_region_ends(model, f, params.epsilon) for f in feats]
        self.pairs: list[_Pair] = []
        for i, fa in enumerate(feats):
            for fb in feats[i + 1:]:
                beta, gamma = pair_angles(fa, fb, alpha)
                ha, hb = fa.half_angle(alpha), fb.half_angle(alpha)
                if abs(beta) > ha + hb + ANG_TOL:
                    continue
                pts = [*ends[fa.index], *ends[fb.index], model.com, *model.vertices]
                for w in (params.max_opening, params.min_opening):
                    for x in ends[fa.index]:
                        pts += _circle_points(x, w, fb)
                    for x in ends[fb.index]:
                        pts += _circle_points(x, w, fa)
                self.pairs.append(_Pair(fa, fb, beta, gamma,
                                        friction_intervals(ha, hb, beta), np.array(pts), []))

    # -- candidate axes ---------------------------------------------------------------
    def theta_lines(self, pr: _Pair, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Axes at the given relative force directions: every breakpoint and midpoint."""
        ang = pr.a.normal_rad + thetas
        f = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        n_f = np.stack([-f[:, 1], f[:, 0]], axis=1)
        cs = n_f @ pr.special.T                                    # (T, S)
        ranges = []
        for feat in (pr.a, pr.b):
            ps = n_f @ np.asarray(feat.start)
            pe = n_f @ np.asarray(feat.end)
            ranges.append((np.minimum(ps, pe), np.maximum(ps, pe)))
        c_lo = np.maximum(ranges[0][0], ranges[1][0])[:, None]
        c_hi = np.minimum(ranges[0][1], ranges[1][1])[:, None]
        extra = self._width_offsets(pr, f, n_f, c_lo[:, 0], c_hi[:, 0])
        cs = np.concatenate([cs, extra, c_lo, c_hi], axis=1)
        tol = self.model.tol
        cs = np.where((cs >= c_lo - tol) & (cs <= c_hi + tol), cs, np.nan)
        cs.sort(axis=1)
        mids = 0.5 * (cs[:, 1:] + cs[:, :-1])
        allc = np.concatenate([cs, mids], axis=1)
        rows, cols = np.nonzero(np.isfinite(allc))
        return f[rows], allc[rows, cols]

    def _width_offsets(self, pr: _Pair, f: np.ndarray, n_f: np.ndarray, c_lo: np.ndarray,
                       c_hi: np.ndarray) -> np.ndarray:
        """Offsets where the opening |q - p| reaches max_opening or min_opening."""
        out = np.full((len(f), 2), np.nan)
        if pr.a.kind == "reflex" and pr.b.kind == "reflex":
            return out
        d = f if self.mode == "squeeze" else -f
        ws = []
        for c in (c_lo, c_hi):
            p, _ = self.ev.contact(np.full(len(f), pr.a.index), n_f, c)
            q, _ = self.ev.contact(np.full(len(f), pr.b.index), n_f, c)
            ws.append(np.sum(d * (q - p), axis=1))
        slope = ws[1] - ws[0]
        for k, w in enumerate((self.params.max_opening, self.params.min_opening)):
            if math.isfinite(w) and w > 0:
                with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                    t = (w - ws[0]) / slope
                    c = c_lo + t * (c_hi - c_lo)
                out[:, k] = np.where((t >= 0) & (t <= 1), c, np.nan)
        return out

    def grid_thetas(self, pr: _Pair) -> np.ndarray:
        ts = [pr.gamma]
        for lo, hi in pr.intervals:
            ts.extend(np.linspace(lo, hi, GRID))
        if pr.a.kind == "edge" and pr.b.kind == "edge" and abs(pr.beta) <= ANG_TOL:
            # Parallel edges: the opening depends on the direction only.
            sep = abs(float((np.asarray(pr.b.start) - np.asarray(pr.a.start)) @ pr.a.normal))
            for w in (self.params.max_opening, self.params.min_opening):
                if math.isfinite(w) and w > sep > 0:
                    t = math.acos(sep / w)
                    ts += [t, -t]
        return np.array(ts)

    def point_pair_lines(self, pr: _Pair) -> tuple[np.ndarray, np.ndarray]:
        sp = pr.special
        i, j = np.triu_indices(len(sp), 1)
        v = sp[j] - sp[i]
        n = np.linalg.norm(v, axis=1)
        keep = n > 10 * self.model.tol
        i, v, n = i[keep], v[keep], n[keep]
        f = np.concatenate([v / n[:, None], -v / n[:, None]])
        base = np.concatenate([sp[i], sp[i]])
        c = -f[:, 1] * base[:, 0] + f[:, 0] * base[:, 1]
        return f, c

    # -- evaluation ---------------------------------------------------------------------
    def run_batch(self, batch: list[tuple[int, np.ndarray, np.ndarray]]) -> None:
        """Evaluate lines of several pairs at once and store valid candidates."""
        batch = [item for item in batch if len(item[2])]
        if not batch:
            return
        pid = np.concatenate([np.full(len(c), k, dtype=int) for k, _, c in batch])
        f = np.concatenate([f for _, f, _ in batch])
        c = np.concatenate([c for _, _, c in batch])
        ia = np.array([pr.a.index for pr in self.pairs], dtype=int)[pid]
        ib = np.array([pr.b.index for pr in self.pairs], dtype=int)[pid]
        ok, free, p, q = self.ev.evaluate(ia, ib, f, c, self.mode)
        keep = free
        pid, f, c, ok, p, q = pid[keep], f[keep], c[keep], ok[keep], p[keep], q[keep]
        com = self.model.com
        delta = np.abs(-f[:, 1] * com[0] + f[:, 0] * com[1] - c)
        for k in np.unique(pid):
            pr = self.pairs[k]
            sel = pid == k
            ang = np.arctan2(f[sel, 1], f[sel, 0]) - pr.a.normal_rad
            rel = np.remainder(ang + math.pi, 2 * math.pi) - math.pi
            phi = np.abs(np.remainder(rel - pr.gamma + math.pi, 2 * math.pi) - math.pi)
            pr.cand.append((phi, delta[sel], ok[sel], p[sel], q[sel], rel))

    def candidates(self, k: int) -> tuple[np.ndarray, ...]:
        cand = self.pairs[k].cand
        if not cand:
            return tuple(np.zeros((0,)) for _ in range(6))
        return tuple(np.concatenate([x[i] for x in cand]) for i in range(6))

    def feasible_thetas(self, items: list[tuple[int, np.ndarray]]) -> dict[int, np.ndarray]:
        """For each (pair, thetas): which thetas admit a valid axis (and store them)."""
        batch = []
        rows = []
        for k, ts in items:
            f, c = self.theta_lines(self.pairs[k], ts)
            batch.append((k, f, c))
            ang = np.arctan2(f[:, 1], f[:, 0])
            rows.append(ang)
        before = {k: len(self.pairs[k].cand) for k, _ in items}
        self.run_batch(batch)
        out: dict[int, np.ndarray] = {}
        for k, ts in items:
            new = self.pairs[k].cand[before[k]:]
            feas = np.zeros(len(ts), bool)
            for _phi, _, ok, _, _, rel in new:
                for j, t in enumerate(ts):
                    feas[j] |= bool(np.any(ok & (np.abs(rel - wrap(t)) < 1e-12)))
            out[k] = feas
        return out


def _best(phi: np.ndarray, delta: np.ndarray, mask: np.ndarray, by_phi: bool,
          diag: float) -> list[int]:
    idx = np.nonzero(mask)[0]
    if len(idx) == 0:
        return []
    a, b = (phi, delta / diag) if by_phi else (delta / diag, phi)
    order = np.lexsort((b[idx], np.round(a[idx], 12)))
    return list(idx[order][:400])


def search(model: SliceModel, params: Any, mode: str) -> dict[tuple[int, int], PairTruth]:
    """Best grips of every pair passing the friction test, keyed by (a.index, b.index)."""
    prm = OracleParams.of(params)
    s = _Search(model, prm, mode)
    batch = []
    for k, pr in enumerate(s.pairs):
        f, c = s.theta_lines(pr, s.grid_thetas(pr))
        f2, c2 = s.point_pair_lines(pr)
        batch.append((k, np.concatenate([f, f2]), np.concatenate([c, c2])))
    s.run_batch(batch)
    _refine_phi(s)
    _refine_delta(s)
    out: dict[tuple[int, int], PairTruth] = {}
    for k, pr in enumerate(s.pairs):
        phi, delta, ok, p, q, _ = s.candidates(k)
        free = np.ones(len(phi), bool)
        grips = []
        for by_phi in (True, False):
            g = None
            for i in _best(phi, delta, ok, by_phi, model.diag):
                if check_grip(model, (p[i], q[i]), pr.a, pr.b, prm, mode) is None:
                    g = Grip(tuple(p[i]), tuple(q[i]),
                             measures(model, p[i], q[i], pr.a, pr.b, alpha_rad=prm.alpha_rad,
                                      mode=mode))
                    break
            grips.append(g)
        fp = _best(phi, delta, free, True, model.diag)
        fd = _best(phi, delta, free, False, model.diag)
        out[(pr.a.index, pr.b.index)] = PairTruth(
            pr.a, pr.b, mode, pr.beta, pr.gamma, grips[0], grips[1],
            (float(phi[fp[0]]), float(delta[fp[0]])) if fp else None,
            (float(delta[fd[0]]), float(phi[fd[0]])) if fd else None,
        )
    return out


def _refine_phi(s: _Search) -> None:
    """Bisect from the best feasible direction towards the balanced axis gamma."""
    state = {}
    for k, pr in enumerate(s.pairs):
        phi, _, ok, _, _, rel = s.candidates(k)
        if not np.any(ok):
            continue
        i = int(np.argmin(np.where(ok, phi, np.inf)))
        if phi[i] > 1e-13:
            state[k] = [float(rel[i]), pr.gamma]
    for _ in range(BISECT_STEPS):
        if not state:
            return
        items = [(k, np.array([0.5 * (good + bad)])) for k, (good, bad) in state.items()]
        feas = s.feasible_thetas(items)
        for k, ts in items:
            if feas[k][0]:
                state[k][0] = float(ts[0])
            else:
                state[k][1] = float(ts[0])
            if abs(state[k][0] - state[k][1]) < 1e-14:
                del state[k]


def _refine_delta(s: _Search) -> None:
    """Zoom in around the direction of least delta."""
    centre = {}
    width = {}
    for k, pr in enumerate(s.pairs):
        _, delta, ok, _, _, rel = s.candidates(k)
        if not np.any(ok):
            continue
        i = int(np.argmin(np.where(ok, delta, np.inf)))
        if delta[i] > 1e-13 * s.model.diag:
            centre[k] = float(rel[i])
            span = max(hi - lo for lo, hi in pr.intervals)
            width[k] = max(span / GRID, 1e-6)
    for _ in range(ZOOM_ROUNDS):
        items = []
        for k, t in centre.items():
            lo = min(lo for lo, _ in s.pairs[k].intervals)
            hi = max(hi for _, hi in s.pairs[k].intervals)
            ts = np.clip(np.linspace(t - width[k], t + width[k], 9), lo, hi)
            items.append((k, ts))
        if not items:
            return
        s.feasible_thetas(items)
        for k in list(centre):
            _, delta, ok, _, _, rel = s.candidates(k)
            i = int(np.argmin(np.where(ok, delta, np.inf)))
            centre[k] = float(rel[i])
            width[k] /= 4.0
