"""How the bodies of a closed mesh must be wound: which are cavities, which inside out.

A closed body wound inward encloses negative volume. Inside another body that is what a
cavity is (the inner wall of a hollow part): the solid is the outer body less the
cavity, and the signed volumes already add up to it. Anywhere else it is a body exported
inside out, to be turned outward. A mirrored export winds everything the other way, so a
hollow part's outer wall comes inward and its cavity's wall outward: a body that lies in
no other and is wound inward is turned together with every body inside it.

Which body lies in which is told by the generalized winding number of one body at a
point just inside another (1 or -1 inside a closed body, 0 outside it), only for the
bodies whose bounding box holds that point: the others add exactly 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gripwatch.parts.topology import body_bounds

__all__ = ["Orientation", "orientation", "winding_number"]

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


@dataclass(frozen=True, slots=True)
class Orientation:
    """Per body: ``turn`` (its winding must be reversed) and ``cavity`` (it stays, or
    becomes, wound inward inside another body)."""

    turn: NDArray[np.bool_]
    cavity: NDArray[np.bool_]


class _Bodies:
    """The bodies of a closed mesh: their faces, bounding boxes and probe points."""

    def __init__(
        self, vertices: NDArray[np.float64], faces: NDArray[np.int64], body: NDArray[np.int64],
        volumes: NDArray[np.float64],
    ) -> None:
        self.vertices = vertices
        self.faces = faces
        n = len(volumes)
        order = np.argsort(body, kind="stable")
        self._order = order
        self._starts = np.searchsorted(body[order], np.arange(n + 1))
        tri = vertices[faces]
        self.low, self.high = body_bounds(tri, body, n)
        self.probes = _probes(tri, body, volumes)
        self._inside: dict[tuple[int, int], bool] = {}  # winding sums already made

    def faces_of(self, j: int) -> NDArray[np.int64]:
        return self.faces[self._order[self._starts[j] : self._starts[j + 1]]]

    def inside(self, rows: NDArray[np.int64], cols: NDArray[np.int64]) -> set[tuple[int, int]]:
        """The pairs (i, j), i in ``rows`` and j in ``cols`` (i != j), where body i's probe
        lies inside body j."""
        found: set[tuple[int, int]] = set()
        for at in range(0, len(rows), 256):
            r = rows[at : at + 256]
            pts = self.probes[r][:, None]
            boxed = np.all((self.low[cols][None] <= pts) & (pts <= self.high[cols][None]), axis=2)
            for i, k in zip(*np.nonzero(boxed), strict=True):
                pair = (int(r[i]), int(cols[k]))
                if pair[0] != pair[1] and self._holds(*pair):
                    found.add(pair)
        return found

    def _holds(self, i: int, j: int) -> bool:
        """Body i's probe is inside body j (asked again for the bodies still wound inward
        after the turns: computed once)."""
        if (i, j) not in self._inside:
            w = winding_number(self.probes[i], self.vertices, self.faces_of(j))
            self._inside[(i, j)] = abs(w) > 0.5
        return self._inside[(i, j)]


def _probes(
    tri: NDArray[np.float64], body: NDArray[np.int64], volumes: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per body, a point just inside the region it encloses: off the centroid of its
    largest face by 1e-4 of that face's size, against the face's normal for a body wound
    outward, along it for one wound inward. On the face itself the point could lie on
    another body (a plate resting on a block), where the winding number is 0.5."""
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(cross, axis=1)
    order = np.lexsort((area, body))  # by body, then area: each body's largest is last
    last = order[np.flatnonzero(np.r_[body[order][1:] != body[order][:-1], True])]
    face = np.empty(len(volumes), dtype=np.int64)
    face[body[last]] = last
    step = -1e-4 / np.sqrt(area[face]) * np.sign(volumes)
    points: NDArray[np.float64] = tri[face].mean(axis=1) + step[:, None] * cross[face]
    return points


def orientation(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    body: NDArray[np.int64],
    body_volumes: NDArray[np.float64],
) -> Orientation:
    """Which bodies to turn and which are cavities, for a closed mesh (every body closed).

    Looked at only when some body encloses negative volume (the caller's test): a body
    that lies in no other and is wound inward is turned with every body inside it (a
    mirrored export); then a body wound inward is a cavity where the bodies around it,
    as wound now, hold it in their solid (their signed count is 1 or more: also for a
    cavity in an island in another cavity, 1 - 1 + 1), and is turned elsewhere (alone, or
    loose in a cavity: 1 - 1).
    """
    found = _Bodies(vertices, faces, body, body_volumes)
    every = np.arange(len(body_volumes))
    sign = np.where(body_volumes < 0, -1, 1)
    negative = np.flatnonzero(sign < 0)
    held = {i for i, _ in found.inside(negative, every)}
    tops = np.array([b for b in negative.tolist() if b not in held], dtype=np.int64)
    turn = np.zeros(len(sign), dtype=bool)
    turn[tops] = True
    for i, _ in found.inside(every, tops):
        turn[i] = True
    sign = np.where(turn, -sign, sign)
    now_negative = np.flatnonzero(sign < 0)
    around = np.zeros(len(sign), dtype=np.int64)  # the others' winding at each probe
    for i, j in found.inside(now_negative, every):
        around[i] += sign[j]
    cavity = (sign < 0) & (around >= 1)
    turn ^= (sign < 0) & ~cavity
    return Orientation(turn=turn, cavity=cavity)
