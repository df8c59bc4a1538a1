"""From a pair's solution to its result entry: grips with all their measures, cones."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from planner.cones import Cone
from planner.friction import PairAngles, friction_measures
from planner.geometry import FloatArray, wrap_pi_float
from planner.grip_geometry import point_on_piece
from planner.pair_solver import AxisChoice, PairSolution
from planner.result import ConeResult, Grip, PairResult
from planner.slice_model import SliceModel

__all__ = ["AngleTable", "PairContext", "pair_result", "ranked"]


@dataclass(frozen=True, slots=True)
class PairContext:
    """What every pair's result shares: the com, the touching slack, N·m per unit delta."""

    com: FloatArray
    tol: float
    torque_per_delta: float | None


class AngleTable:
    """``plan._angles`` of many pairs at once (the same numbers: elementwise the same steps),
    with ``beta`` as the friction test computed it; ``at(k)`` makes pair k's PairAngles
    (only the pairs that need one get it)."""

    def __init__(
        self,
        m: SliceModel,
        alpha: float,
        ia: npt.NDArray[np.int64],
        ib: npt.NDArray[np.int64],
        beta: FloatArray,
    ) -> None:
        alpha_a = alpha + m.feat_half_fan_rad[ia]
        alpha_b = alpha + m.feat_half_fan_rad[ib]
        total = alpha_a + alpha_b
        with np.errstate(divide="ignore", invalid="ignore"):
            gamma = np.where(total > 0, beta * alpha_a / total, 0.0)
        self.nu_a: list[float] = m.feat_normal_rad[ia].tolist()
        self.alpha_a: list[float] = alpha_a.tolist()
        self.alpha_b: list[float] = alpha_b.tolist()
        self.beta: list[float] = beta.tolist()
        self.gamma: list[float] = gamma.tolist()
        self.fan_a: list[float] = m.feat_half_fan_rad[ia].tolist()
        self.fan_b: list[float] = m.feat_half_fan_rad[ib].tolist()

    def at(self, k: int) -> PairAngles:
        return PairAngles(
            self.nu_a[k],
            self.alpha_a[k],
            self.alpha_b[k],
            self.beta[k],
            self.gamma[k],
            self.fan_a[k],
            self.fan_b[k],
        )


def _grip(
    ctx: PairContext,
    choice: AxisChoice,
    names: tuple[str, str],
    mode: str,
    objective: str,
    perturbed: bool,
    angles: PairAngles,
) -> Grip:
    com = ctx.com
    p = point_on_piece(choice.a, choice.psi_rad, choice.c, com)
    q = point_on_piece(choice.b, choice.psi_rad, choice.c, com)
    px, py, qx, qy = float(p[0]), float(p[1]), float(q[0]), float(q[1])
    dx, dy = qx - px, qy - py
    width = math.hypot(dx, dy)
    delta = abs(dx * (float(com[1]) - py) - dy * (float(com[0]) - px)) / width
    theta_force = wrap_pi_float(choice.psi_rad - angles.nu_a)
    m = friction_measures(theta_force, angles)
    return Grip(
        features=names,
        mode=mode,
        p=p,
        q=q,
        theta_rad=math.atan2(dy, dx),
        objective=objective,
        perturbed=perturbed,
        phi_rad=m.phi_rad,
        friction_use=m.friction_use,
        mu_required=m.mu_required,
        delta=delta,
        torque_nm=None if ctx.torque_per_delta is None else ctx.torque_per_delta * delta,
        width=width,
    )


def _same_axis(g: Grip, h: Grip, tol: float) -> bool:
    return bool(np.hypot(*(g.p - h.p)) <= tol and np.hypot(*(g.q - h.q)) <= tol)


def pair_result(
    ctx: PairContext,
    names: tuple[str, str],
    mode: str,
    sol: PairSolution,
    table: AngleTable,
    k: int,
    cones_found: list[Cone],
) -> PairResult:
    """The result entry of pair ``k`` of ``table`` in one mode: its grips (one when its
    two optima share an axis) and its distinct cones, or the reason it has none."""
    if sol.best_phi is None or sol.best_delta is None:
        return PairResult(names, mode, table.beta[k], table.gamma[k], (), sol.reason, ())
    angles = table.at(k)
    g_phi = _grip(ctx, sol.best_phi, names, mode, "friction", sol.phi_perturbed, angles)
    g_del = _grip(ctx, sol.best_delta, names, mode, "torque", sol.delta_perturbed, angles)
    if _same_axis(g_phi, g_del, 10 * ctx.tol):
        perturbed = sol.phi_perturbed or sol.delta_perturbed
        grips = [replace(g_phi, objective="both", perturbed=perturbed)]
    else:
        grips = [g_phi, g_del]
    cones: list[ConeResult] = []
    for cone in cones_found:
        res = ConeResult(cone.apex, cone.theta_min_rad, cone.theta_max_rad)
        if not any(_same_cone(res, c) for c in cones):
            cones.append(res)
    return PairResult(
        names, mode, angles.beta, angles.gamma, tuple(grips), sol.reason, tuple(cones)
    )


def _same_cone(a: ConeResult, b: ConeResult) -> bool:
    # plain floats: np.allclose costs tens of microseconds per call
    return bool(
        abs(float(a.apex[0]) - float(b.apex[0])) <= 1e-12
        and abs(float(a.apex[1]) - float(b.apex[1])) <= 1e-12
        and abs(a.theta_min_rad - b.theta_min_rad) < 1e-12
        and abs(a.theta_max_rad - b.theta_max_rad) < 1e-12
    )


def ranked(g: Grip, rank: int | None) -> Grip:
    """``g`` with its rank; a dropped grip keeps its rank None (and its object)."""
    return g if rank is None else g.with_rank(rank)
