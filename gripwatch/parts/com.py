"""The center of mass of a part, with the source it came from and what can be trusted.

In order of preference:

1. ``"override"``: ``part.com_override`` names the file; its com is used as given.
2. ``"mass_properties"``: the mesh is a closed volume (every edge traversed equally often
   both ways, see :class:`~gripwatch.parts.topology.Topology`) and no body encloses
   negative volume outside the others (a cavity, wound inward inside another body, is
   part of the solid: :mod:`gripwatch.parts.cavities`): the com and volume of the solid
   it bounds, by the divergence theorem (the same integrals as trimesh's
   ``mass_properties``).
3. ``"repaired"``: the mesh is not a closed volume, :func:`~gripwatch.parts.repair.repair_mesh`
   made one, and the repair is trusted; the result carries a warning listing the repairs.
4. ``"surface_centroid"``: otherwise, the area-weighted centroid of the surface
   (a thin-shell model of the part), with a warning: it can be far from the true com.

A volume (and so a mass) is only reported for 2 and 3, or for 1 when the mesh qualifies.
In 2 and 3, bodies that overlap in space count their union, not their sum
(:mod:`gripwatch.parts.overlap`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gripwatch.errors import PartError
from gripwatch.parts.cavities import orientation
from gripwatch.parts.mass import VolumeIntegrals, surface_centroid, volume_integrals
from gripwatch.parts.overlap import union_of_bodies
from gripwatch.parts.repair import repair_mesh
from gripwatch.parts.topology import Topology, diagonal, edge_topology

__all__ = ["MassResult", "center_of_mass", "FLAT_TOLERANCE"]

FLAT_TOLERANCE = 1e-6  # fraction of the bounding-box diagonal: thinner meshes are flat


@dataclass(frozen=True, slots=True)
class MassResult:
    """The com and the mesh to slice.

    Attributes
    ----------
    com3 : (3,) float64, part coordinates
    source : "mass_properties" | "repaired" | "surface_centroid" | "override"
    volume : enclosed volume in units^3 when it can be trusted, else None
    vertices : (n, 3) float64, the mesh to slice (the repaired one when a repair closed it)
    faces : (m, 3) int64
    closed : that mesh is a closed volume, so its winding can be trusted by the slice
    bodies : that mesh's connected bodies (faces joined through shared edges), counted
        by the topology the com needs anyway, so knowing it costs nothing
    warnings : user-visible notes
    united : bodies overlap, and the volume and com are those of their union
    """

    com3: NDArray[np.float64]
    source: str
    volume: float | None
    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    closed: bool
    bodies: int
    warnings: tuple[str, ...]
    united: bool = False  # the volume and com are the union's of bodies that overlap


def _check_not_flat(path: str | Path, vertices: NDArray[np.float64], diag: float) -> None:
    centred = vertices - vertices.mean(axis=0)
    _, vectors = np.linalg.eigh(centred.T @ centred)
    thickness = float(np.ptp(centred @ vectors[:, 0]))
    if thickness <= FLAT_TOLERANCE * diag:
        raise PartError(
            path,
            "has no volume: all its vertices lie in one plane (a single sheet)",
            stage="com",
        )


def _negative(integrals: VolumeIntegrals) -> NDArray[np.bool_]:
    """The bodies enclosing negative volume; one of zero volume (a closed double-sided
    sheet) adds nothing and is harmless."""
    return integrals.body_volumes < -1e-12 * abs(integrals.volume)


def _trusted(integrals: VolumeIntegrals, turn: NDArray[np.bool_]) -> bool:
    return (
        integrals.volume > 0
        and not bool(turn.any())
        and bool(np.all(np.isfinite(integrals.center)))
    )


def _oriented(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    topo: Topology,
    integrals: VolumeIntegrals,
) -> tuple[NDArray[np.bool_], int]:
    """Which bodies must be turned, and how many are cavities (looked for only when a
    body encloses negative volume)."""
    negative = _negative(integrals)
    if not negative.any():
        return negative, 0
    volumes = np.where(negative, integrals.body_volumes, np.abs(integrals.body_volumes))
    found = orientation(vertices, faces, topo.body, volumes)
    return found.turn, int(found.cavity.sum())


def _united(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    topo: Topology,
    integrals: VolumeIntegrals,
    override: tuple[float, float, float] | None,
) -> tuple[float, NDArray[np.float64], tuple[str, ...]]:
    """Volume and com of the solid, the union of the bodies where they overlap (with a
    note saying so), else the integrals' own."""
    union = union_of_bodies(vertices, faces, topo.body, integrals.body_volumes)
    if union is None:
        return integrals.volume, integrals.center, ()
    what = "the volume and the mass are" if override else "the volume, the mass and the com are"
    note = (
        f"bodies overlap, sharing {100.0 * union.share:.2g} % of their volume: {what} "
        "those of their union"
    )
    return union.volume, union.center, (note,)


