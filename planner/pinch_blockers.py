"""The edges and vertices that block jaw paths, with the points where rings of one polygon
touch (pinches) made exact.

Rings of one polygon may touch at isolated points: a hole at its outer ring, two holes at
a point. A path from a hole through such a point to the outside (or into the other hole)
only touches the material there, and so it must not be blocked. Judged ring by ring it
is: each vertex's own wedge holds directions that are no material at all (those of the
other ring's side), and a path through a point in the middle of an edge crosses that
edge.

So, in the blockers only (the slice's features, contact pieces and feature ids stay as
they are):

- an edge with a vertex of another ring of its polygon on its interior (a hole's corner
  on the middle of an outer edge, say) is split there, into pieces that keep the edge's
  id, and the split point becomes a vertex whose material wedge is the half-plane left of
  the edge;
- at every point where vertices of two or more rings of one polygon meet (now including
  those split points), the material is the intersection of their wedges, which falls in
  one piece per vertex: each vertex keeps the piece that starts where its own wedge
  starts (``shared_wedges``);
- the certificate's runs of edges (``planner.blocked_arcs``) stop at such points, since a
  line crossing a ring's chain there need not enter the material.

Other islands touching there keep their own wedges: their material only adds to it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely

from planner.contact_rows import Wedge
from planner.geometry import TWO_PI, FloatArray
from planner.lines import Blockers
from planner.slice_model import SliceModel

__all__ = [
    "Pinch",
    "PinchLayout",
    "pinch_groups",
    "pinch_layout",
    "shared_wedges",
    "split_points",
]

IntArray = npt.NDArray[np.int64]


def split_points(model: SliceModel, tol: float) -> tuple[IntArray, IntArray]:
    """``(edges, vertices)``: each vertex of a ring lying within ``tol`` of the interior of
    an edge of another ring of the same polygon (farther than ``tol`` from its ends)."""
    none = np.zeros(0, dtype=np.int64)
    if len(model.rings) < 2:
        return none, none
    lines = shapely.linestrings(np.stack([model.edge_start, model.edge_end], axis=1))
    points = shapely.points(model.edge_start)
    vert, edge = shapely.STRtree(lines).query(points, predicate="dwithin", distance=tol)
    polygon = np.array([r.polygon_id for r in model.rings])
    r_v, r_e = model.edge_ring[vert], model.edge_ring[edge]
    same = (polygon[r_v] == polygon[r_e]) & (r_v != r_e)
    vert, edge = vert[same], edge[same]
    x = model.edge_start[vert]
    off_ends = np.hypot(*(x - model.edge_start[edge]).T) > tol
    off_ends &= np.hypot(*(x - model.edge_end[edge]).T) > tol
    return edge[off_ends].astype(np.int64), vert[off_ends].astype(np.int64)


@dataclass(frozen=True, slots=True)
class _Table:
    """The edges with the split ones in pieces: the slice's edges first (a split edge
    keeps its first piece), then the other pieces. Vertex ``i`` is the start of edge
    ``i``; ``parent`` is the slice's edge each one is a piece of."""

    start: FloatArray
    end: FloatArray
    ring: IntArray
    parent: IntArray
    next_edge: IntArray
    prev_edge: IntArray
    wedge_start: FloatArray
    wedge_width: FloatArray


def _split_table(model: SliceModel, next_edge: IntArray, tol: float) -> _Table:
    """The blockers' edge table, each edge split at the points ``split_points`` finds
    (points along one edge within ``tol`` of each other split it once)."""
    start, end = model.edge_start.copy(), model.edge_end.copy()
    ring, parent = model.edge_ring.copy(), np.arange(len(start))
    nxt, prev = next_edge.copy(), model.prev_edge.copy()
    w_start, w_width = model.wedge_start_rad.copy(), model.wedge_width_rad.copy()
    edges, verts = split_points(model, tol)
    new: list[tuple[int, FloatArray]] = []  # (edge split, split point), in order along it
    for e in np.unique(edges).tolist():
        s, direction = model.edge_start[e], model.edge_end[e] - model.edge_start[e]
        at = model.edge_start[verts[edges == e]]
        for x in at[np.argsort((at - s) @ direction, kind="stable")]:
            if not new or new[-1][0] != e or np.hypot(*(x - new[-1][1])) > tol:
                new.append((e, x))
    if not new:
        return _Table(start, end, ring, parent, nxt, prev, w_start, w_width)
    n, k = len(start), len(new)
    e_of = np.array([e for e, _ in new], dtype=np.int64)
    x_of = np.array([x for _, x in new])
    ids = n + np.arange(k)
    # piece ids+i runs from its split point to the next split point of its edge, or to
    # the edge's end; the piece before it (the edge itself, or the previous piece) ends there
    last = np.r_[e_of[1:] != e_of[:-1], True]
    before = np.where(np.r_[True, last[:-1]], e_of, ids - 1)
    p_next = np.where(last, next_edge[e_of], ids + 1)
    end = np.r_[end, np.where(last[:, None], model.edge_end[e_of], np.roll(x_of, -1, axis=0))]
    end[before] = x_of
    nxt = np.r_[nxt, p_next]
    nxt[before] = ids
    prev = np.r_[prev, before]
    prev[p_next[last]] = ids[last]
    return _Table(
        np.r_[start, x_of],
        end,
        np.r_[ring, model.edge_ring[e_of]],
        np.r_[parent, e_of],
        nxt,
        prev,
        # the material at a point inside an edge: the half-plane on the edge's left
        np.r_[w_start, model.wedge_start_rad[e_of]],
        np.r_[w_width, np.full(k, np.pi)],
    )


