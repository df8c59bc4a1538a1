"""A part's mesh as the arrays rerun draws: checked, in float32, with vertex normals."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from gripwatch.drawing import ResultFormatError

__all__ = ["Mesh", "mesh_arrays"]

Mesh = tuple[npt.NDArray[Any], npt.NDArray[Any]]


def mesh_arrays(
    mesh: Mesh,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.uint32], npt.NDArray[np.float32]]:
    """Check a mesh; return vertices f32 (n, 3), faces u32 (m, 3), vertex normals f32 (n, 3).

    Normals are area-weighted averages of the face normals. They are computed here because
    rerun draws a mesh without normals unshaded, a flat silhouette whose shape cannot be read.

    Raises
    ------
    ResultFormatError
        when the shapes are wrong, a coordinate is not finite or a face index is out of range.
    """
    try:
        vertices = np.asarray(mesh[0], dtype=np.float64)
        faces = np.asarray(mesh[1])
    except (TypeError, ValueError, IndexError) as exc:
        raise ResultFormatError("mesh", "expected (vertices (n, 3), faces (m, 3))") from exc
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ResultFormatError("mesh", f"vertices must be (n, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
        raise ResultFormatError(
            "mesh", f"faces must be (m, 3) integers, got {faces.shape} {faces.dtype}"
        )
    v32 = vertices.astype(np.float32)  # what rerun stores; also catches f32 overflow below
    if not np.all(np.isfinite(v32)):
        raise ResultFormatError("mesh", "vertices contain NaN or infinity (or exceed float32)")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ResultFormatError("mesh", f"face indices must be in 0..{len(vertices) - 1}")
    return v32, faces.astype(np.uint32), _vertex_normals(v32, faces).astype(np.float32)


def _vertex_normals(
    vertices: npt.NDArray[np.float32], faces: npt.NDArray[Any]
) -> npt.NDArray[np.float64]:
    """Area-weighted vertex normals (n, 3), unit length; zero for unused vertices."""
    # Coordinates and corners as contiguous rows, each corner's coordinates taken with
    # ``take``: the same arithmetic on (m, 3) columns (strided) took a third longer.
    x, y, z = np.ascontiguousarray(vertices.T)
    corner = np.ascontiguousarray(faces.T)
    x0, y0, z0 = (np.take(c, corner[0]) for c in (x, y, z))
    ax, ay, az = (np.take(c, corner[1]) - c0 for c, c0 in ((x, x0), (y, y0), (z, z0)))
    bx, by, bz = (np.take(c, corner[2]) - c0 for c, c0 in ((x, x0), (y, y0), (z, z0)))
    # the cross product's length is twice the triangle's area, so big faces weigh more
    # (bincount takes its weights as float64: converted once here, not once per corner)
    face_n = [
        (p * q - r * s).astype(np.float64)
        for p, q, r, s in ((ay, bz, az, by), (az, bx, ax, bz), (ax, by, ay, bx))
    ]
    n = len(vertices)
    normals = np.empty((n, 3))
    for k in range(3):
        normals[:, k] = sum(
            np.bincount(corner[c], weights=face_n[k], minlength=n) for c in range(3)
        )
    nx, ny, nz = normals.T
    length = np.sqrt(nx * nx + ny * ny + nz * nz)[:, None]  # half linalg.norm's time
    unit: npt.NDArray[np.float64] = np.divide(
        normals, length, out=np.zeros_like(normals), where=length > 0
    )
    return unit
