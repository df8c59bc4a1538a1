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
    s, co = math.sin(psi_rad), math.cos(psi_rad)

    def offset(x: FloatArray) -> float:
        return float(-s * (x[0] - com[0]) + co * (x[1] - com[1]))

    c0, c1 = offset(piece.start), offset(piece.end)
    if c1 == c0:
        return np.asarray(piece.start, dtype=np.float64)
    lam = min(1.0, max(0.0, (c - c0) / (c1 - c0)))
    return np.asarray(piece.start + lam * (piece.end - piece.start), dtype=np.float64)