def pinch_groups(
    points: FloatArray, ring: IntArray, polygon: IntArray, tol: float
) -> list[list[int]]:
    """The vertices (of ``points``, by index) meeting at each point where two or more
    rings of one polygon touch at a vertex of each: vertices within ``tol`` of each other,
    of one polygon and distinct rings. A point where a ring meets itself is left out."""
    if len(np.unique(ring)) < 2:
        return []
    pts = shapely.points(points)
    near, other = shapely.STRtree(pts).query(pts, predicate="dwithin", distance=tol)
    link = (near < other) & (polygon[near] == polygon[other]) & (ring[near] != ring[other])
    if not link.any():
        return []
    root: dict[int, int] = {}

    def find(i: int) -> int:
        while root.get(i, i) != i:
            i = root[i]
        return i

    for i, j in zip(near[link].tolist(), other[link].tolist(), strict=True):
        root[find(i)] = find(j)
    members: dict[int, list[int]] = {}
    for i in sorted(root.keys() | set(root.values())):
        members.setdefault(find(i), []).append(i)
    return [g for g in members.values() if len(set(ring[g].tolist())) == len(g)]


def shared_wedges(
    start: FloatArray, width: FloatArray, groups: list[list[int]]
) -> tuple[FloatArray, FloatArray, list[bool]]:
    """Every vertex's material wedge as a blocker ``(start, width)``: its own, but at a
    point where rings meet (``pinch_groups``) the material is the intersection of the
    vertices' wedges. Each ring's non-material side there lies inside the others' wedges,
    so every vertex's wedge starts inside all the others, and the intersection is one
    piece per vertex: from its own start to the first end of a wedge. A group where that
    does not hold keeps its own wedges (which block more). The third value says, per
    group, whether it was shared."""
    start, width = start.copy(), width.copy()
    shared: list[bool] = []
    for group in groups:
        s, w = start[group], width[group]
        others = [[j for j in range(len(group)) if j != i] for i in range(len(group))]
        ok = all((s[i] - s[j]) % TWO_PI < w[j] for i in range(len(group)) for j in others[i])
        shared.append(ok)
        if not ok:
            continue
        for i, v in enumerate(group):
            width[v] = min([*((s[j] + w[j] - s[i]) % TWO_PI for j in others[i]), w[i]])
    return start, width, shared


@dataclass(frozen=True, slots=True)
class Pinch:
    """A point where rings of one polygon meet, and the material there: ``wedges`` is
    the intersection of the rings' wedges, one piece per vertex meeting there (split
    points included); ``vertices`` are the slice's own vertices among them."""

    polygon: int
    vertices: tuple[int, ...]
    wedges: tuple[Wedge, ...]


@dataclass(frozen=True, slots=True)
class PinchLayout:
    """The plan's blockers with its pinches: the material at each pinch for the contacts
    lying there (``planner.plan_context``)."""

    blockers: Blockers
    pinches: tuple[Pinch, ...]


def pinch_layout(model: SliceModel, next_edge: IntArray, tol: float) -> PinchLayout:
    """The plan's blockers: the slice's edges (split at pinches) and vertices (with the
    split points), their wedges shared at pinches, and each edge's next one along its
    ring for the certificate's runs, none across a pinch; and its pinches whose material
    is shared out exactly (a group ``shared_wedges`` leaves alone has no ``Pinch``)."""
    table = _split_table(model, next_edge, tol)
    polygon_of = np.array([r.polygon_id for r in model.rings], dtype=np.int64)
    polygon = polygon_of[table.ring]
    groups = pinch_groups(table.start, table.ring, polygon, tol)
    wedge_start, wedge_width, shared = shared_wedges(table.wedge_start, table.wedge_width, groups)
    run_next = table.next_edge.copy()
    for v in (v for group in groups for v in group):
        run_next[table.prev_edge[v]] = -1
    split = len(table.start) > len(model.edge_start)
    blockers = Blockers(
        table.start,
        table.end,
        table.start,
        wedge_start,
        wedge_width,
        edge_id=table.parent if split else None,
        edge_next=run_next,
    )
    n = len(model.edge_start)
    pinches = tuple(
        Pinch(
            int(polygon[group[0]]),
            tuple(v for v in group if v < n),
            tuple(
                (
                    float(table.start[v, 0]),
                    float(table.start[v, 1]),
                    float(wedge_start[v]),
                    float(wedge_width[v]),
                )
                for v in group
            ),
        )
        for group, ok in zip(groups, shared, strict=True)
        if ok
    )
    return PinchLayout(blockers, pinches)

