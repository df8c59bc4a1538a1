"""Repairing a mesh that is not a closed volume, and deciding whether to trust the result.

The steps, in order: merge vertices closer than 1e-6 of the part's bounding-box diagonal
(cracks left by exporters), drop duplicate faces (one of two copies wound alike; both of
a wall written once each way between two bodies), split edges at the vertices that lie
on them (T-junctions, :mod:`gripwatch.parts.t_junctions`), re-orient faces so neighbours
agree (trimesh's ``repair.fix_winding``), fill holes (trimesh's ``repair.fill_holes``,
which closes holes of three and four edges; then a hole of any size whose rim lies in a
plane, :mod:`gripwatch.parts.flat_holes`), and turn bodies that enclose negative volume
inside out (not the cavities: bodies wound inward inside another body).

A filled hole is a guess: ``fill_holes`` may report a closed mesh whose com is far off
(a corner of a box filled by a diagonal patch). The repaired com is trusted only when
the guess cannot matter much: however a hole is closed, the patch lies inside the convex
hull of its rim, so the volume at stake is at most the total volume of those hulls. The
repair is trusted when that is at most :data:`MAX_UNCERTAIN_VOLUME` (0.1 %) of the
repaired part's volume, which bounds the com error by about 0.1 % of the bounding-box
diagonal; a flat hole (a missing piece of a planar face) puts nothing at stake.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from gripwatch.parts.cavities import orientation
from gripwatch.parts.flat_holes import fill_flat_holes
from gripwatch.parts.mass import VolumeIntegrals, volume_integrals
from gripwatch.parts.t_junctions import split_t_junctions
from gripwatch.parts.topology import (
    Topology,
    diagonal,
    drop_degenerate_faces,
    drop_duplicate_faces,
    drop_unreferenced_vertices,
    edge_topology,
    merge_vertices,
)
from gripwatch.text import plural

__all__ = ["Repair", "repair_mesh", "MAX_UNCERTAIN_VOLUME", "REPAIR_MERGE_TOLERANCE"]

MAX_UNCERTAIN_VOLUME = 1e-3  # fraction of the repaired volume that holes may put at stake
REPAIR_MERGE_TOLERANCE = 1e-6  # fraction of the bounding-box diagonal


@dataclass(frozen=True, slots=True)
class Repair:
    """Outcome of :func:`repair_mesh`.

    Attributes
    ----------
    vertices : (n, 3) float64, the repaired mesh
    faces : (m, 3) int64
    topology : its :class:`~gripwatch.parts.topology.Topology`
    trusted : the repaired mesh is a closed volume whose com can be used
    steps : what was done, in words ("merged 12 vertices", "filled 2 holes", ...)
    reason : why the result is not trusted ("" when trusted)
    cavities : bodies of the repaired mesh that are cavities (wound inward inside another
        body, :mod:`gripwatch.parts.cavities`), left as they are
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    topology: Topology
    trusted: bool
    steps: tuple[str, ...]
    reason: str
    cavities: int = 0


def _hull_volume(points: NDArray[np.float64], flat: float) -> float:
    """Volume of the convex hull of ``points``; 0 when they lie within ``flat`` of a plane."""
    if len(points) < 4:
        return 0.0
    centred = points - points.mean(axis=0)
    normal = np.linalg.svd(centred, full_matrices=False)[2][-1]
    if np.abs(centred @ normal).max() <= flat:
        return 0.0
    try:
        return float(ConvexHull(points).volume)
    except QhullError:  # degenerate in a way the flatness test did not catch: no volume
        return 0.0


def _fill(
    mesh: trimesh.Trimesh, diag: float
) -> tuple[NDArray[np.float64], NDArray[np.int64], int, float]:
    """Fill holes; return the new mesh, the number of holes filled and the hull volume."""
    before = len(mesh.faces)
    trimesh.repair.fill_holes(mesh)
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    patches = faces[before:]
    if len(patches) == 0:
        return vertices, faces, 0, 0.0
    topo = edge_topology(patches, len(vertices))
    at_stake = 0.0
    for k in range(topo.bodies):
        rim = np.unique(patches[topo.body == k])
        at_stake += _hull_volume(vertices[rim], 1e-9 * diag)
    return vertices, faces, topo.bodies, at_stake


