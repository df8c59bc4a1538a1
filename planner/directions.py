"""Candidate axis directions that provably contain the optima of one contact pair.

For a fixed direction the valid offsets are a union of closed intervals whose ends are
offsets of lines through a point (a contact piece's end, a vertex, the com) or on an
opening bound. As the direction turns, the set of valid directions changes only where two
such boundaries meet. So the ends of the valid-direction set, where the least-phi grip
lies unless phi = 0 is valid, are among:

- the friction cones' edges and the balanced axis ``gamma`` (phi = 0);
- directions of lines through two of the points;
- directions of lines through one point whose chord has an opening bound as its length;
- directions where the chord at an opening bound is nearest the com (for delta).

The least-delta grip lies at the com (delta = 0) or on a boundary: at one of the
directions above, since the offset of a line through a fixed point has no interior
minimum other than zero, or at an interior minimum of an opening-bound curve (the last
item), found by bracketing and golden-section refinement to 1e-12 rad.
"""

from __future__ import annotations

import math

import numpy as np

from planner.geometry import TWO_PI, FloatArray, wrap_pi
from planner.lines import BoolArray, ContactPiece

__all__ = [
    "in_arcs",
    "point_pair_directions",
    "opening_directions",
    "opening_delta_directions",
    "relevant_vertices",
    "width_bounds_matter",
]


def in_arcs(theta: FloatArray, arcs: list[tuple[float, float]], slack: float = 1e-12) -> FloatArray:
    """Mask of ``theta`` values inside any closed arc ``[lo, hi]`` (radians, no wrap)."""
    m = np.zeros(len(theta), dtype=bool)
    for lo, hi in arcs:
        m |= (theta >= lo - slack) & (theta <= hi + slack)
    return m


def point_pair_directions(points: FloatArray) -> FloatArray:
    """Both orientations of the line through every pair of distinct points ``(m, 2)``."""
    m = len(points)
    if m < 2:
        return np.zeros(0)
    i, j = np.triu_indices(m, k=1)
    d = points[j] - points[i]
    good = np.hypot(d[:, 0], d[:, 1]) > 0
    ang = np.arctan2(d[good, 1], d[good, 0])
    return np.concatenate([ang, ang + math.pi])


def _line_normal(piece: ContactPiece) -> tuple[FloatArray, FloatArray]:
    d = piece.line_end - piece.line_start
    n = np.array([-d[1], d[0]]) / math.hypot(d[0], d[1])
    return piece.line_start, n


def opening_directions(
    points: FloatArray, a: ContactPiece, b: ContactPiece, *, sign: int, width: float
) -> FloatArray:
    """Directions of lines through each point whose chord between the contacts' lines
    has length ``width`` (solved as a quartic in ``exp(i psi)``, refined by Newton)."""
    if not math.isfinite(width) or width <= 0:
        return np.zeros(0)
    out: list[float] = []
    if a.is_point and b.is_point:
        return np.zeros(0)
    if a.is_point or b.is_point:
        # the line passes through the vertex: t_vertex = 0, t_other = beta / cos(psi - mu)
        vertex, other = (a, b) if a.is_point else (b, a)
        o0, m = _line_normal(other)
        beta = float(np.dot(o0 - vertex.start, m))
        # w = sign * (t_q - t_p); for the vertex at p: w = sign * t_other; at q: -sign * t_other
        ratio = (sign if a.is_point else -sign) * beta / width
        if abs(ratio) <= 1.0:
            mu = math.atan2(m[1], m[0])
            delta = math.acos(ratio)
            out += [mu + delta, mu - delta]
        return np.asarray(out)
    a0, ma = _line_normal(a)
    b0, mb = _line_normal(b)
    mu_a, mu_b = math.atan2(ma[1], ma[0]), math.atan2(mb[1], mb[0])
    ca, cb = np.exp(-1j * mu_a), np.exp(-1j * mu_b)
    for p in points:
        beta_a = float(np.dot(a0 - p, ma))
        beta_b = float(np.dot(b0 - p, mb))
        coeffs = [
            -width * ca * cb,
            2 * sign * (beta_b * ca - beta_a * cb),
            -width * (ca * np.conj(cb) + np.conj(ca) * cb),
            2 * sign * (beta_b * np.conj(ca) - beta_a * np.conj(cb)),
            -width * np.conj(ca) * np.conj(cb),
        ]
        roots = np.roots(coeffs)
        for z in roots[np.abs(np.abs(roots) - 1.0) < 1e-6]:
            psi = float(np.angle(z))
            for _ in range(4):  # Newton on the real equation
                xa, xb = math.cos(psi - mu_a), math.cos(psi - mu_b)
                sa, sb = math.sin(psi - mu_a), math.sin(psi - mu_b)
                g = sign * (beta_b * xa - beta_a * xb) - width * xa * xb
                dg = sign * (-beta_b * sa + beta_a * sb) + width * (sa * xb + xa * sb)
                if dg == 0:
                    break
                psi -= g / dg
            out.append(psi)
    return np.asarray(out)


