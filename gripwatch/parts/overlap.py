"""Bodies of a closed mesh that overlap in space: how much, and the solid of their union.

The divergence theorem adds the bodies' signed volumes, so material two bodies share
counts twice in the volume, the mass and the com (`cycloidal.ply`: 1.7 % of its
volume). manifold3d, already installed for trimesh's polygon work, unites the bodies
exactly. Its coordinates are single precision, taken about the bounding box's centre, so
the union's com is good to some 1e-7 of the part's size: it is used only when the bodies
share more than :data:`MIN_SHARE` of their volume, and rounding never moves a com of
bodies that merely touch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gripwatch.parts.mass import volume_integrals
from gripwatch.parts.topology import body_bounds, bounds

__all__ = ["Union", "MIN_SHARE", "union_of_bodies"]

MIN_SHARE = 1e-4  # of the bodies' summed volume: below it, overlap is rounding or contact
_MAX_PAIRS = 20_000_000  # box pairs compared at most (some 1 GB of temporaries beyond)


@dataclass(frozen=True, slots=True)
class Union:
    """Bodies that overlap: the volume they share (counted twice by the summed integrals),
    its share of the overlapping bodies' summed volume, and the volume and com of the
    union of all bodies."""

    shared_volume: float
    share: float
    volume: float
    center: NDArray[np.float64]


def _in_overlapping_boxes(
    low: NDArray[np.float64], high: NDArray[np.float64], slack: float
) -> NDArray[np.bool_]:
    """The bodies whose bounding box overlaps another's by more than ``slack`` along
    every axis: only those can share material (boxes that only touch hold bodies that
    only touch). Sweep and prune along x: only boxes whose x ranges overlap are paired."""
    n = len(low)
    order = np.argsort(low[:, 0], kind="stable")
    lo, hi = low[order], high[order]
    # after box k in x order, the boxes starting before it ends (by more than the slack)
    ends = np.searchsorted(lo[:, 0], hi[:, 0] - slack, side="left")
    counts = np.maximum(ends - np.arange(n) - 1, 0)
    total = int(counts.sum())
    if total > _MAX_PAIRS:  # boxes piled on each other: every body may overlap
        return np.ones(n, dtype=np.bool_)
    first = np.repeat(np.arange(n), counts)
    offsets = np.repeat(np.cumsum(counts) - counts, counts)
    second = first + 1 + (np.arange(total) - offsets)
    apart = np.minimum(hi[first], hi[second]) - np.maximum(lo[first], lo[second])
    meet = np.all(apart > slack, axis=1)
    out = np.zeros(n, dtype=np.bool_)
    out[order[first[meet]]] = True
    out[order[second[meet]]] = True
    return out


def union_of_bodies(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    body: NDArray[np.int64],
    body_volumes: NDArray[np.float64],
) -> Union | None:
    """The union of a closed mesh's bodies when they share more than MIN_SHARE of their
    volume, else None. None too when it cannot be told: a body wound inward (a cavity),
    or one that is not a 2-manifold, which manifold3d refuses."""
    bodies = len(body_volumes)
    if bodies < 2 or not bool(np.all(body_volumes > 0)):
        return None
    tri = vertices[faces]
    low, high = body_bounds(tri, body, bodies)
    lo, hi = bounds(vertices)
    involved = _in_overlapping_boxes(low, high, 1e-6 * float(np.linalg.norm(hi - lo)))
    if not involved.any():  # bodies apart or touching: the common case, and free
        return None
    import manifold3d  # only here: a few parts need it

    origin = (lo + hi) / 2.0
    shifted = (vertices - origin).astype(np.float32)
    solids = []
    order = np.argsort(body, kind="stable")
    starts = np.searchsorted(body[order], np.arange(bodies + 1))
    for k in np.flatnonzero(involved):
        own = faces[order[starts[k] : starts[k + 1]]]
        used, local = np.unique(own, return_inverse=True)
        mesh = manifold3d.Mesh(
            vert_properties=shifted[used], tri_verts=local.reshape(-1, 3).astype(np.uint32)
        )
        solid = manifold3d.Manifold(mesh)
        if solid.status() != manifold3d.Error.NoError:
            return None
        solids.append(solid)
    united = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add)
    summed = float(sum(s.volume() for s in solids))
    shared = summed - float(united.volume())
    if not shared > MIN_SHARE * summed:
        return None
    out = united.to_mesh()
    union_v = np.asarray(out.vert_properties[:, :3], dtype=np.float64)
    joined = volume_integrals(union_v, np.asarray(out.tri_verts, dtype=np.int64))
    # the bodies not involved add as they are, in double precision
    alone = ~involved[body]
    rest = volume_integrals(vertices, faces[alone]) if alone.any() else None
    share = shared / summed
    if rest is None:
        return Union(shared, share, joined.volume, joined.center + origin)
    volume = joined.volume + rest.volume
    center = (joined.volume * (joined.center + origin) + rest.volume * rest.center) / volume
    return Union(shared, share, volume, center)
