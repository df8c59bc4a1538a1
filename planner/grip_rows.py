"""The grips of all pairs at once: contact points and measures as columns.

A plan finds tens of thousands of grips on a finely tessellated slice. Their points and
measures are computed here as arrays, the rank of each is found from the columns, and
only then is one ``Grip`` made per grip, with its rank. ``atan2``, ``hypot`` and ``tan``
come from ``math``, one value at a time: numpy's vectorised versions differ from them in
the last bit for some inputs, and a grip's numbers should not depend on how many grips
were computed beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from planner.friction import ANGLE_SLACK_RAD
from planner.frozen_fill import from_columns
from planner.geometry import FloatArray, wrap_pi
from planner.lines import ContactRows
from planner.pair_solver import AxisChoice
from planner.result import Grip

__all__ = ["GripRows", "grip_rows", "point_on_rows"]

IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


def point_on_rows(
    rows: ContactRows, psi_rad: FloatArray, c: FloatArray, com: FloatArray
) -> FloatArray:
    """Per row the point of its piece on the line with direction ``psi_rad`` and offset
    ``c``, elementwise as ``grip_geometry.point_on_piece``. ``(G, 2)``."""
    s, co = np.sin(psi_rad), np.cos(psi_rad)
    start, end = rows.start, rows.end
    c0 = -s * (start[:, 0] - com[0]) + co * (start[:, 1] - com[1])
    c1 = -s * (end[:, 0] - com[0]) + co * (end[:, 1] - com[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.minimum(1.0, np.maximum(0.0, (c - c0) / (c1 - c0)))
    lam = np.where(rows.is_point | (c1 == c0), 0.0, lam)
    x = start[:, 0] + lam * (end[:, 0] - start[:, 0])
    y = start[:, 1] + lam * (end[:, 1] - start[:, 1])
    return np.where(rows.is_point[:, None], start, np.stack([x, y], axis=1))


def _share(x: FloatArray, alpha: FloatArray) -> FloatArray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(alpha > 0, x / alpha, np.where(x <= ANGLE_SLACK_RAD, 0.0, math.inf))


@dataclass(frozen=True, slots=True)
class GripRows:
    """Grips as columns; ``owner`` is the index of the pair each belongs to."""

    owner: list[int]
    objective: list[str]
    perturbed: list[bool]
    p: FloatArray  # (G, 2)
    q: FloatArray
    theta_rad: list[float]
    phi_rad: FloatArray
    friction_use: FloatArray
    mu_required: list[float]
    delta: FloatArray
    width: list[float]

    @staticmethod
    def concat(parts: list[GripRows]) -> GripRows:
        """The rows of ``parts``, one after the other."""

        def joined(name: str) -> list[Any]:
            return [x for part in parts for x in getattr(part, name)]

        def stacked(name: str) -> FloatArray:
            arrays = [getattr(part, name) for part in parts]
            return (
                np.concatenate(arrays) if arrays else np.zeros((0, 2) if name in ("p", "q") else 0)
            )

        return GripRows(
            owner=joined("owner"),
            objective=joined("objective"),
            perturbed=joined("perturbed"),
            p=stacked("p"),
            q=stacked("q"),
            theta_rad=joined("theta_rad"),
            phi_rad=stacked("phi_rad"),
            friction_use=stacked("friction_use"),
            mu_required=joined("mu_required"),
            delta=stacked("delta"),
            width=joined("width"),
        )

    def grips(
        self,
        features: list[tuple[str, str]],
        modes: list[str],
        torque_per_delta: float | None,
        ranks: list[int | None],
    ) -> list[Grip]:
        """One ``Grip`` per row, in row order, with its features, mode and rank."""
        delta = self.delta.tolist()
        torque = (
            [None] * len(delta)
            if torque_per_delta is None
            else [torque_per_delta * d for d in delta]
        )
        return from_columns(
            Grip,
            zip(
                features,
                modes,
                list(self.p),
                list(self.q),
                self.theta_rad,
                self.objective,
                self.perturbed,
                self.phi_rad.tolist(),
                self.friction_use.tolist(),
                self.mu_required,
                delta,
                torque,
                self.width,
                ranks,
                strict=True,
            )
        )


@dataclass(frozen=True, slots=True)
class Solved:
    """A pair with both optima: its index, its row ``k`` of the angle columns, the
    optima and whether each is perturbed."""

    owner: int
    k: int
    best_phi: AxisChoice
    best_delta: AxisChoice
    phi_perturbed: bool
    delta_perturbed: bool


@dataclass(frozen=True, slots=True)
class AngleColumns:
    """Per pair (row k) the angles the measures need, radians (see friction.PairAngles)."""

    nu_a: FloatArray
    alpha_a: FloatArray
    alpha_b: FloatArray
    beta: FloatArray
    gamma: FloatArray
    half_fan_a: FloatArray
    half_fan_b: FloatArray


SAME_DELTA_TOLS = 1e3


def grip_rows(solved: list[Solved], angles: AngleColumns, com: FloatArray, tol: float) -> GripRows:
    """The grips of the ``solved`` pairs, pair by pair: the friction optimum, then the
    torque optimum, or one grip marked "both" when the friction optimum's delta is the
    least within ``SAME_DELTA_TOLS * tol``. Each grip's points and measures are those
    ``grip_geometry.point_on_piece`` and ``friction.friction_measures`` give one grip."""
    choices = [c for s in solved for c in (s.best_phi, s.best_delta)]
    k = np.repeat(np.array([s.k for s in solved], dtype=np.int64), 2)
    psi = np.array([c.psi_rad for c in choices], dtype=np.float64)
    offset = np.array([c.c for c in choices], dtype=np.float64)
    p = point_on_rows(ContactRows.stack([c.a for c in choices]), psi, offset, com)
    q = point_on_rows(ContactRows.stack([c.b for c in choices]), psi, offset, com)
    # the friction optimum serves both objectives when its delta is the least within
    # SAME_DELTA_TOLS tol (a millionth of the slice's size): a torque optimum elsewhere
    # is then no better in delta, for any purpose, and worse in phi. Rounding alone can
    # make such a one: where a chord of the max opening is square to both contacts, the
    # opening's rounding slack admits tilts of sqrt(2 slack / width) radians. (Shared
    # contacts are not the test: two chords of a vanishing width at a sharp corner can
    # share them and differ in delta.)
    d_delta = np.abs(np.abs(offset[0::2]) - np.abs(offset[1::2]))
    same = (d_delta <= SAME_DELTA_TOLS * tol).tolist()
    keep = np.ones(len(choices), dtype=bool)
    keep[1::2] = ~np.asarray(same, dtype=bool)
    objective, perturbed, owner = [], [], []
    for s, one in zip(solved, same, strict=True):
        if one:
            objective.append("both")
            perturbed.append(s.phi_perturbed or s.delta_perturbed)
            owner.append(s.owner)
        else:
            objective += ["friction", "torque"]
            perturbed += [s.phi_perturbed, s.delta_perturbed]
            owner += [s.owner, s.owner]
    p, q, psi, k = p[keep], q[keep], psi[keep], k[keep]
    dx, dy = q[:, 0] - p[:, 0], q[:, 1] - p[:, 1]
    dx_list, dy_list = dx.tolist(), dy.tolist()
    width = [math.hypot(x, y) for x, y in zip(dx_list, dy_list, strict=True)]
    delta = np.abs(dx * (com[1] - p[:, 1]) - dy * (com[0] - p[:, 0])) / np.array(width)
    phi, friction_use, dev = _measures(wrap_pi(psi - angles.nu_a[k]), angles, k)
    return GripRows(
        owner=owner,
        objective=objective,
        perturbed=perturbed,
        p=p,
        q=q,
        theta_rad=[math.atan2(y, x) for x, y in zip(dx_list, dy_list, strict=True)],
        phi_rad=phi,
        friction_use=friction_use,
        mu_required=[math.tan(d) for d in dev.tolist()],
        delta=delta,
        width=width,
    )


def _measures(
    theta: FloatArray, angles: AngleColumns, k: IntArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """phi, friction_use and the deviation from the fans of normals (whose tangent is
    mu_required), elementwise as ``friction.friction_measures``."""
    dev_a = np.abs(theta)
    dev_b = np.abs(wrap_pi(theta - angles.beta[k]))
    use = np.maximum(_share(dev_a, angles.alpha_a[k]), _share(dev_b, angles.alpha_b[k]))
    use = np.where(use <= 1.0 + 1e-9, np.minimum(use, 1.0), use)
    dev = np.maximum(np.maximum(dev_a - angles.half_fan_a[k], dev_b - angles.half_fan_b[k]), 0.0)
    dev = np.where(dev <= ANGLE_SLACK_RAD, 0.0, dev)
    return np.abs(theta - angles.gamma[k]), use, dev