def _turn_outward(
    v: NDArray[np.float64], f: NDArray[np.int64], topo: Topology
) -> tuple[NDArray[np.float64], NDArray[np.int64], VolumeIntegrals, int, int]:
    """Turn the bodies wound inside out, not the cavities
    (:func:`gripwatch.parts.cavities.orientation`); returns the mesh, its integrals, how
    many bodies were turned and how many are cavities."""
    integrals = volume_integrals(v, f, topo.body, topo.bodies)
    if not (integrals.body_volumes < 0).any():
        return v, f, integrals, 0, 0
    found = orientation(v, f, topo.body, integrals.body_volumes)
    if found.turn.any():
        f = f.copy()
        f[found.turn[topo.body]] = f[found.turn[topo.body]][:, ::-1]
        integrals = volume_integrals(v, f, topo.body, topo.bodies)
    return v, f, integrals, int(found.turn.sum()), int(found.cavity.sum())


def repair_mesh(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> Repair:
    """Try to make a closed, outward-wound volume of a mesh that is not one.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64, no degenerate faces

    Returns
    -------
    Repair (never raises for a bad mesh: an untrusted Repair says why)
    """
    diag = diagonal(vertices)
    steps: list[str] = []
    v, f = merge_vertices(vertices, faces, cell=REPAIR_MERGE_TOLERANCE * diag)
    f = drop_degenerate_faces(f)
    n_faces = len(f)
    f = drop_duplicate_faces(f)
    v, f = drop_unreferenced_vertices(v, f)
    if len(v) < len(vertices):
        merged = plural(len(vertices) - len(v), "vertex", "vertices")
        steps.append(f"merged {merged} into close neighbours")
    if len(f) < n_faces:
        steps.append(f"dropped {plural(n_faces - len(f), 'duplicate face')}")
    if len(f) == 0:  # each face had a twin wound the other way: sheets of no volume
        topo = edge_topology(f, len(v))
        return Repair(v, f, topo, False, tuple(steps), "no face is left: the mesh encloses nothing")
    f, split = split_t_junctions(v, f, REPAIR_MERGE_TOLERANCE * diag)
    if split:
        steps.append(f"split {plural(split, 'edge')} at vertices lying on them (T-junctions)")
    mesh = trimesh.Trimesh(vertices=v, faces=f, process=False)
    at_stake = 0.0
    # trimesh's repairs warn through numpy on odd meshes; the checks below decide
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        trimesh.repair.fix_winding(mesh)  # type: ignore[no-untyped-call]
        flipped = int(np.count_nonzero(np.any(np.asarray(mesh.faces) != f, axis=1)))
        if flipped:
            steps.append(f"re-oriented {plural(flipped, 'face')} to agree with neighbours")
        if not edge_topology(np.asarray(mesh.faces, np.int64), len(v)).closed:
            v, f, holes, at_stake = _fill(mesh, diag)
            if holes:
                steps.append(f"filled {plural(holes, 'hole')}")
    f = np.asarray(mesh.faces, dtype=np.int64)
    topo = edge_topology(f, len(v))
    if not topo.closed:  # a hole of five and more edges, which fill_holes leaves
        f, rims = fill_flat_holes(v, f, REPAIR_MERGE_TOLERANCE * diag)
        if rims:
            steps.append(
                f"filled {plural(len(rims), 'flat hole')} in its plane"
                if len(rims) == 1
                else f"filled {len(rims)} flat holes in their planes"
            )
            at_stake += sum(_hull_volume(v[rim], 1e-9 * diag) for rim in rims)
            topo = edge_topology(f, len(v))
    if not topo.closed:
        why = f"{plural(topo.unbalanced_edges, 'edge')} still open or mis-wound after repair"
        return Repair(v, f, topo, False, tuple(steps), why)
    v, f, integrals, turned, cavities = _turn_outward(v, f, topo)
    if turned:
        steps.append(f"turned {plural(turned, 'inside-out body', 'inside-out bodies')} outward")
    if not integrals.volume > 0:
        why = "the repaired mesh encloses no volume"
        return Repair(v, f, topo, False, tuple(steps), why, cavities)
    if at_stake > MAX_UNCERTAIN_VOLUME * integrals.volume:
        share = 100.0 * at_stake / integrals.volume
        why = f"the filled holes leave {share:.2g} % of the volume uncertain"
        return Repair(v, f, topo, False, tuple(steps), why, cavities)
    return Repair(v, f, topo, True, tuple(steps), "", cavities)