def _openness(topo: Topology) -> str:
    parts = []
    if topo.boundary_edges:
        parts.append(f"{topo.boundary_edges} open edge{'s' * (topo.boundary_edges != 1)}")
    mis_wound = topo.unbalanced_edges - topo.boundary_edges
    if mis_wound > 0:
        parts.append(
            f"{mis_wound} edge{'s' * (mis_wound != 1)} between faces wound against each other"
        )
    return ", ".join(parts) or "bodies wound inside out"


def center_of_mass(
    path: str | Path,
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    *,
    override: tuple[float, float, float] | None = None,
) -> MassResult:
    """Center of mass of a part mesh, by the preference order of the module docstring.

    Parameters
    ----------
    path : the part file (for messages)
    vertices : (n, 3) float64, merged
    faces : (m, 3) int64, no degenerate faces
    override : a com given by the user, part coordinates, or None

    Returns
    -------
    MassResult

    Raises
    ------
    PartError (stage "com")
        When the mesh is flat (no volume) or has no area.
    """
    diag = diagonal(vertices)
    _check_not_flat(path, vertices, diag)
    topo = edge_topology(faces, len(vertices))
    if topo.closed:
        integrals = volume_integrals(vertices, faces, topo.body, topo.bodies)
        turn, cavities = _oriented(vertices, faces, topo, integrals)
        if _trusted(integrals, turn):
            solid_volume, center, notes = _united(vertices, faces, topo, integrals, override)
            com = center if override is None else np.asarray(override, np.float64)
            source = "mass_properties" if override is None else "override"
            solids = topo.bodies - cavities  # a cavity is no body of its own
            return MassResult(
                com, source, solid_volume, vertices, faces, True, solids, notes, bool(notes)
            )
    fixed = repair_mesh(vertices, faces)
    what = _openness(topo)
    done = "; ".join(fixed.steps) or "nothing could be repaired"
    # slice the repaired mesh when it is closed, even if its com is not trusted: its
    # patches close loops that would otherwise be dropped
    mesh_v, mesh_f = (fixed.vertices, fixed.faces) if fixed.topology.closed else (vertices, faces)
    # a cavity is no body of its own, in a repair that is not trusted too
    bodies = fixed.topology.bodies - fixed.cavities if fixed.topology.closed else topo.bodies
    volume: float | None
    if fixed.trusted:
        repaired = volume_integrals(
            fixed.vertices, fixed.faces, fixed.topology.body, fixed.topology.bodies
        )
        volume, com, extra = _united(
            fixed.vertices, fixed.faces, fixed.topology, repaired, override
        )
        source = "repaired"
        note = f"the mesh is not a closed volume ({what}); repaired ({done})"
        note += "; the com is taken from the repaired mesh" if override is None else ""
    else:
        centroid, area = surface_centroid(vertices, faces)
        if not area > 0:
            raise PartError(path, "has no surface area", stage="com")
        com, source, volume = centroid, "surface_centroid", None
        note = (
            f"the mesh is not a closed volume ({what}) and its repair is not reliable "
            f"({done}; {fixed.reason})"
        )
        note += (
            ": the com is the area-weighted surface centroid, which can be far from the true com"
            if override is None
            else ": its volume is unknown"
        )
        extra = ()
    if override is not None:
        com, source = np.asarray(override, dtype=np.float64), "override"
    return MassResult(
        com3=np.asarray(com, dtype=np.float64),
        source=source,
        volume=volume,
        vertices=mesh_v,
        faces=mesh_f,
        closed=fixed.topology.closed,
        bodies=bodies,
        warnings=(note, *extra),
        united=bool(extra),
    )
