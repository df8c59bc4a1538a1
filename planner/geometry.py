"""Small angle and vector helpers shared by the planner modules (radians throughout)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

__all__ = ["FloatArray", "wrap_pi", "wrap_pi_float", "unit", "angle_of", "TWO_PI"]

FloatArray = npt.NDArray[np.float64]
TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: npt.ArrayLike) -> FloatArray:
    """Wrap angles into [-pi, pi). ``(n,) float -> (n,) float``."""
    a = np.asarray(angle_rad, dtype=np.float64)
    return np.asarray((a + math.pi) % TWO_PI - math.pi, dtype=np.float64)


def wrap_pi_float(angle_rad: float) -> float:
    """``wrap_pi`` of one Python float, bit for bit, without numpy's per-call cost."""
    return (angle_rad + math.pi) % TWO_PI - math.pi


def unit(angle_rad: npt.ArrayLike) -> FloatArray:
    """Unit vectors for angles counter-clockwise from +x. ``(...) -> (..., 2)``."""
    a = np.asarray(angle_rad, dtype=np.float64)
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


def angle_of(vectors: npt.ArrayLike) -> FloatArray:
    """Direction angles of 2D vectors. ``(..., 2) -> (...)``, in (-pi, pi]."""
    v = np.asarray(vectors, dtype=np.float64)
    return np.asarray(np.arctan2(v[..., 1], v[..., 0]), dtype=np.float64)
