"""From an axis (direction, offset) back to contact points on the pieces."""

from __future__ import annotations

import math

import numpy as np

from planner.geometry import FloatArray
from planner.lines import ContactPiece

__all__ = ["point_on_piece"]


def point_on_piece(piece: ContactPiece, psi_rad: float, c: float, com: FloatArray) -> FloatArray:
    """The point of ``piece`` on the line with direction ``psi_rad`` and offset ``c``."""
    if piece.is_point:
        return np.asarray(piece.start, dtype=np.float64)
    # Python floats: the same arithmetic as on the arrays, without numpy's per-call cost
    s, co = math.sin(psi_rad), math.cos(psi_rad)
    sx, sy = float(piece.start[0]), float(piece.start[1])
    ex, ey = float(piece.end[0]), float(piece.end[1])
    cx, cy = float(com[0]), float(com[1])
    c0 = -s * (sx - cx) + co * (sy - cy)
    c1 = -s * (ex - cx) + co * (ey - cy)
    if c1 == c0:
        return np.array([sx, sy])
    lam = min(1.0, max(0.0, (c - c0) / (c1 - c0)))
    return np.array([sx + lam * (ex - sx), sy + lam * (ey - sy)])