def _chord_offset(
    psi: FloatArray, a: ContactPiece, b: ContactPiece, com: FloatArray, sign: int, width: float
) -> FloatArray:
    """Offset from the com of the chord of length ``width`` at each direction (NaN if none)."""
    u = np.stack([np.cos(psi), np.sin(psi)], axis=1)

    def line(piece: ContactPiece) -> tuple[FloatArray, FloatArray]:
        pts = np.stack([piece.line_start, piece.line_end]) - com
        t = u @ pts.T
        c = u[:, 0:1] * pts[:, 1] - u[:, 1:2] * pts[:, 0]
        if piece.is_point:
            return t[:, 0], np.zeros(len(psi))
        slope = (t[:, 1] - t[:, 0]) / (c[:, 1] - c[:, 0])
        return t[:, 0] - c[:, 0] * slope, slope

    at0, asl = line(a)
    bt0, bsl = line(b)
    w0 = sign * (bt0 - at0)
    w1 = sign * (bsl - asl)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(w1) > 1e-15, (width - w0) / w1, np.nan)


def opening_delta_directions(
    arcs_psi: list[tuple[float, float]],
    a: ContactPiece,
    b: ContactPiece,
    com: FloatArray,
    *,
    sign: int,
    width: float,
    samples: int = 64,
) -> FloatArray:
    """Directions of interior minima of ``|offset|`` along an opening-bound curve."""
    if not math.isfinite(width) or width <= 0 or (a.is_point and b.is_point):
        return np.zeros(0)
    out: list[float] = []
    phi = (math.sqrt(5.0) - 1.0) / 2.0
    for lo, hi in arcs_psi:
        if hi - lo <= 0:
            continue
        grid = np.linspace(lo, hi, samples + 1)
        vals = np.abs(_chord_offset(grid, a, b, com, sign, width))
        for i in range(1, samples):
            v0, v1, v2 = vals[i - 1], vals[i], vals[i + 1]
            if not (np.isfinite(v0) and np.isfinite(v1) and np.isfinite(v2)):
                continue
            if v1 <= v0 and v1 <= v2:
                x0, x3 = grid[i - 1], grid[i + 1]
                for _ in range(60):
                    x1 = x3 - phi * (x3 - x0)
                    x2 = x0 + phi * (x3 - x0)
                    f1, f2 = np.abs(_chord_offset(np.array([x1, x2]), a, b, com, sign, width))
                    if f1 <= f2:
                        x3 = x2
                    else:
                        x0 = x1
                    if x3 - x0 < 1e-13:
                        break
                out.append(0.5 * (x0 + x3))
    return np.asarray(out)


def width_bounds_matter(
    a: ContactPiece, b: ContactPiece, min_width: float, max_width: float
) -> bool:
    """False when every chord between the pieces satisfies the opening bounds anyway."""
    ends_a = np.stack([a.start, a.end])
    ends_b = np.stack([b.start, b.end])
    far = float(np.max(np.hypot(*(ends_a[:, None, :] - ends_b[None, :, :]).transpose(2, 0, 1))))
    if far > max_width:
        return True
    if min_width <= 0:
        return False
    return _segment_distance(a.start, a.end, b.start, b.end) < min_width


