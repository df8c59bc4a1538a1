"""Opening-bound events, vectorized over rows: where a chord between the contacts' lines
has a given length (``width``), and where the offset of such chords from the com is least.

Row ``r`` is a contact pair ``(a[r], b[r])`` in a mode (``sign[r]``: +1 squeeze, -1
expand). Directions are of the force at p; the chord's width is
``sign * (t_q - t_p)`` along it.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray
from planner.lines import BoolArray, ContactRows

__all__ = ["MINIMA_PER_ARC", "chord_directions", "chord_offset", "chord_offset_minima"]

# minima kept per arc: the interior ones a bound curve has, and the arc's two ends
MINIMA_PER_ARC = 6


def _normals(rows: ContactRows) -> tuple[FloatArray, FloatArray]:
    d = rows.line_end - rows.line_start
    length = np.hypot(d[:, 0], d[:, 1])
    length = np.where(length > 0, length, 1.0)
    return rows.line_start, np.stack([-d[:, 1], d[:, 0]], axis=1) / length[:, None]


def chord_directions(
    points: FloatArray, a: ContactRows, b: ContactRows, sign: npt.NDArray[np.int64], width: float
) -> FloatArray:
    """Directions of lines through ``points[r, j]`` whose chord has length ``width``.

    Returns ``(R, 4 * M)``, NaN where there is no such line. For two edges the condition
    is a quartic in ``z = exp(i psi)``, solved through companion-matrix eigenvalues and
    refined by Newton steps; with a vertex contact it is a cosine equation.
    """
    r_n, m = points.shape[:2]
    out = np.full((r_n, m, 4), np.nan)
    if not math.isfinite(width) or width <= 0 or r_n == 0:
        return out.reshape(r_n, -1)
    a0, ma = _normals(a)
    b0, mb = _normals(b)
    mu_a = np.arctan2(ma[:, 1], ma[:, 0])
    mu_b = np.arctan2(mb[:, 1], mb[:, 0])
    beta_a = np.einsum("rj,rmj->rm", ma, a0[:, None, :] - points)
    beta_b = np.einsum("rj,rmj->rm", mb, b0[:, None, :] - points)
    s = sign.astype(np.float64)[:, None]
    both = ~a.is_point & ~b.is_point
    # one vertex contact (the line passes through it): w = +-sign * beta_other / cos(psi - mu)
    for vertex_is_a in (True, False):
        sel = (a.is_point & ~b.is_point) if vertex_is_a else (b.is_point & ~a.is_point)
        if not sel.any():
            continue
        vert = (a.start if vertex_is_a else b.start)[sel]
        other0, m_o, mu_o = (b0, mb, mu_b) if vertex_is_a else (a0, ma, mu_a)
        beta = np.einsum("rj,rj->r", m_o[sel], other0[sel] - vert)
        ratio = (1.0 if vertex_is_a else -1.0) * sign[sel] * beta / width
        ok = np.abs(ratio) <= 1.0
        dlt = np.arccos(np.clip(ratio, -1.0, 1.0))
        res = np.where(ok[:, None], np.stack([mu_o[sel] + dlt, mu_o[sel] - dlt], axis=1), np.nan)
        out[sel, 0, :2] = res
    if not both.any():
        return out.reshape(r_n, -1)
    ca = np.exp(-1j * mu_a)[:, None]
    cb = np.exp(-1j * mu_b)[:, None]
    coeffs = np.stack(
        [
            np.broadcast_to(-width * ca * cb, beta_a.shape),
            2 * s * (beta_b * ca - beta_a * cb),
            np.broadcast_to(-width * (ca * np.conj(cb) + np.conj(ca) * cb), beta_a.shape),
            2 * s * (beta_b * np.conj(ca) - beta_a * np.conj(cb)),
            np.broadcast_to(-width * np.conj(ca) * np.conj(cb), beta_a.shape),
        ],
        axis=-1,
    )  # (R, M, 5)
    comp = np.zeros((r_n, m, 4, 4), dtype=np.complex128)
    comp[..., 0, :] = -coeffs[..., 1:] / coeffs[..., 0:1]
    comp[..., 1, 0] = comp[..., 2, 1] = comp[..., 3, 2] = 1.0
    roots = np.linalg.eigvals(comp)  # (R, M, 4)
    on_circle = np.abs(np.abs(roots) - 1.0) < 1e-6
    psi = np.angle(roots)
    mua, mub = mu_a[:, None, None], mu_b[:, None, None]
    ba, bb = beta_a[..., None], beta_b[..., None]
    s3 = s[..., None]
    for _ in range(4):  # Newton on the real equation
        xa, xb = np.cos(psi - mua), np.cos(psi - mub)
        sa, sb = np.sin(psi - mua), np.sin(psi - mub)
        g = s3 * (bb * xa - ba * xb) - width * xa * xb
        dg = s3 * (-bb * sa + ba * sb) + width * (sa * xb + xa * sb)
        step = np.where(dg != 0, g / np.where(dg != 0, dg, 1.0), 0.0)
        psi = psi - step
    res = np.where(on_circle, psi, np.nan)
    out[both] = res[both]
    return out.reshape(r_n, -1)


def chord_offset(
    psi: FloatArray,
    a: ContactRows,
    b: ContactRows,
    com: FloatArray,
    sign: npt.NDArray[np.int64],
    width: float,
) -> FloatArray:
    """Offset from the com of the chord of length ``width``, ``psi`` ``(R, S)`` -> ``(R, S)``."""
    u0, u1 = np.cos(psi), np.sin(psi)

    def line(rows: ContactRows) -> tuple[FloatArray, FloatArray]:
        p0 = rows.line_start - com
        p1 = rows.line_end - com
        t0 = u0 * p0[:, 0:1] + u1 * p0[:, 1:2]
        c0 = u0 * p0[:, 1:2] - u1 * p0[:, 0:1]
        t1 = u0 * p1[:, 0:1] + u1 * p1[:, 1:2]
        c1 = u0 * p1[:, 1:2] - u1 * p1[:, 0:1]
        pt = rows.is_point[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = np.where(pt, 0.0, (t1 - t0) / np.where(pt, 1.0, c1 - c0))
        return np.where(pt, t0, t0 - c0 * slope), slope

    at0, asl = line(a)
    bt0, bsl = line(b)
    s = sign.astype(np.float64)[:, None]
    w0 = s * (bt0 - at0)
    w1 = s * (bsl - asl)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(w1) > 1e-15, (width - w0) / w1, np.nan)


def chord_offset_minima(
    arc_lo: FloatArray,
    arc_hi: FloatArray,
    arc_ok: BoolArray,
    a: ContactRows,
    b: ContactRows,
    com: FloatArray,
    sign: npt.NDArray[np.int64],
    width: float,
    *,
    samples: int = 64,
    per_arc: int = MINIMA_PER_ARC,
) -> FloatArray:
    """Directions of interior minima of ``|chord_offset|`` on each friction arc.

    Bracketed on ``samples`` points per arc (its ends among them, so that a minimum next
    to an end is bracketed too) and refined by golden section to 1e-13 rad; at most
    ``per_arc`` minima per arc (the smallest) are kept. ``(R, n_arcs * per_arc)``.
    """
    r_n, n_arcs = arc_lo.shape
    out = np.full((r_n, n_arcs, per_arc), np.nan)
    if not math.isfinite(width) or width <= 0 or r_n == 0:
        return out.reshape(r_n, -1)
    frac = np.linspace(0.0, 1.0, samples + 1)
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    for k in range(n_arcs):
        lo, hi = arc_lo[:, k : k + 1], arc_hi[:, k : k + 1]
        grid = lo + (hi - lo) * frac  # (R, S+1)
        vals = np.abs(chord_offset(grid, a, b, com, sign, width))
        # the arc's ends count as samples with a worse neighbour outside: a minimum
        # between an end and the first sample in from it shows as a dip at the end
        pad = np.full((r_n, 1), np.inf)
        v0 = np.concatenate([pad, vals[:, :-1]], axis=1)
        v2 = np.concatenate([vals[:, 1:], pad], axis=1)
        with np.errstate(invalid="ignore"):
            is_min = (vals <= v0) & (vals <= v2) & np.isfinite(vals)
            is_min &= np.isfinite(np.where(np.isinf(v0), 0.0, v0) + np.where(np.isinf(v2), 0.0, v2))
        is_min &= arc_ok[:, k : k + 1] & (hi > lo)
        score = np.where(is_min, vals, np.inf)
        pick = np.argsort(score, axis=1)[:, :per_arc]  # (R, per_arc) sample indices
        valid = np.isfinite(np.take_along_axis(score, pick, axis=1))
        x0 = np.take_along_axis(grid, np.maximum(pick - 1, 0), axis=1)
        x3 = np.take_along_axis(grid, np.minimum(pick + 1, samples), axis=1)
        x1 = x3 - golden * (x3 - x0)
        x2 = x0 + golden * (x3 - x0)
        f1 = np.abs(chord_offset(x1, a, b, com, sign, width))
        f2 = np.abs(chord_offset(x2, a, b, com, sign, width))
        for _ in range(60):
            # the kept inner point is the next bracket's other inner point (the golden
            # ratio's property), so each step evaluates one new point per row
            left = ~(f1 > f2)  # NaN-safe: keep the left part unless f1 is surely worse
            x3 = np.where(left, x2, x3)
            x0 = np.where(left, x0, x1)
            x1, x2 = (
                np.where(left, x3 - golden * (x3 - x0), x2),
                np.where(left, x1, x0 + golden * (x3 - x0)),
            )
            f_new = np.abs(chord_offset(np.where(left, x1, x2), a, b, com, sign, width))
            f1, f2 = np.where(left, f_new, f2), np.where(left, f1, f_new)
        out[:, k, :] = np.where(valid, 0.5 * (x0 + x3), np.nan)
    return out.reshape(r_n, -1)
