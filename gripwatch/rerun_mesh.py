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
    v0 = vertices[faces[:, 0]]
    e1 = vertices[faces[:, 1]] - v0
    e2 = vertices[faces[:, 2]] - v0
    # Cross product by components: numpy's cross is several times slower on (m, 3) arrays.
    face_n = np.empty_like(e1)  # length = 2 * triangle area, so big faces weigh more
    face_n[:, 0] = e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1]
    face_n[:, 1] = e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2]
    face_n[:, 2] = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    n = len(vertices)
    normals = np.empty((n, 3))
    for k in range(3):
        normals[:, k] = sum(
            np.bincount(faces[:, c], weights=face_n[:, k], minlength=n) for c in range(3)
        )
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    unit: npt.NDArray[np.float64] = np.divide(
        normals, length, out=np.zeros_like(normals), where=length > 0
    )
    return unit
