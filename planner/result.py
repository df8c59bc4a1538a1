"""Plan results as frozen dataclasses, and their JSON form (docs/result-format.md)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from planner.gc_pause import collector_paused
from planner.geometry import FloatArray
from planner.params import PlanParams
from planner.slice_model import SliceModel

__all__ = ["SCHEMA_VERSION", "Grip", "ConeResult", "PairResult", "PlanResult"]

SCHEMA_VERSION = "1"


def _pt(x: FloatArray) -> list[float]:
    return [float(x[0]), float(x[1])]


@dataclass(frozen=True, slots=True)
class Grip:
    """One grip. Lengths in the part's units, angles in radians (degrees in the JSON).

    ``theta_rad`` is the direction of the axis ``d = (q - p) / |q - p|``; ``objective``
    says which optimum of its pair it is ("friction", "torque" or "both").
    """

    features: tuple[str, str]
    mode: str
    p: FloatArray
    q: FloatArray
    theta_rad: float
    objective: str
    perturbed: bool
    phi_rad: float
    friction_use: float
    mu_required: float
    delta: float
    torque_nm: float | None
    width: float
    rank: int | None = None

    def with_rank(self, rank: int | None) -> Grip:
        # spelled out: ``dataclasses.replace`` costs several times more, per grip
        return Grip(
            self.features,
            self.mode,
            self.p,
            self.q,
            self.theta_rad,
            self.objective,
            self.perturbed,
            self.phi_rad,
            self.friction_use,
            self.mu_required,
            self.delta,
            self.torque_nm,
            self.width,
            rank,
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "rank": self.rank,
            "features": list(self.features),
            "mode": self.mode,
            "p": _pt(self.p),
            "q": _pt(self.q),
            "p3": None,
            "q3": None,
            "theta_deg": math.degrees(self.theta_rad),
            "objective": self.objective,
            "perturbed": self.perturbed,
            "phi_deg": math.degrees(self.phi_rad),
            "friction_use": self.friction_use,
            "mu_required": self.mu_required,
            "delta": self.delta,
            "torque": self.torque_nm,
            "width": self.width,
        }


@dataclass(frozen=True, slots=True)
class ConeResult:
    apex: FloatArray
    theta_min_rad: float
    theta_max_rad: float

    def to_json(self) -> dict[str, Any]:
        return {
            "apex": _pt(self.apex),
            "theta_min_deg": math.degrees(self.theta_min_rad),
            "theta_max_deg": math.degrees(self.theta_max_rad),
        }


@dataclass(frozen=True, slots=True)
class PairResult:
    features: tuple[str, str]
    mode: str
    beta_rad: float
    gamma_rad: float
    grips: tuple[Grip, ...]
    reason: str | None
    cones: tuple[ConeResult, ...]

    def to_json(self) -> dict[str, Any]:
        return {
            "features": list(self.features),
            "mode": self.mode,
            "beta_deg": math.degrees(self.beta_rad),
            "gamma_deg": math.degrees(self.gamma_rad),
            "grips": [g.to_json() for g in self.grips],
            "reason": self.reason,
            "cones": [c.to_json() for c in self.cones],
        }


@runtime_checkable
class _EntriesJson(Protocol):
    """A pair sequence that writes its own JSON (``planner.pair_table.PairTable``)."""

    def entries_json(self) -> list[dict[str, Any]]: ...


def _pairs_json(pairs: Sequence[PairResult]) -> list[dict[str, Any]]:
    if isinstance(pairs, _EntriesJson):
        return pairs.entries_json()
    return [p.to_json() for p in pairs]


@dataclass(frozen=True, slots=True)
class PlanResult:
    """The whole plan of one slice. ``grips`` is the ranked list, rank 1 first."""

    params: PlanParams
    model: SliceModel
    units: str
    mass_kg: float | None
    pairs_total: int
    pairs: Sequence[PairResult]  # a planner.pair_table.PairTable from plan
    grips: tuple[Grip, ...]
    alpha_rad: float
    warnings: tuple[str, ...] = ()

    @property
    def grippable(self) -> bool:
        return bool(self.grips)

    @collector_paused()
    def to_json(self) -> dict[str, Any]:
        """The plan result as JSON (docs/result-format.md)."""
        m = self.model
        features = []
        for i, fid in enumerate(m.feat_ids):
            features.append(
                {
                    "id": fid,
                    "kind": "edge" if m.feat_edge[i] >= 0 else "reflex",
                    "ring": int(
                        m.edge_ring[m.feat_edge[i] if m.feat_edge[i] >= 0 else m.feat_vertex[i]]
                    ),
                    "start": _pt(m.feat_start[i]),
                    "end": _pt(m.feat_end[i]),
                    "normal_deg": math.degrees(float(m.feat_normal_rad[i])),
                    "half_angle_deg": math.degrees(self.alpha_rad + float(m.feat_half_fan_rad[i])),
                }
            )
        return {
            "schema_version": SCHEMA_VERSION,
            "units": self.units,
            "mass_kg": self.mass_kg,
            "params": {**self.params.to_json(), "simplify_tolerance": 0.0},
            "slice": {
                "rings": [
                    {
                        "id": r.ring_id,
                        "polygon": r.polygon_id,
                        "kind": r.kind,
                        "points": [_pt(x) for x in r.points],
                    }
                    for r in m.rings
                ],
                "com": _pt(m.com),
                "com_in_material": m.com_in_material,
                "area": m.area,
                "part_from_plane": None,
            },
            "features": features,
            "corners": [_pt(c) for c in m.corners],
            "counts": {
                "pairs_total": self.pairs_total,
                "pairs_friction_ok": len(self.pairs),
                "grips": len(self.grips),
            },
            "pairs": _pairs_json(self.pairs),
            "grips": [g.to_json() for g in self.grips],
            "grippable": self.grippable,
            "warnings": list(self.warnings),
        }
