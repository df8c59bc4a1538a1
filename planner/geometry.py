"""Small angle and vector helpers shared by the planner modules (radians throughout)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "FloatArray",
    "wrap_pi",
    "wrap_pi_float",
    "signed_angle",
    "signed_angle_float",
    "unit",
    "angle_of",
    "segment_distance",
    "difference_arc",
    "TWO_PI",
    "take_rows",
    "take_cells",
    "mod_two_pi",
]

FloatArray = npt.NDArray[np.float64]
TWO_PI = 2.0 * math.pi


def take_rows(values: npt.NDArray[Any], idx: Any) -> npt.NDArray[Any]:
    """``values[idx]`` for an index along the first axis. For integer and boolean index
    arrays numpy's ``take`` and ``compress`` give the same elements several times faster
    than indexing does when ``values`` has more than one dimension (3 ms against 0.4 ms
    for 200,000 rows of (N, 2)); any other index is indexing."""
    if isinstance(idx, np.ndarray):
        if idx.dtype.kind in "iu":
            return values.take(idx, axis=0)
        if idx.dtype == np.bool_ and idx.shape == values.shape[:1]:
            return values.compress(idx, axis=0)
    return np.asarray(values[idx])


def take_cells(
    values: npt.NDArray[Any], rows: npt.NDArray[np.int64], cols: npt.NDArray[np.int64]
) -> npt.NDArray[Any]:
    """``values[rows, cols]`` for a matrix ``(R, M, ...)`` and integer index arrays: through
    ``take`` on the flattened matrix where that is a view (the same elements, faster).
    Each index must lie within its axis: a column past the end would read the next row."""
    if not values.flags.c_contiguous:
        return np.asarray(values[rows, cols])
    flat = values.reshape(values.shape[0] * values.shape[1], *values.shape[2:])
    out: npt.NDArray[Any] = flat.take(rows * values.shape[1] + cols, axis=0)
    return out


def _fold_two_pi(out: FloatArray) -> None:
    """``out % TWO_PI`` in place, but for the sign of a zero. For a positive divisor
    np.remainder is fmod, plus the divisor where that is negative: the same steps done in
    one buffer take less time, and the float modulus is among the dearest steps of the
    planner."""
    np.fmod(out, TWO_PI, out=out)
    np.add(out, TWO_PI, out=out, where=out < 0)


def mod_two_pi(angle_rad: npt.ArrayLike) -> FloatArray:
    """``angle_rad % TWO_PI`` (in [0, 2 pi)), bit for bit."""
    out = np.array(angle_rad, dtype=np.float64)
    _fold_two_pi(out)
    out += 0.0  # np.remainder's zeros are +0: -0.0 + 0.0 is +0.0, nothing else changes
    return out


def wrap_pi(angle_rad: npt.ArrayLike) -> FloatArray:
    """Wrap angles into [-pi, pi). ``(n,) float -> (n,) float``."""
    out = np.array(angle_rad, dtype=np.float64)
    out += math.pi
    _fold_two_pi(out)  # (a zero's sign goes with the pi subtracted)
    out -= math.pi
    return out


def wrap_pi_float(angle_rad: float) -> float:
    """``wrap_pi`` of one Python float, bit for bit, without numpy's per-call cost."""
    return (angle_rad + math.pi) % TWO_PI - math.pi


def signed_angle(angle_rad: npt.ArrayLike) -> FloatArray:
    """Wrap angles into (-pi, pi], the range of a signed angle between two directions:
    ``wrap_pi`` with -pi taken as +pi. ``(n,) float -> (n,) float``."""
    a = wrap_pi(angle_rad)
    return np.asarray(np.where(a == -math.pi, math.pi, a), dtype=np.float64)


def signed_angle_float(angle_rad: float) -> float:
    """``signed_angle`` of one Python float, bit for bit."""
    a = wrap_pi_float(angle_rad)
    return math.pi if a == -math.pi else a


def unit(angle_rad: npt.ArrayLike) -> FloatArray:
    """Unit vectors for angles counter-clockwise from +x. ``(...) -> (..., 2)``."""
    a = np.asarray(angle_rad, dtype=np.float64)
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


def angle_of(vectors: npt.ArrayLike) -> FloatArray:
    """Direction angles of 2D vectors. ``(..., 2) -> (...)``, in (-pi, pi]."""
    v = np.asarray(vectors, dtype=np.float64)
    return np.asarray(np.arctan2(v[..., 1], v[..., 0]), dtype=np.float64)


def _point_segment_distance(p: FloatArray, s0: FloatArray, s1: FloatArray) -> FloatArray:
    dx, dy = s1[..., 0] - s0[..., 0], s1[..., 1] - s0[..., 1]
    rx, ry = p[..., 0] - s0[..., 0], p[..., 1] - s0[..., 1]
    dd = dx * dx + dy * dy
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.clip(np.where(dd > 0, (rx * dx + ry * dy) / dd, 0.0), 0.0, 1.0)
    return np.asarray(np.hypot(rx - f * dx, ry - f * dy))


def segment_distance(a0: FloatArray, a1: FloatArray, b0: FloatArray, b1: FloatArray) -> FloatArray:
    """Distance between segments ``[a0, a1]`` and ``[b0, b1]`` (``(..., 2)``, broadcast)
    that do not cross, as edges of a simple slice never do: the least of the four
    end-to-segment distances."""
    return np.asarray(
        np.minimum(
            np.minimum(_point_segment_distance(a0, b0, b1), _point_segment_distance(a1, b0, b1)),
            np.minimum(_point_segment_distance(b0, a0, a1), _point_segment_distance(b1, a0, a1)),
        )
    )


def difference_arc(
    x0: FloatArray,
    x1: FloatArray,
    y0: FloatArray,
    y1: FloatArray,
    sign: npt.ArrayLike = 1.0,
) -> tuple[FloatArray, FloatArray]:
    """Middle and half-width (radians) of the arc of directions of ``sign * (x - y)`` for
    x on ``[x0, x1]`` and y on ``[y0, y1]`` (``(..., 2)``, broadcast; ``sign`` broadcasts
    against the leading shape).

    When the segments are apart, the differences form a parallelogram that misses the
    origin, so its directions span less than pi and are bounded by its four corners.
    """
    k = np.asarray(sign, dtype=np.float64)[..., None]
    w = [k * (xi - yj) for xi in (x0, x1) for yj in (y0, y1)]
    w0x, w0y = w[0][..., 0], w[0][..., 1]
    # the angle of each corner from the first one, in (-pi, pi]
    rel = [
        np.arctan2(w0x * wk[..., 1] - w0y * wk[..., 0], w0x * wk[..., 0] + w0y * wk[..., 1])
        for wk in w[1:]
    ]
    lo = np.minimum(np.minimum(rel[0], rel[1]), np.minimum(rel[2], 0.0))
    hi = np.maximum(np.maximum(rel[0], rel[1]), np.maximum(rel[2], 0.0))
    return np.arctan2(w0y, w0x) + 0.5 * (lo + hi), 0.5 * (hi - lo)
