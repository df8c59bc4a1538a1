"""Volume, center of mass and surface centroid of a triangle mesh (pure array functions).

The volume integrals follow the divergence theorem: every face and a reference point
span a signed tetrahedron, and for a closed, consistently wound surface the sum does not
depend on the reference point. The reference point is the bounding-box center, which
keeps the products small for parts modelled far from their origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gripwatch.parts.topology import bounds

__all__ = ["VolumeIntegrals", "volume_integrals", "surface_centroid"]


@dataclass(frozen=True, slots=True)
class VolumeIntegrals:
    """Signed volume and its first moment, whole mesh and per body.

    Attributes
    ----------
    volume : signed volume, units^3 (positive for outward-wound closed surfaces)
    center : (3,) float64, center of mass of a uniform solid, units (NaN when volume is 0)
    body_volumes : (bodies,) float64, signed volume of each connected body, units^3
    """

    volume: float
    center: NDArray[np.float64]
    body_volumes: NDArray[np.float64]


def volume_integrals(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    body: NDArray[np.int64] | None = None,
    bodies: int = 1,
) -> VolumeIntegrals:
    """Volume and center of mass of the solid a closed surface bounds.

    Only meaningful when the surface is closed (:class:`~gripwatch.parts.topology.Topology`);
    for an open surface the result depends on the reference point and is not returned as
    a center of mass by :mod:`gripwatch.parts.com`.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    body : (m,) int64 body label of each face, or None for one body
    bodies : number of body labels

    Returns
    -------
    VolumeIntegrals
    """
    low, high = bounds(vertices)
    origin = (low + high) / 2.0
    a = vertices[faces[:, 0]] - origin
    b = vertices[faces[:, 1]] - origin
    c = vertices[faces[:, 2]] - origin
    six_vol = np.einsum("ij,ij->i", a, np.cross(b, c))
    total6 = float(six_vol.sum())
    moment = (six_vol[:, None] * (a + b + c)).sum(axis=0) / 4.0
    with np.errstate(invalid="ignore", divide="ignore"):
        center = origin + moment / total6
    labels = np.zeros(len(faces), np.int64) if body is None else body
    per_body = np.bincount(labels, weights=six_vol, minlength=bodies) / 6.0
    return VolumeIntegrals(volume=total6 / 6.0, center=center, body_volumes=per_body)


def surface_centroid(
    vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> tuple[NDArray[np.float64], float]:
    """Area-weighted centroid of the surface (trimesh's ``Trimesh.centroid``).

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64

    Returns
    -------
    centroid : (3,) float64, units (NaN when the area is 0)
    area : total surface area, units^2
    """
    a = vertices[faces[:, 0]]
    b = vertices[faces[:, 1]]
    c = vertices[faces[:, 2]]
    areas = np.linalg.norm(np.cross(b - a, c - a), axis=1) / 2.0
    total = float(areas.sum())
    with np.errstate(invalid="ignore", divide="ignore"):
        centroid = (areas[:, None] * (a + b + c)).sum(axis=0) / (3.0 * total)
    return centroid, total
