"""Friction cones, the pair test and the friction measures (docs/grip-model.md).

Angles are measured relative to feature a's inward normal: ``theta`` is the signed angle
from a's normal to the force at p, ``beta`` the signed angle from a's normal to the
reversed normal of b. A contact's half-angle is ``alpha`` for an edge and ``alpha`` plus
half its fan for a reflex vertex (the Minkowski sum of its two edges' cones).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray, signed_angle_float, wrap_pi_float

__all__ = [
    "PairAngles",
    "pair_angles",
    "friction_ok",
    "friction_arcs",
    "FrictionMeasures",
    "friction_measures",
]

# Angular slack for "within the cone" comparisons: far below anything physical, far
# above the rounding of the atan2 calls that produce the angles, and above the float
# noise of exported coordinates (an edge meant square to another, off by 1e-11 rad);
# the same as the collinear tolerance
ANGLE_SLACK_RAD = 1e-9


@dataclass(frozen=True, slots=True)
class PairAngles:
    """Angles of one feature pair, radians. ``gamma`` is the balanced axis (equation 1)."""

    nu_a: float
    alpha_a: float
    alpha_b: float
    beta: float
    gamma: float
    half_fan_a: float
    half_fan_b: float


def pair_angles(
    nu_a: float, nu_b: float, alpha_a: float, alpha_b: float, half_fan_a: float, half_fan_b: float
) -> PairAngles:
    """Angles of the pair (a, b) from the normals' directions and the cones' half-angles."""
    beta = signed_angle_float(nu_b + math.pi - nu_a)
    total = alpha_a + alpha_b
    gamma = beta * alpha_a / total if total > 0 else 0.0
    return PairAngles(nu_a, alpha_a, alpha_b, beta, gamma, half_fan_a, half_fan_b)


def friction_ok(
    beta: FloatArray, alpha_a: FloatArray, alpha_b: FloatArray
) -> npt.NDArray[np.bool_]:
    """The paper's pair test ``|beta| <= alpha_a + alpha_b`` (section 3.1), vectorized."""
    return np.asarray(np.abs(beta) <= alpha_a + alpha_b + ANGLE_SLACK_RAD)


def friction_arcs(angles: PairAngles) -> list[tuple[float, float]]:
    """The ``theta`` intervals allowed by both cones, as ``[(lo, hi), ...]`` (radians).

    Cone a is ``[-alpha_a, alpha_a]``; cone b, ``beta +- alpha_b`` on the circle. Wide
    reflex cones can meet in two pieces, hence a list.
    """
    a_lo, a_hi = -angles.alpha_a, angles.alpha_a
    arcs = []
    for shift in (-2.0 * math.pi, 0.0, 2.0 * math.pi):
        lo = max(a_lo, angles.beta - angles.alpha_b + shift)
        hi = min(a_hi, angles.beta + angles.alpha_b + shift)
        if hi >= lo - ANGLE_SLACK_RAD:
            arcs.append((lo, max(lo, hi)))
    return arcs


@dataclass(frozen=True, slots=True)
class FrictionMeasures:
    phi_rad: float
    friction_use: float
    mu_required: float


def _share(x: float, alpha: float) -> float:
    if alpha > 0:
        return x / alpha
    return 0.0 if x <= ANGLE_SLACK_RAD else math.inf


def friction_measures(theta: float, angles: PairAngles) -> FrictionMeasures:
    """phi, friction_use and mu_required of a grip whose force at p is at ``theta``."""
    dev_a_axis = abs(theta)
    dev_b_axis = abs(wrap_pi_float(theta - angles.beta))
    friction_use = max(_share(dev_a_axis, angles.alpha_a), _share(dev_b_axis, angles.alpha_b))
    # deviation from the fan of normals: 0 inside a reflex vertex's fan, and 0 within the
    # slack that let the pair pass, as friction_use is (mu = 0 passes near-parallel edges)
    dev = max(dev_a_axis - angles.half_fan_a, dev_b_axis - angles.half_fan_b, 0.0)
    dev = 0.0 if dev <= ANGLE_SLACK_RAD else dev
    return FrictionMeasures(
        phi_rad=abs(theta - angles.gamma),
        friction_use=min(friction_use, 1.0) if friction_use <= 1.0 + 1e-9 else friction_use,
        mu_required=math.tan(dev),
    )