def _segment_distance(p0: FloatArray, p1: FloatArray, q0: FloatArray, q1: FloatArray) -> float:
    def point_seg(x: FloatArray, s0: FloatArray, s1: FloatArray) -> float:
        d = s1 - s0
        dd = float(np.dot(d, d))
        t = 0.0 if dd == 0 else min(1.0, max(0.0, float(np.dot(x - s0, d)) / dd))
        return float(np.hypot(*(s0 + t * d - x)))

    def cross(o: FloatArray, x: FloatArray, y: FloatArray) -> float:
        return float((x[0] - o[0]) * (y[1] - o[1]) - (x[1] - o[1]) * (y[0] - o[0]))

    d1, d2 = cross(q0, q1, p0), cross(q0, q1, p1)
    d3, d4 = cross(p0, p1, q0), cross(p0, p1, q1)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return 0.0
    return min(
        point_seg(p0, q0, q1), point_seg(p1, q0, q1), point_seg(q0, p0, p1), point_seg(q1, p0, p1)
    )


def _ray_arc(points: FloatArray, s0: FloatArray, s1: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Arc (mod 2 pi) of ray directions from each point that meet segment [s0, s1]."""
    g0 = np.arctan2(s0[1] - points[:, 1], s0[0] - points[:, 0])
    g1 = np.arctan2(s1[1] - points[:, 1], s1[0] - points[:, 0])
    span = wrap_pi(g1 - g0)
    start = np.where(span >= 0, g0, g1) % TWO_PI
    return start, np.abs(span)


def _arcs_meet(arcs: list[tuple[FloatArray, FloatArray]]) -> BoolArray:
    """Whether closed arcs on the circle (mod 2 pi), given per point, share a direction.

    The intersection, when not empty, has a component starting at some arc's start, so
    it suffices to test every start against all the other arcs.
    """
    slack = 1e-9

    def member(x: FloatArray, s: FloatArray, w: FloatArray) -> BoolArray:
        r = (x - s) % TWO_PI
        return np.asarray((r <= w + slack) | (r >= TWO_PI - slack))

    hit = np.zeros(len(arcs[0][0]), dtype=bool)
    for i, (si, _) in enumerate(arcs):
        ok = np.ones(len(si), dtype=bool)
        for j, (sj, wj) in enumerate(arcs):
            if i != j:
                ok &= member(si, sj, wj)
        hit |= ok
    return hit


def relevant_vertices(
    vertices: FloatArray,
    a: ContactPiece,
    b: ContactPiece,
    arcs_psi: list[tuple[float, float]],
    *,
    sign: int = 1,
) -> BoolArray:
    """Mask of vertices that can lie on the jaw path of some unconstrained grip.

    Only such a vertex can bound the set of valid grips. In squeeze mode the vertex lies
    beyond a contact, so one ray from it meets both pieces; in expand mode it lies between
    them, so opposite rays do; either way the ray's line must be a friction direction.
    Exact on the circle of directions.
    """
    n = len(vertices)
    if n == 0:
        return np.zeros(0, dtype=bool)
    sa, wa = _ray_arc(vertices, a.start, a.end)
    sb, wb = _ray_arc(vertices, b.start, b.end)
    if sign < 0:
        sb = (sb + math.pi) % TWO_PI
    mask = np.zeros(n, dtype=bool)
    for lo, hi in arcs_psi:
        width = hi - lo
        for shift in (0.0, math.pi):
            if width >= TWO_PI:
                mask |= _arcs_meet([(sa, wa), (sb, wb)])
                break
            sf = np.full(n, (lo + shift) % TWO_PI)
            mask |= _arcs_meet([(sa, wa), (sb, wb), (sf, np.full(n, width))])
    return mask
