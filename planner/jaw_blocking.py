"""Where the jaw path enters the material, for many (row, direction) questions at once.

For row r the axis has direction ``u[r]`` and its valid offsets so far are
``[lo[r], hi[r]]`` (``lines._valid_range``); this module finds the open offset intervals
inside that range where an edge crosses the part of the line the jaws travel through, or
where the line passes through a vertex into the material (``lines`` explains the model).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from planner.geometry import TWO_PI, FloatArray, mod_two_pi, take_cells, take_rows
from planner.intervals import intervals_by_row

if TYPE_CHECKING:  # lines imports this module: its types are only named here
    from planner.contact_rows import ContactRows
    from planner.lines import Blockers

__all__ = ["blocked_intervals"]

BoolArray = npt.NDArray[np.bool_]


def _ids(ids: npt.NDArray[np.int64] | None, count: int) -> npt.NDArray[np.int64]:
    """Blocker ids as ``(1, M)`` (shared) or ``(R, M)`` (per row)."""
    out = np.arange(count) if ids is None else ids
    return out if out.ndim == 2 else out[None, :]


# above this fraction of busy (row, blocker) cells, the jaw-path test runs on the whole
# matrix rather than gathering the cells: gathering costs several times more per cell
_DENSE_FROM = 0.3


def _sparse(mask: BoolArray) -> bool:
    return mask.size == 0 or float(mask.mean()) < _DENSE_FROM


def blocked_intervals(
    u: FloatArray,
    psi: FloatArray,
    a: ContactRows,
    b: ContactRows,
    a_t0: FloatArray,
    a_slope: FloatArray,
    b_t0: FloatArray,
    b_slope: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    ok_d: BoolArray,
    *,
    sign: npt.NDArray[np.int64],
    com: FloatArray,
    tol: float,
    blockers: Blockers,
    ang_tol: float,
) -> tuple[FloatArray, FloatArray]:
    """Open offset intervals ``(R, K)`` where the jaw path enters the material (inf pads).

    Offsets alone decide which (row, blocker) cells can matter; the rest of the test runs
    on those cells only.
    """
    squeeze = sign > 0
    # edges
    e_idx = _ids(blockers.edge_id, blockers.edge_start.shape[-2])
    keep_e = (e_idx != a.edge[:, None]) & (e_idx != b.edge[:, None])
    rel0, rel1, relv = blockers.measured_from(com)
    c0 = u[:, 1:2] * (-rel0[..., 0]) + u[:, 0:1] * rel0[..., 1]
    c1 = u[:, 1:2] * (-rel1[..., 0]) + u[:, 0:1] * rel1[..., 1]
    e_lo = np.minimum(c0, c1)
    e_hi = np.maximum(c0, c1)
    o_lo = np.maximum(e_lo, lo[:, None])
    o_hi = np.minimum(e_hi, hi[:, None])
    # an edge can block where its offset range meets the valid range, even at one point
    # (a vertex contact has a one-point range); edges along the axis only touch it
    active = (o_hi >= o_lo) & (e_hi - e_lo > 2.0 * tol) & ok_d[:, None] & keep_e
    # where the jaw path meets each active edge: on the cells themselves when they are few,
    # on the whole matrix (the same arithmetic, no gathering) when they are many
    with np.errstate(divide="ignore", invalid="ignore"):
        if _sparse(active):
            r, m = np.nonzero(active)
            ur = take_rows(u, r)
            p0 = take_rows(rel0, m) if rel0.ndim == 2 else take_cells(rel0, r, m)
            p1 = take_rows(rel1, m) if rel1.ndim == 2 else take_cells(rel1, r, m)
            t0 = ur[:, 0] * p0[:, 0] + ur[:, 1] * p0[:, 1]
            t1 = ur[:, 0] * p1[:, 0] + ur[:, 1] * p1[:, 1]
            c0a, c1a = take_cells(c0, r, m), take_cells(c1, r, m)
            cm = 0.5 * (take_cells(o_lo, r, m) + take_cells(o_hi, r, m))
            t_e = t0 + (cm - c0a) * (t1 - t0) / (c1a - c0a)
            t_p = a_t0[r] + a_slope[r] * cm
            t_q = b_t0[r] + b_slope[r] * cm
            sq = squeeze[r]
        else:
            ux, uy = u[:, 0:1], u[:, 1:2]
            t0 = ux * rel0[..., 0] + uy * rel0[..., 1]
            t1 = ux * rel1[..., 0] + uy * rel1[..., 1]
            cm = 0.5 * (o_lo + o_hi)
            t_e = t0 + (cm - c0) * (t1 - t0) / (c1 - c0)
            t_p = a_t0[:, None] + a_slope[:, None] * cm
            t_q = b_t0[:, None] + b_slope[:, None] * cm
            sq = squeeze[:, None]
        blocking = np.where(sq, (t_e < t_p) | (t_e > t_q), (t_e > t_q) & (t_e < t_p))
        if blocking.ndim == 2:
            blocking &= active
            r, m = np.nonzero(blocking)
            blocking = np.ones(len(r), dtype=bool)
    # open intervals: a line through an edge's end only touches it there. They are pulled
    # in by a rounding margin (far below ``tol``), since the same point projected along two
    # code paths, or a direction computed through two points, differs in the last bits;
    # where the boundary passes through a vertex transversally, the vertex rule below
    # closes the gap
    margin = 1e-3 * tol
    er = r[blocking]
    em = m[blocking]
    e_blo = take_cells(e_lo, er, em) + margin
    e_bhi = take_cells(e_hi, er, em) - margin

    # vertices
    v_idx = _ids(blockers.vertex_id, blockers.vertex.shape[-2])
    keep_v = np.ones((len(psi), v_idx.shape[1]), dtype=bool)
    for col in range(a.vertices.shape[1]):
        keep_v &= v_idx != a.vertices[:, col : col + 1]
        keep_v &= v_idx != b.vertices[:, col : col + 1]
    vc_all = u[:, 1:2] * (-relv[..., 0]) + u[:, 0:1] * relv[..., 1]
    inside = (vc_all >= lo[:, None] - 2.0 * tol) & (vc_all <= hi[:, None] + 2.0 * tol)
    inside &= ok_d[:, None] & keep_v
    if _sparse(inside):
        r, m = np.nonzero(inside)
        ur = take_rows(u, r)
        pv = take_rows(relv, m) if relv.ndim == 2 else take_cells(relv, r, m)
        vt = ur[:, 0] * pv[:, 0] + ur[:, 1] * pv[:, 1]
        vc = take_cells(vc_all, r, m)
        tp_v = a_t0[r] + a_slope[r] * vc
        tq_v = b_t0[r] + b_slope[r] * vc
        sq = squeeze[r]
    else:
        vt_all = u[:, 0:1] * relv[..., 0] + u[:, 1:2] * relv[..., 1]
        tp_all = a_t0[:, None] + a_slope[:, None] * vc_all
        tq_all = b_t0[:, None] + b_slope[:, None] * vc_all
        with np.errstate(invalid="ignore"):
            # only the vertices on the jaw path go on to the wedge test
            path_all = np.where(
                squeeze[:, None],
                (vt_all < tp_all - tol) | (vt_all > tq_all + tol),
                (vt_all > tq_all + tol) & (vt_all < tp_all - tol),
            )
        r, m = np.nonzero(inside & path_all)
        vt, vc = take_cells(vt_all, r, m), take_cells(vc_all, r, m)
        tp_v, tq_v, sq = take_cells(tp_all, r, m), take_cells(tq_all, r, m), squeeze[r]
    on_path = np.where(
        sq, (vt < tp_v - tol) | (vt > tq_v + tol), (vt > tq_v + tol) & (vt < tp_v - tol)
    )
    ws = blockers.wedge_start_rad
    ww = blockers.wedge_width_rad
    ws, ww = (ws[m], ww[m]) if ws.ndim == 1 else (take_cells(ws, r, m), take_cells(ww, r, m))
    rel_f = mod_two_pi(psi[r] - ws)
    rel_b = mod_two_pi(psi[r] + np.pi - ws)
    into = ((rel_f > ang_tol) & (rel_f < ww - ang_tol)) | (
        (rel_b > ang_tol) & (rel_b < ww - ang_tol)
    )
    v_block = on_path & into
    own_r, own_c = _wedges_entered(
        u, psi, a, b, (a_t0, a_slope, b_t0, b_slope), ok_d & ~squeeze, com=com, tol=tol
    )
    # a line through a vertex into its wedge is blocked within a rounding band around the
    # vertex's offset, just wider than the gap the edges' margins leave there: a line
    # farther off does not pass through the vertex, and the edge rule judges it exactly.
    # A contact's own corner is different: a contact within tol of it is a contact at it,
    # so the line through it is blocked over the whole touching slack (a path from a
    # thread root into the tooth beside it crosses no edge for the edge rule to see)
    band = 2.0 * margin
    return intervals_by_row(
        len(psi),
        np.concatenate([er, r[v_block], own_r]),
        np.concatenate([e_blo, vc[v_block] - band, own_c - tol]),
        np.concatenate([e_bhi, vc[v_block] + band, own_c + tol]),
    )


def _wedges_entered(
    u: FloatArray,
    psi: FloatArray,
    a: ContactRows,
    b: ContactRows,
    chords: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    rows_in: BoolArray,
    *,
    com: FloatArray,
    tol: float,
) -> tuple[npt.NDArray[np.int64], FloatArray]:
    """Rows (among ``rows_in``, expand rows) and offsets of the lines through a corner
    wedge of a contact (``ContactRows.wedge``) whose jaw path leaves that corner into the
    wedge.

    The edge and vertex rules above cannot see this: an expand path that leaves both its
    contacts into the material can lie inside it from end to end, crossing no edge, and
    the contacts' own vertices, or another ring's vertex at the contact, are not on the
    path beyond the contact. A squeeze ray that enters the material must leave it
    through the boundary, where those rules see it. The path leaves p along ``-u`` and q
    along ``+u``. It only touches the material when it runs within ``tol`` of the
    wedge's side over its whole length, so the slack is ``tol / width`` radians.
    """
    a_t0, a_slope, b_t0, b_slope = chords
    rows: list[npt.NDArray[np.int64]] = []
    offsets: list[FloatArray] = []
    for piece, leave in ((a, psi + np.pi), (b, psi)):
        for col in range(piece.wedge.shape[1]):
            end = piece.wedge[:, col]
            idx = np.flatnonzero(np.isfinite(end[:, 3]) & rows_in)
            if not len(idx):
                continue
            rel_x, rel_y = end[idx, 0] - com[0], end[idx, 1] - com[1]
            c = u[idx, 1] * (-rel_x) + u[idx, 0] * rel_y
            width = np.abs((b_t0[idx] + b_slope[idx] * c) - (a_t0[idx] + a_slope[idx] * c))
            with np.errstate(divide="ignore"):
                slack = tol / width
            rel = (leave[idx] - end[idx, 2]) % TWO_PI
            into = (rel > slack) & (rel < end[idx, 3] - slack)
            rows.append(idx[into])
            offsets.append(c[into])
    if not rows:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    return np.concatenate(rows), np.concatenate(offsets)
