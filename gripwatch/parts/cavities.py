"""Which bodies of a closed mesh that enclose negative volume are cavities.

A closed body wound inward encloses negative volume. Inside another body that is what a
cavity is (the inner wall of a hollow part): the solid is the outer body less the
cavity, and the signed volumes already add up to it. Anywhere else it is a body exported
inside out, to be turned outward. The generalized winding number of the other bodies at
a point of the body tells the two apart: 1 inside the solid they bound, 0 outside it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["cavity_bodies", "winding_number"]

_FACES_PER_STEP = 262_144  # bounds the temporary arrays to some 50 MB


def winding_number(
    point: NDArray[np.float64], vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> float:
    """The generalized winding number of the triangles ``faces`` at ``point``: the sum of
    their signed solid angles over 4 pi (Van Oosterom and Strackee's formula), 1 inside
    a closed outward surface, 0 outside, -1 inside an inward one."""
    total = 0.0
    for start in range(0, len(faces), _FACES_PER_STEP):
        tri = vertices[faces[start : start + _FACES_PER_STEP]] - point  # (k, 3, 3)
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("ij,ij->i", a, b) * lc
            + np.einsum("ij,ij->i", a, c) * lb
            + np.einsum("ij,ij->i", b, c) * la
        )
        total += float(np.sum(np.arctan2(det, den)))
    return 2.0 * total / (4.0 * np.pi)


def _body_boxes(
    tri: NDArray[np.float64], body: NDArray[np.int64], bodies: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Each body's bounding box, ``(bodies, 3)`` lows and highs."""
    low = np.full((bodies, 3), np.inf)
    high = np.full((bodies, 3), -np.inf)
    np.minimum.at(low, body, tri.min(axis=1))
    np.maximum.at(high, body, tri.max(axis=1))
    return low, high


def cavity_bodies(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    body: NDArray[np.int64],
    body_volumes: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Per body: whether it encloses negative volume inside the solid that the other
    bodies bound (a cavity), judged at the centroid of its largest face.

    The other bodies' winding number there is about 1 around a cavity (also one in an
    island in another cavity: 1 - 1 + 1) and about 0 around a body that is inside out,
    alone or in a cavity; 0.5 is the boundary. Every body of a closed mesh is closed, so
    a body whose bounding box does not hold the point adds exactly 0: only the others
    are summed (a file exported inside out, all its bodies negative, costs nothing).
    """
    out = np.zeros(len(body_volumes), dtype=bool)
    negative = np.flatnonzero(body_volumes < 0)
    if not len(negative):
        return out
    tri = vertices[faces]
    low, high = _body_boxes(tri, body, len(body_volumes))
    area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    for b in negative.tolist():
        mine = np.flatnonzero(body == b)
        point = tri[mine[int(np.argmax(area[mine]))]].mean(axis=0)
        around = np.all((low <= point) & (point <= high), axis=1)
        around[b] = False
        if not around.any():
            continue
        out[b] = winding_number(point, vertices, faces[around[body]]) > 0.5
    return out
