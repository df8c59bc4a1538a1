"""The epsilon stay-out rule: where on each feature a contact may lie (docs/grip-model.md).

Every contact must be at least ``epsilon`` (Euclidean) from every corner of the slice,
not only from its own edge's ends. An edge therefore keeps zero or more closed pieces;
a reflex vertex is allowed or not.
"""

from __future__ import annotations

import numpy as np

from planner.geometry import FloatArray
from planner.slice_model import SliceModel

__all__ = ["contact_pieces"]

_CHUNK = 256
_MARGIN_REL = 1e-13


def _removed_intervals(
    start: FloatArray, direction: FloatArray, corners: FloatArray, radius: float
) -> tuple[FloatArray, FloatArray]:
    """Parameter intervals ``(lo, hi)`` of each edge inside each corner's disk, ``(E, C)``.

    Non-intersecting disks give ``lo > hi``.
    """
    rel = corners[None, :, :] - start[:, None, :]  # (E, C, 2): from each edge's start
    a = np.einsum("ij,ij->i", direction, direction)[:, None]
    length = np.sqrt(a)
    # the foot of the perpendicular from the corner, and the corner's distance from the
    # edge's line, each from one product: the textbook quadratic's b*b - 4ac cancels
    # catastrophically for a small disk on a long edge (1e-10 of a 200 long edge at
    # epsilon 0.01), far above the disks' rounding margin
    foot = np.einsum("ecj,ej->ec", rel, direction) / a
    height = (rel[..., 0] * direction[:, None, 1] - rel[..., 1] * direction[:, None, 0]) / length
    room = (radius - np.abs(height)) * (radius + np.abs(height))
    half = np.sqrt(np.maximum(room, 0.0)) / length
    lo = np.where(room > 0, foot - half, 1.0)
    hi = np.where(room > 0, foot + half, 0.0)
    return lo, hi


def contact_pieces(model: SliceModel, epsilon: float) -> list[list[tuple[FloatArray, FloatArray]]]:
    """Allowed contact pieces per feature: ``pieces[f] = [(start (2,), end (2,)), ...]``.

    A reflex vertex's piece, when allowed, has ``start == end``. Distances exactly
    ``epsilon`` from a corner are allowed (the rule says "at least").
    """
    n_f = model.n_features
    pieces: list[list[tuple[FloatArray, FloatArray]]] = [[] for _ in range(n_f)]
    # a contact exactly epsilon from a corner is allowed: the disks shrink by a rounding
    # margin of the slice's scale, so that such a point (the middle of an edge 2 epsilon
    # long, say) survives the coordinates' rounding in any frame; far from the origin that
    # rounding is the coordinates' own (a tube's inner corners exactly epsilon from its
    # outer ones, 1e4 away, measured 1.5e-12 closer than epsilon, above 1e-13 of its size)
    place = 4.0 * float(np.finfo(np.float64).eps) * float(np.max(np.abs(model.edge_start)))
    radius = max(epsilon - max(_MARGIN_REL * model.diag, place), 0.0)
    corners = model.corners
    edge_idx = np.flatnonzero(model.feat_edge >= 0)
    for lo_i in range(0, len(edge_idx), _CHUNK):
        chunk = edge_idx[lo_i : lo_i + _CHUNK]
        start = model.feat_start[chunk]
        direction = model.feat_end[chunk] - start
        if epsilon > 0 and len(corners):
            lo, hi = _removed_intervals(start, direction, corners, radius)
        else:
            lo = np.ones((len(chunk), 0))
            hi = np.zeros((len(chunk), 0))
        for row, f in enumerate(chunk):
            cut = (hi[row] > 0.0) & (lo[row] < 1.0) & (hi[row] > lo[row])
            spans = sorted(zip(lo[row][cut], hi[row][cut], strict=True))
            at = 0.0
            kept: list[tuple[float, float]] = []
            for s_lo, s_hi in spans:
                if s_lo > at:
                    kept.append((at, min(s_lo, 1.0)))
                at = max(at, s_hi)
                if at >= 1.0:
                    break
            if at <= 1.0:
                kept.append((at, 1.0))
            for k_lo, k_hi in kept:
                if k_hi >= k_lo:
                    pieces[f].append(
                        (start[row] + k_lo * direction[row], start[row] + k_hi * direction[row])
                    )
    vert_idx = np.flatnonzero(model.feat_vertex >= 0)
    if len(vert_idx):
        points = model.feat_start[vert_idx]
        if epsilon > 0 and len(corners):
            d2 = ((points[:, None, :] - corners[None, :, :]) ** 2).sum(axis=2)
            ok = (d2 >= radius**2).all(axis=1)
        else:
            ok = np.ones(len(vert_idx), dtype=bool)
        for f, allowed in zip(vert_idx, ok, strict=True):
            if allowed:
                pieces[f].append((model.feat_start[f], model.feat_start[f]))
    return pieces
