"""The slice plane's frame for each ``up_axis``.

The slice plane passes through the center of mass normal to ``up_axis``. Its frame is
right-handed with its z axis along ``up_axis``, its axes are part axes (so lengths and
directions read straight off the part), and its origin is where the part's own axis
``up_axis`` meets the plane: plane coordinates are the part's in-plane coordinates.
That keeps a grip's plane coordinates fixed when an edit moves the com within the
plane, so revisions of a part compare grip by grip.

=========  ===============  ===============  ============
up_axis    plane x          plane y          plane normal
=========  ===============  ===============  ============
``z``      part +x          part +y          part +z
``y``      part +x          part -z          part +y
``x``      part +y          part +z          part +x
=========  ===============  ===============  ============

``y`` is the top view of a y-up model (glTF, most OBJ exports): +x to the right and
-z (the glTF "forward") up the page.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["PLANE_AXES", "plane_axes", "part_from_plane"]

# columns: plane x, plane y, plane normal, as part-coordinate unit vectors
PLANE_AXES: dict[str, tuple[tuple[float, float, float], ...]] = {
    "z": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "y": ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0)),
    "x": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)),
}


def plane_axes(up_axis: str) -> NDArray[np.float64]:
    """(3, 3) float64 whose columns are plane x, plane y and the normal (part coordinates).

    Raises
    ------
    ValueError
        For an ``up_axis`` other than "x", "y" or "z".
    """
    if up_axis not in PLANE_AXES:
        raise ValueError(f'up_axis must be "x", "y" or "z", got {up_axis!r}')
    return np.array(PLANE_AXES[up_axis], dtype=np.float64).T


def part_from_plane(up_axis: str, com3: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, 4) float64 mapping plane (x, y, 0, 1) to part coordinates.

    Parameters
    ----------
    up_axis : "x", "y" or "z"
    com3 : (3,) float64, the point the plane passes through, part coordinates

    Returns
    -------
    (4, 4) float64, a rigid transform (rotation part orthonormal, determinant +1)
    """
    axes = plane_axes(up_axis)
    normal = axes[:, 2]
    out = np.eye(4)
    out[:3, :3] = axes
    out[:3, 3] = normal * float(np.dot(com3, normal))
    return out
