"""Contact pieces, one at a time (``ContactPiece``) and laid out by row (``ContactRows``).

A piece also carries the corner wedges it reaches: the material wedges of its own reflex
vertices (a reflex vertex contact is its own), and of other rings' vertices where their
ring touches the piece. A jaw path leaving the contact there can enter the material at
once, crossing no edge and passing no other vertex, so the exact evaluation
(``planner.jaw_blocking``) tests those wedges itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from planner.errors import InvalidGeometryError
from planner.geometry import FloatArray, take_rows

__all__ = ["MAX_WEDGES", "ContactPiece", "ContactRows", "Wedge", "wedge_side_directions"]

BoolArray = npt.NDArray[np.bool_]

# (x, y, material wedge start, material wedge width), radians
Wedge = tuple[float, float, float, float]
_NO_WEDGE: Wedge = (math.nan, math.nan, math.nan, math.nan)
# wedges per piece: its two ends, each with its own vertex and one touching ring's
MAX_WEDGES = 4
_PACKED = 11 + 4 * MAX_WEDGES


@dataclass(frozen=True, slots=True)
class ContactPiece:
    """An allowed contact region: a sub-segment of an edge, or a reflex vertex.

    ``line_start``/``line_end`` are the whole edge (for a stable slope); for a vertex all
    four points coincide. ``feature`` is the feature index, ``edge`` the edge index (-1
    for a vertex) and ``vertices`` the vertex indices the contact owns (ignored as
    blockers). ``wedges`` (at most ``MAX_WEDGES``) are the corner wedges the piece
    reaches (see the module docstring).
    """

    feature: int
    start: FloatArray
    end: FloatArray
    line_start: FloatArray
    line_end: FloatArray
    edge: int
    vertices: tuple[int, ...]
    wedges: tuple[Wedge, ...] = ()
    # everything ContactRows needs, as one tuple of floats: stacking many pieces is then
    # a single array conversion (a plan stacks hundreds of thousands)
    packed: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        verts = (list(self.vertices) + [-1, -1])[:2]
        if len(self.wedges) > MAX_WEDGES:
            at = ", ".join(f"({w[0]:g}, {w[1]:g})" for w in self.wedges)
            raise InvalidGeometryError(
                f"more than {MAX_WEDGES} corners meet one contact (three or more rings "
                "touch at one point)",
                f"at {at}",
            )
        ends = list(self.wedges) + [_NO_WEDGE] * (MAX_WEDGES - len(self.wedges))
        packed = (
            *(float(x) for x in self.start),
            *(float(x) for x in self.end),
            *(float(x) for x in self.line_start),
            *(float(x) for x in self.line_end),
            float(self.edge),
            float(verts[0]),
            float(verts[1]),
            *(x for end in ends for x in end),
        )
        object.__setattr__(self, "packed", packed)

    @property
    def is_point(self) -> bool:
        return self.edge < 0


@dataclass(frozen=True, slots=True)
class ContactRows:
    """Contact pieces laid out by row, for evaluating many (pair, direction) rows at once.

    ``vertices`` is ``(R, 2)`` with -1 padding; ``wedge`` ``(R, MAX_WEDGES, 4)`` holds
    the corner wedges as ``Wedge`` rows, NaN where none; the other fields as in
    ContactPiece.
    """

    start: FloatArray  # (R, 2)
    end: FloatArray
    line_start: FloatArray
    line_end: FloatArray
    is_point: BoolArray  # (R,)
    edge: npt.NDArray[np.int64]  # (R,)
    vertices: npt.NDArray[np.int64]  # (R, 2)
    wedge: FloatArray  # (R, MAX_WEDGES, 4)

    @staticmethod
    def stack(pieces: list[ContactPiece]) -> ContactRows:
        # a plan's grips share a few hundred pieces: each distinct piece is converted once
        # (converting 29,000 tuples of 27 floats took 50 ms, taking their rows 2 ms)
        first: dict[int, int] = {}
        distinct: list[ContactPiece] = []
        at = []
        for pc in pieces:
            k = first.get(id(pc))  # ids are unique: ``pieces`` keeps every piece alive
            if k is None:
                k = first[id(pc)] = len(distinct)
                distinct.append(pc)
            at.append(k)
        packed = np.array([pc.packed for pc in distinct], dtype=np.float64)
        table = packed.reshape(-1, _PACKED).take(np.asarray(at, dtype=np.int64), axis=0)
        edge = table[:, 8].astype(np.int64)
        return ContactRows(
            start=table[:, 0:2],
            end=table[:, 2:4],
            line_start=table[:, 4:6],
            line_end=table[:, 6:8],
            is_point=edge < 0,
            edge=edge,
            vertices=table[:, 9:11].astype(np.int64),
            wedge=table[:, 11:].reshape(-1, MAX_WEDGES, 4),
        )

    def expand(self) -> ContactRows:
        """The rows with an axis inserted after the first, to broadcast against ``(R, K)``."""
        return ContactRows(
            self.start[:, None, :],
            self.end[:, None, :],
            self.line_start[:, None, :],
            self.line_end[:, None, :],
            self.is_point[:, None],
            self.edge[:, None],
            self.vertices[:, None, :],
            self.wedge[:, None, :, :],
        )

    def take(self, idx: npt.NDArray[np.int64]) -> ContactRows:
        return ContactRows(
            take_rows(self.start, idx),
            take_rows(self.end, idx),
            take_rows(self.line_start, idx),
            take_rows(self.line_end, idx),
            take_rows(self.is_point, idx),
            take_rows(self.edge, idx),
            take_rows(self.vertices, idx),
            take_rows(self.wedge, idx),
        )


def wedge_side_directions(a: ContactRows, b: ContactRows) -> FloatArray:
    """Force directions at which a jaw path leaves a corner wedge of ``a`` (along ``-u``)
    or of ``b`` (along ``+u``) exactly along one of the wedge's sides: where the rule on
    the wedges starts or stops blocking. ``(R, 4 * MAX_WEDGES)``, NaN where none."""
    sides = []
    for rows, turn in ((a, -math.pi), (b, 0.0)):
        start, width = rows.wedge[..., 2], rows.wedge[..., 3]
        sides += [start + turn, start + width + turn]
    return np.concatenate(sides, axis=-1)
