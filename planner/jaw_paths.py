"""A fast filter for accessibility: jaw paths that meet no edge at all are clear.

The jaw path of an axis (the open rays beyond p and q in squeeze mode, the open segment
between them in expand mode) can only enter the material by crossing the boundary, and
any stretch of it inside the material ends at a boundary point well away from the
contacts, unless it is an expand path that leaves both contacts into the material at
corners (``planner.contact_rows``; the caller sends those to the exact test). So a path
that, kept a hair's breadth away from its contacts, meets no edge is clear. Which paths
meet an edge is asked of a spatial index of the edges in one call; only the paths that
meet one need the exact test of ``planner.lines``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import shapely

from planner.geometry import FloatArray
from planner.lines import ContactRows

__all__ = ["EdgeIndex", "contact_points", "surely_clear"]


class EdgeIndex:
    """The slice's edges in a shapely STRtree, built once per plan."""

    def __init__(self, starts: FloatArray, ends: FloatArray, diag: float) -> None:
        lines = shapely.linestrings(np.stack([starts, ends], axis=1))
        self.tree = shapely.STRtree(lines)
        self.diag = diag
        lo = np.minimum(starts.min(axis=0), ends.min(axis=0))
        hi = np.maximum(starts.max(axis=0), ends.max(axis=0))
        self.center = 0.5 * (lo + hi)
        # the edges' bounding box, grown a little: no part of a path outside it meets one
        self.lo, self.hi = lo - 1e-6 * diag, hi + 1e-6 * diag


def _exit_distance(index: EdgeIndex, start: FloatArray, u: FloatArray) -> FloatArray:
    """How far rays from points ``(n, 2)`` inside the box along ``u`` run before leaving it."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t_hi = (index.hi - start) / u
        t_lo = (index.lo - start) / u
    t = np.where(u > 0, t_hi, np.where(u < 0, t_lo, np.inf))
    return np.asarray(np.clip(t.min(axis=1), 0.0, 4.0 * index.diag))


def contact_points(
    psi: FloatArray, c: FloatArray, rows: ContactRows, com: FloatArray
) -> FloatArray:
    """The point of each row's piece on the line (direction ``psi``, offset ``c``)."""
    s, co = np.sin(psi), np.cos(psi)

    def offset(x: FloatArray) -> FloatArray:
        return np.asarray(-s * (x[:, 0] - com[0]) + co * (x[:, 1] - com[1]))

    c0, c1 = offset(rows.start), offset(rows.end)
    span = c1 - c0
    lam = np.where(np.abs(span) > 0, (c - c0) / np.where(np.abs(span) > 0, span, 1.0), 0.0)
    lam = np.where(rows.is_point, 0.0, np.clip(lam, 0.0, 1.0))
    return np.asarray(rows.start + lam[:, None] * (rows.end - rows.start))


def surely_clear(
    index: EdgeIndex, p: FloatArray, q: FloatArray, psi: FloatArray, sign: npt.NDArray[np.int64]
) -> npt.NDArray[np.bool_]:
    """Rows whose jaw paths, kept ``1e-7 * diag`` from the contacts, meet no edge."""
    n = len(psi)
    u = np.stack([np.cos(psi), np.sin(psi)], axis=1)
    gap = 1e-7 * index.diag
    # squeeze rays end where they leave the edges' box: beyond it they meet nothing
    far_p = np.maximum(_exit_distance(index, p, -u), 2.0 * gap)[:, None]
    far_q = np.maximum(_exit_distance(index, q, u), 2.0 * gap)[:, None]
    squeeze = sign > 0
    # squeeze: p - far_p*u .. p - gap*u and q + gap*u .. q + far_q*u; expand: p .. q inside
    d_pq = q - p
    width = np.hypot(d_pq[:, 0], d_pq[:, 1])
    unit = d_pq / np.where(width > 0, width, 1.0)[:, None]
    seg1_a = np.where(squeeze[:, None], p - far_p * u, p + gap * unit)
    seg1_b = np.where(squeeze[:, None], p - gap * u, q - gap * unit)
    seg2_a = np.where(squeeze[:, None], q + gap * u, q - gap * unit)
    seg2_b = np.where(squeeze[:, None], q + far_q * u, q - gap * unit)
    paths = shapely.linestrings(
        np.concatenate([np.stack([seg1_a, seg1_b], axis=1), np.stack([seg2_a, seg2_b], axis=1)])
    )
    hit_geom, _ = index.tree.query(paths, predicate="intersects")
    hit = np.zeros(2 * n, dtype=bool)
    hit[hit_geom] = True
    # the expand path is one segment: its second copy is a point, ignore it
    hit[n:] &= squeeze
    return np.asarray(~(hit[:n] | hit[n:]) & (width > 2.0 * gap))
