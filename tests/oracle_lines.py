"""Vectorized validity of many candidate grip axes at once (docs/grip-model.md), for the oracle.

An axis is given by a unit force direction ``f`` (the force at the contact on feature a)
and an offset ``c``: the line ``{x : perp(f) . x = c}`` with ``perp(f) = (-f_y, f_x)``.
Contacts are where that line meets the two features. Accessibility is decided without
shapely, from the chords between consecutive boundary hits along the line: a chord lies
wholly inside or wholly outside the material, so testing its midpoint (with a depth
tolerance, so that running along an edge or touching a vertex is allowed) decides it.
"""

from __future__ import annotations

import math

import numpy as np
from oracle_model import ANG_TOL, MIN_WIDTH_REL, OracleParams, SliceModel

__all__ = ["LineEvaluator"]

_BOUND_REL = 1e-13  # rounding slack of the search at the opening bounds


def _perp(f: np.ndarray) -> np.ndarray:
    return np.stack([-f[:, 1], f[:, 0]], axis=1)


def _angle(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    return np.arctan2(np.abs(cross), np.sum(u * v, axis=1))


class LineEvaluator:
    """Checks batches of (pair, force direction, offset) axes against the slice."""

    def __init__(self, model: SliceModel, params: OracleParams) -> None:
        self.model = model
        self.params = params
        self.tol = model.tol
        feats = model.features
        self.fs = np.array([f.start for f in feats], float)
        self.fe = np.array([f.end for f in feats], float)
        self.fn = np.array([[math.cos(f.normal_rad), math.sin(f.normal_rad)] for f in feats])
        self.fh = np.array([f.half_angle(params.alpha_rad) for f in feats])
        self.reflex = np.array([f.kind == "reflex" for f in feats])
        self.v = model.vertices
        starts = np.cumsum([0] + [len(r) for r in model.rings])
        i0: list[int] = []
        i1: list[int] = []
        for k, r in enumerate(model.rings):
            idx = np.arange(len(r)) + starts[k]
            i0.extend(idx)
            i1.extend(np.roll(idx, -1))
        self.i0 = np.array(i0)
        self.i1 = np.array(i1)
        self.e0 = self.v[self.i0]
        self.e1 = self.v[self.i1]

    def contact(self, feat: np.ndarray, n_f: np.ndarray,
                c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where each line meets its feature: points (N, 2) and a mask (N,)."""
        s, e = self.fs[feat], self.fe[feat]
        sv = np.sum(n_f * s, axis=1) - c
        ev = np.sum(n_f * e, axis=1) - c
        den = sv - ev
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(np.abs(den) > 1e-15 * self.model.diag, sv / den, np.nan)
        lam_tol = 1e-9
        edge_ok = (lam >= -lam_tol) & (lam <= 1 + lam_tol)
        lam = np.clip(np.nan_to_num(lam), 0.0, 1.0)
        pts = s + lam[:, None] * (e - s)
        is_r = self.reflex[feat]
        ok = np.where(is_r, np.abs(sv) <= self.tol, edge_ok)
        pts = np.where(is_r[:, None], s, pts)
        return pts, ok

    def evaluate(self, ia: np.ndarray, ib: np.ndarray, f: np.ndarray, c: np.ndarray,
                 mode: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(valid, valid ignoring accessibility, p, q) for every axis of the batch."""
        prm = self.params
        n_f = _perp(f)
        p, okp = self.contact(ia, n_f, c)
        q, okq = self.contact(ib, n_f, c)
        d = f if mode == "squeeze" else -f
        w = np.sum(d * (q - p), axis=1)
        # The search keeps to the opening bounds up to rounding (its candidates on a
        # bound are computed to a few ulps), far stricter than check_grip's tolerance:
        # where the chord length is stationary in the direction (the axis square to a
        # contact edge), a width slack s buys a phi gain of sqrt(2 s / w) radians, above
        # the comparison's tolerance for s = tol, below it for s = 1e-13 w. The stay-out
        # radius keeps tol: a slack there buys a gain only linear in it.
        ok = okp & okq & (w >= MIN_WIDTH_REL * self.model.diag)
        ok &= w >= prm.min_opening * (1.0 - _BOUND_REL)
        ok &= w <= prm.max_opening * (1.0 + _BOUND_REL)
        ok &= _angle(f, self.fn[ia]) <= self.fh[ia] + ANG_TOL
        ok &= _angle(-f, self.fn[ib]) <= self.fh[ib] + ANG_TOL
        corners = self.model.corners
        if len(corners) and prm.epsilon > 0:
            for x in (p, q):
                dist = np.linalg.norm(x[:, None, :] - corners[None, :, :], axis=2).min(axis=1)
                ok &= dist >= prm.epsilon - self.tol
        free = ok.copy()
        idx = np.nonzero(ok)[0]
        for chunk in np.array_split(idx, max(1, len(idx) // 4000)):
            if len(chunk):
                ok[chunk] = self._accessible(f[chunk], c[chunk], p[chunk], q[chunk], mode)
        return ok, free, p, q

    def _accessible(self, f: np.ndarray, c: np.ndarray, p: np.ndarray, q: np.ndarray,
                    mode: str) -> np.ndarray:
        # Stricter than check_grip's tolerance, so that an axis accepted here is accepted
        # there too (the search must never report a grip the check refuses).
        tol = self.tol / 10
        n_f = _perp(f)
        sd = self.v @ n_f.T
        sd = sd.T - c[:, None]                     # (N, M) signed distance to the line
        sv = (self.v @ f.T).T                       # (N, M) position along f
        on = np.abs(sd) <= tol
        sd0, sd1 = sd[:, self.i0], sd[:, self.i1]
        cross = ~on[:, self.i0] & ~on[:, self.i1] & (sd0 * sd1 < 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            s_cross = sv[:, self.i0] + (sv[:, self.i1] - sv[:, self.i0]) * sd0 / (sd0 - sd1)
        sp = np.sum(p * f, axis=1)
        sq = np.sum(q * f, axis=1)
        hits = np.concatenate([np.where(cross, s_cross, np.nan), np.where(on, sv, np.nan),
                               sp[:, None], sq[:, None]], axis=1)
        hits.sort(axis=1)
        lo, hi = hits[:, :-1], hits[:, 1:]
        chord = np.isfinite(hi) & (hi - lo > tol)
        s_lo = np.minimum(sp, sq)[:, None]
        s_hi = np.maximum(sp, sq)[:, None]
        if mode == "squeeze":
            chord &= (hi <= s_lo + tol) | (lo >= s_hi - tol)
        else:
            chord &= (lo >= s_lo - tol) & (hi <= s_hi + tol)
        rows, cols = np.nonzero(chord)
        mid = 0.5 * (lo[rows, cols] + hi[rows, cols])
        xy = c[rows, None] * n_f[rows] + mid[:, None] * f[rows]
        deep = self.inside_deep(xy)
        blocked = np.zeros(len(f), bool)
        np.logical_or.at(blocked, rows, deep)
        return ~blocked

    def inside_deep(self, xy: np.ndarray) -> np.ndarray:
        """Points strictly inside the material by more than the tolerance."""
        if len(xy) == 0:
            return np.zeros(0, bool)
        out = np.zeros(len(xy), bool)
        for chunk in np.array_split(np.arange(len(xy)), max(1, len(xy) // 20000)):
            px, py = xy[chunk, 0:1], xy[chunk, 1:2]
            x0, y0 = self.e0[:, 0], self.e0[:, 1]
            x1, y1 = self.e1[:, 0], self.e1[:, 1]
            straddle = (y0 > py) != (y1 > py)
            # only straddling edges count, where the quotient lies in [0, 1]; the others
            # (a near-horizontal edge's tiny y1 - y0) may overflow, unread
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                x_at = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
            inside = (np.sum(straddle & (px < x_at), axis=1) % 2) == 1
            ux, uy = x1 - x0, y1 - y0
            lam = np.clip(((px - x0) * ux + (py - y0) * uy) / (ux * ux + uy * uy), 0.0, 1.0)
            dist = np.hypot(x0 + lam * ux - px, y0 + lam * uy - py).min(axis=1)
            out[chunk] = inside & (dist > self.tol / 10)
        return out
