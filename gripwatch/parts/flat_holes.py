"""Filling the holes whose rim lies in a plane: a missing end face, or a hole in a face.

trimesh's ``repair.fill_holes`` closes holes of three and four edges only, so a cylinder
exported without its 64-sided top cap stayed open and its com fell back to the surface
centroid, 2 mm low on a 40 mm cylinder. A rim that lies in a plane bounds one planar
polygon, triangulated here in that plane on the rim's own vertices (shapely's
constrained Delaunay triangulation) and wound against the rim.

That the missing surface is that polygon is a guess, and a planar rim alone does not
make it a good one: a ball with its top cut off has a circle for a rim, and a flat patch
would leave out the dome. So a rim is filled only where the faces along it either lie in
its plane (a hole in a flat face) or meet it square (an end face missing from an
extrusion, a cylinder's cap), within :data:`SQUARE_DEG`. A rim that is not planar, not
bordered so, crosses itself, or shares a vertex with another rim is left as it is.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import shapely
from numpy.typing import NDArray

from gripwatch.parts.topology import open_half_edges

__all__ = ["fill_flat_holes"]

MAX_RIM_EDGES = 200_000  # beyond it a mesh is too open to be closed this way
SQUARE_DEG = 1.0  # how far a bordering face may turn from the rim's plane, or from square


def _loops(rim: NDArray[np.int64]) -> Iterator[list[int]]:
    """Each simple closed chain of rim edges, as its vertices in order."""
    tails, counts = np.unique(rim[:, 0], return_counts=True)
    branching = set(tails[counts > 1].tolist())
    nxt = {int(a): int(b) for a, b in rim.tolist() if a not in branching}
    seen: set[int] = set()
    for start in list(nxt):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        v = nxt.get(start)
        while v is not None and v != start and v not in seen:
            loop.append(v)
            seen.add(v)
            v = nxt.get(v)
        if v == start and len(loop) >= 3:
            yield loop


def _bordered_square(normal: NDArray[np.float64], border: NDArray[np.float64]) -> bool:
    """Whether every face along the rim (unit normals ``border``) lies in the rim's plane
    or meets it square."""
    cos = np.abs(border @ normal)
    limit = np.sin(np.radians(SQUARE_DEG))
    return bool(np.all((cos <= limit) | (cos >= np.cos(np.radians(SQUARE_DEG)))))


def _patch(
    vertices: NDArray[np.float64], loop: list[int], border: NDArray[np.float64], flat: float
) -> NDArray[np.int64] | None:
    """The triangles closing ``loop`` when it lies within ``flat`` of a plane that the
    faces along it (unit normals ``border``) lie in or meet square, else None."""
    points = vertices[loop]
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    if np.abs((points - centre) @ vt[2]).max() > flat or not _bordered_square(vt[2], border):
        return None
    xy = (points - centre) @ vt[:2].T
    ring = shapely.Polygon(xy)
    if not ring.is_valid or ring.area <= 0:
        return None
    index = {(float(x), float(y)): k for k, (x, y) in enumerate(xy)}
    triangles = []
    for tri in shapely.get_parts(shapely.constrained_delaunay_triangles(ring)):
        corners = [index.get((float(x), float(y))) for x, y in list(tri.exterior.coords)[:3]]
        if any(c is None for c in corners):
            return None  # a point the loop does not have: no patch on its own vertices
        triangles.append(corners)
    tris = np.asarray(triangles, dtype=np.int64)
    a, b, c = xy[tris[:, 0]], xy[tris[:, 1]], xy[tris[:, 2]]
    area2 = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    # the rim runs a -> b; the patch needs b -> a: wound against the loop's own turn
    x, y = xy[:, 0], xy[:, 1]
    loop_area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    flip = np.sign(area2) == np.sign(loop_area2)
    tris[flip] = tris[flip][:, ::-1]
    return np.asarray(loop, dtype=np.int64)[tris]


def fill_flat_holes(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], flat: float
) -> tuple[NDArray[np.int64], list[list[int]]]:
    """Close every simple hole whose rim lies within ``flat`` of a plane.

    Parameters
    ----------
    vertices : (n, 3) float64, merged
    faces : (m, 3) int64, no degenerate faces, wound consistently
    flat : how far a rim vertex may lie off the rim's plane, in the units of ``vertices``

    Returns
    -------
    faces : the faces, with the patches appended
    rims : the vertices of each rim filled
    """
    if len(faces) == 0:
        return faces, []
    open_, ends = open_half_edges(faces)
    rim, rim_face = ends[open_], open_ // 3
    if len(rim) == 0 or len(rim) > MAX_RIM_EDGES:
        return faces, []
    tri = vertices[faces[rim_face]]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    unit = cross / np.where(length > 0, length, 1.0)
    # each rim vertex starts one rim edge (branching rims are not filled): its face
    normal_of = dict(zip(rim[:, 0].tolist(), unit, strict=True))
    patches, rims = [], []
    for loop in _loops(rim):
        border = np.asarray([normal_of[v] for v in loop])
        patch = _patch(vertices, loop, border, flat)
        if patch is not None:
            patches.append(patch)
            rims.append(loop)
    if not patches:
        return faces, []
    return np.concatenate([faces, *patches]), rims
