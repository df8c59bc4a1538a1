"""What a pair's result entry is made from besides its grips: its angles, its cones."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from planner.cones import Cone
from planner.early import arc_rows
from planner.friction import PairAngles
from planner.geometry import FloatArray
from planner.grip_rows import AngleColumns
from planner.result import ConeResult
from planner.slice_model import SliceModel

__all__ = ["AngleTable", "cone_angles", "distinct_cones"]


def cone_angles(
    m: SliceModel,
    alpha: float,
    ia: npt.NDArray[np.integer[Any]],
    ib: npt.NDArray[np.integer[Any]],
    beta: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per pair the two cones' half-angles and the balanced axis ``gamma`` (equation 1),
    elementwise as ``friction.pair_angles`` computes them for one pair."""
    alpha_a = alpha + m.feat_half_fan_rad[ia]
    alpha_b = alpha + m.feat_half_fan_rad[ib]
    total = alpha_a + alpha_b
    with np.errstate(divide="ignore", invalid="ignore"):
        gamma = np.where(total > 0, beta * alpha_a / total, 0.0)
    return alpha_a, alpha_b, np.asarray(gamma)


class AngleTable:
    """``plan_context.pair_angles_of`` of many pairs at once (the same numbers: elementwise
    the same steps), with ``beta`` as the friction test computed it; ``at(k)`` makes pair
    k's PairAngles (only the pairs that need one get it)."""

    def __init__(
        self,
        m: SliceModel,
        alpha: float,
        ia: npt.NDArray[np.int64],
        ib: npt.NDArray[np.int64],
        beta: FloatArray,
    ) -> None:
        alpha_a, alpha_b, gamma = cone_angles(m, alpha, ia, ib, beta)
        # as arrays, for the early verdicts and the grips' measures of all pairs at once
        self.columns = AngleColumns(
            m.feat_normal_rad[ia],
            alpha_a,
            alpha_b,
            beta,
            gamma,
            m.feat_half_fan_rad[ia],
            m.feat_half_fan_rad[ib],
        )
        self.arcs = arc_rows(alpha_a, alpha_b, beta)

    def at(self, k: int) -> PairAngles:
        c = self.columns
        return PairAngles(
            float(c.nu_a[k]),
            float(c.alpha_a[k]),
            float(c.alpha_b[k]),
            float(c.beta[k]),
            float(c.gamma[k]),
            float(c.half_fan_a[k]),
            float(c.half_fan_b[k]),
        )


def distinct_cones(cones_found: list[Cone]) -> tuple[ConeResult, ...]:
    """A pair's cones as results, each once (both optima may share a cone)."""
    cones: list[ConeResult] = []
    for cone in cones_found:
        res = ConeResult(cone.apex, cone.theta_min_rad, cone.theta_max_rad)
        if not any(_same_cone(res, c) for c in cones):
            cones.append(res)
    return tuple(cones)


def _same_cone(a: ConeResult, b: ConeResult) -> bool:
    # plain floats: np.allclose costs tens of microseconds per call
    return bool(
        abs(float(a.apex[0]) - float(b.apex[0])) <= 1e-12
        and abs(float(a.apex[1]) - float(b.apex[1])) <= 1e-12
        and abs(a.theta_min_rad - b.theta_min_rad) < 1e-12
        and abs(a.theta_max_rad - b.theta_max_rad) < 1e-12
    )
