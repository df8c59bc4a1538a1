"""Opening-bound events, vectorized over rows: where a chord between the contacts' lines
has a given length (``width``), and where the offset of such chords from the com is
stationary (its least values are there or at the lines through the com).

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

__all__ = ["EXTREMA_PER_ARC", "chord_directions", "chord_offset", "chord_offset_extrema"]

# a bound curve's offset is a trigonometric polynomial of degree two: at most four
# stationary directions per turn
EXTREMA_PER_ARC = 4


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
        # a chord square to the edge has the width at |ratio| = 1, which rounding can
        # push an ulp beyond: take it as the (double) root it is
        ok = np.abs(ratio) <= 1.0 + 1e-12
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


def chord_offset_extrema(
    arc_lo: FloatArray,
    arc_hi: FloatArray,
    arc_ok: BoolArray,
    a: ContactRows,
    b: ContactRows,
    com: FloatArray,
    sign: npt.NDArray[np.int64],
    width: float,
) -> FloatArray:
    """Directions on each friction arc where ``chord_offset`` is stationary: every
    interior minimum of ``|chord_offset|`` other than a zero (the lines through the com,
    which ``chord_directions`` finds) is one. ``(R, n_arcs * 4)``, NaN pads.

    Only two edges on lines that are not parallel have a curve of such chords. With
    ``q - p = sign * width * u`` and ``p = a0 + s * da`` on a's line, Cramer's rule makes
    ``s`` affine in ``u = (cos psi, sin psi)``, so the offset ``n(psi) . (p - com)`` is a
    trigonometric polynomial of degree two, ``K0 + K1 cos + K2 sin + K3 cos 2psi + K4 sin
    2psi``. Its derivative is ``Re(alpha1 z + alpha2 z^2)`` on ``z = exp(i psi)``: a
    quartic, solved through companion-matrix eigenvalues and refined by Newton steps.
    """
    r_n, n_arcs = arc_lo.shape
    out = np.full((r_n, n_arcs, EXTREMA_PER_ARC), np.nan)
    if not math.isfinite(width) or width <= 0 or r_n == 0:
        return out.reshape(r_n, -1)
    k1, k2, k3, k4, curve = _offset_harmonics(a, b, com, sign, width)
    psi = np.full((r_n, 4), np.nan)
    alpha1 = k2 + 1j * k1
    alpha2 = 2.0 * k4 + 2.0j * k3
    scale = np.abs(alpha1) + np.abs(alpha2)
    quartic = curve & (np.abs(alpha2) > 1e-12 * scale)
    if quartic.any():
        lead = alpha2[quartic][:, None]
        coeffs = np.stack(
            [alpha1[quartic], np.zeros(int(quartic.sum())), np.conj(alpha1[quartic]),
             np.conj(alpha2[quartic])], axis=1
        ) / lead  # z^3 .. z^0 of the monic quartic
        comp = np.zeros((len(lead), 4, 4), dtype=np.complex128)
        comp[:, 0, :] = -coeffs
        comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1.0
        roots = np.linalg.eigvals(comp)
        psi[quartic] = np.where(np.abs(np.abs(roots) - 1.0) < 1e-6, np.angle(roots), np.nan)
    # a first harmonic alone: K2 cos - K1 sin = 0
    linear = curve & ~quartic & (scale > 0)
    if linear.any():
        root = np.arctan2(k2[linear], k1[linear])
        psi[linear, 0], psi[linear, 1] = root, root + math.pi
    for _ in range(4):  # Newton on the real derivative
        d1 = -k1[:, None] * np.sin(psi) + k2[:, None] * np.cos(psi)
        d1 += -2.0 * k3[:, None] * np.sin(2 * psi) + 2.0 * k4[:, None] * np.cos(2 * psi)
        d2 = -k1[:, None] * np.cos(psi) - k2[:, None] * np.sin(psi)
        d2 += -4.0 * k3[:, None] * np.cos(2 * psi) - 4.0 * k4[:, None] * np.sin(2 * psi)
        with np.errstate(invalid="ignore"):
            psi = psi - np.where(d2 != 0, d1 / np.where(d2 != 0, d2, 1.0), 0.0)
    for k in range(n_arcs):
        lo, hi = arc_lo[:, k : k + 1], arc_hi[:, k : k + 1]
        inside = lo + np.mod(psi - lo, 2.0 * math.pi)
        with np.errstate(invalid="ignore"):
            keep = (inside <= hi) & arc_ok[:, k : k + 1]
        out[:, k, :] = np.where(keep, inside, np.nan)
    return out.reshape(r_n, -1)


def _offset_harmonics(
    a: ContactRows, b: ContactRows, com: FloatArray, sign: npt.NDArray[np.int64], width: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, BoolArray]:
    """``K1 .. K4`` of ``chord_offset`` per row (see ``chord_offset_extrema``), and which
    rows have a curve at all (two edges on lines that are not parallel)."""
    rel_a = a.line_start - com
    rel_b = b.line_start - com
    da = a.line_end - a.line_start
    db = b.line_end - b.line_start
    det = -da[:, 0] * db[:, 1] + da[:, 1] * db[:, 0]  # det([da, -db])
    size = np.hypot(da[:, 0], da[:, 1]) * np.hypot(db[:, 0], db[:, 1])
    curve = ~a.is_point & ~b.is_point & (np.abs(det) > 1e-12 * size)
    det = np.where(curve, det, 1.0)
    gap = rel_b - rel_a
    w = sign.astype(np.float64) * width
    # s = s0 + s1 cos + s2 sin: det([gap - w u, -db]) / det([da, -db])
    s0 = (-gap[:, 0] * db[:, 1] + gap[:, 1] * db[:, 0]) / det
    s1 = w * db[:, 1] / det
    s2 = -w * db[:, 0] / det
    k1 = rel_a[:, 1] + s0 * da[:, 1]
    k2 = -rel_a[:, 0] - s0 * da[:, 0]
    k3 = 0.5 * (s1 * da[:, 1] + s2 * da[:, 0])
    k4 = 0.5 * (s2 * da[:, 1] - s1 * da[:, 0])
    return k1, k2, k3, k4, curve
