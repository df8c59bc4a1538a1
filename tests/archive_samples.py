"""Hand-made plan results in the shape of docs/result-format.md, for the archive tests.

``trapezoid_result`` computes its grips by hand from docs/grip-model.md for a trapezoid
``(0, 0), (w, 0), (w, h_right), (0, h_left)`` with the com at its area centroid: the only
pairs passing the friction test are bottom/top and right/left; each has one best grip
(least phi and least delta coincide: the balanced axis through the com). ``u_result`` is a
U-shaped slice sliced from a mesh, with a reflex vertex, a perturbed grip and a cone.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = [
    "HASH_A",
    "HASH_B",
    "T0_NS",
    "gamma_deg_of_trapezoid",
    "session",
    "trapezoid_result",
    "trapezoid_revisions",
    "u_result",
    "write_revisions",
    "write_u_plan",
]


def _centroid(points: list[list[float]]) -> tuple[float, float, float]:
    a = cx = cy = 0.0
    for (x0, y0), (x1, y1) in zip(points, points[1:] + points[:1], strict=True):
        cross = x0 * y1 - x1 * y0
        a += cross
        cx += (x0 + x1) * cross
        cy += (y0 + y1) * cross
    a /= 2.0
    return cx / (6.0 * a), cy / (6.0 * a), a


def _feature(fid: str, start: list[float], end: list[float], alpha_deg: float) -> dict[str, Any]:
    dx, dy = end[0] - start[0], end[1] - start[1]
    normal = math.degrees(math.atan2(dx, -dy)) % 360.0  # left of the direction (CCW ring)
    return {
        "id": fid,
        "kind": "edge",
        "ring": 0,
        "start": start,
        "end": end,
        "normal_deg": normal,
        "half_angle_deg": alpha_deg,
    }


def gamma_deg_of_trapezoid(w: float, h_left: float, h_right: float) -> float:
    """The balanced-axis tilt of the bottom/top pair (equal cones: half of beta)."""
    return 0.5 * math.degrees(math.atan2(h_right - h_left, w))


def _grip(
    rank: int | None,
    features: list[str],
    p: list[float],
    q: list[float],
    gamma_deg: float,
    alpha_deg: float,
) -> dict[str, Any]:
    width = math.hypot(q[0] - p[0], q[1] - p[1])
    theta = math.degrees(math.atan2(q[1] - p[1], q[0] - p[0])) % 360.0
    return {
        "rank": rank,
        "features": features,
        "mode": "squeeze",
        "p": p,
        "q": q,
        "p3": None,
        "q3": None,
        "theta_deg": theta,
        "objective": "both",
        "perturbed": False,
        "phi_deg": 0.0,
        "friction_use": abs(gamma_deg) / alpha_deg,
        "mu_required": math.tan(math.radians(abs(gamma_deg))),
        "delta": 0.0,
        "torque": None,
        "width": width,
    }


def trapezoid_result(
    w: float,
    h_left: float,
    h_right: float,
    *,
    mu: float = 0.5,
    epsilon: float = 0.5,
    max_opening: float = 150.0,
) -> dict[str, Any]:
    """The plan of a trapezoid, grips computed by hand (see the module docstring)."""
    pts = [[0.0, 0.0], [w, 0.0], [w, h_right], [0.0, h_left]]
    cx, cy, area = _centroid(pts)
    alpha = math.degrees(math.atan(mu))
    feats = [_feature(f"r0e{i}", pts[i], pts[(i + 1) % 4], alpha) for i in range(4)]
    gamma = gamma_deg_of_trapezoid(w, h_left, h_right)
    # bottom/top: axis through the com tilted by gamma from the bottom's normal (+y)
    t = math.tan(math.radians(gamma))
    x_bottom = cx + t * cy
    # intersect the axis x = cx - t (y - cy) with the top line y = h_left + s x
    s = (h_right - h_left) / w
    y_top = (h_left + s * (cx + t * cy)) / (1 + s * t)
    x_top = cx - t * (y_top - cy)
    bt = _grip(None, ["r0e0", "r0e2"], [x_bottom, 0.0], [x_top, y_top], gamma, alpha)
    rl = _grip(None, ["r0e1", "r0e3"], [w, cy], [0.0, cy], 0.0, alpha)
    pairs: list[dict[str, Any]] = []
    ranked: list[dict[str, Any]] = []
    for features, grip, beta in ((["r0e0", "r0e2"], bt, 2 * gamma), (["r0e1", "r0e3"], rl, 0.0)):
        ok = grip["width"] <= max_opening
        pairs.append(
            {
                "features": features,
                "mode": "squeeze",
                "beta_deg": beta,
                "gamma_deg": beta / 2,
                "grips": [grip] if ok else [],
                "reason": None if ok else "opening",
                "cones": [],
            }
        )
        if ok:
            ranked.append(grip)
    ranked.sort(key=lambda g: (g["friction_use"], g["delta"]))
    for rank, grip in enumerate(ranked, start=1):
        grip["rank"] = rank
    return {
        "schema_version": "1",
        "units": "mm",
        "mass_kg": None,
        "params": {
            "mu": mu,
            "epsilon": epsilon,
            "max_opening": max_opening,
            "min_opening": 0.0,
            "corner_angle_deg": 20.0,
            "rank_by": "friction",
            "mode": "squeeze",
            "collinear_tol": 1e-9,
            "simplify_tolerance": 0.0,
        },
        "slice": {
            "rings": [{"id": 0, "polygon": 0, "kind": "outer", "points": pts}],
            "com": [cx, cy],
            "com_in_material": True,
            "area": area,
            "part_from_plane": None,
        },
        "features": feats,
        "corners": pts,
        "counts": {"pairs_total": 6, "pairs_friction_ok": 2, "grips": len(ranked)},
        "pairs": pairs,
        "grips": [dict(g) for g in ranked],
        "grippable": bool(ranked),
        "warnings": [],
    }


def u_result() -> dict[str, Any]:
    """A U-shaped bracket sliced from a mesh: a reflex vertex, a perturbed grip, a cone."""
    outer = [
        [0.0, 0.0],
        [60.0, 0.0],
        [60.0, 40.0],
        [45.0, 40.0],
        [45.0, 12.5],
        [15.0, 12.5],
        [15.0, 40.0],
        [0.0, 40.0],
    ]
    alpha = math.degrees(math.atan(0.4))
    part_from_plane = [
        [1.0, 0.0, 0.0, -30.0],
        [0.0, 0.0, -1.0, 7.25],
        [0.0, 1.0, 0.0, -20.0],
        [0.0, 0.0, 0.0, 1.0],
    ]

    def p3(xy: list[float]) -> list[float]:
        return [xy[0] - 30.0, 7.25, xy[1] - 20.0]

    perturbed = {
        "rank": 2,
        "features": ["r0e0", "r0v4"],
        "mode": "squeeze",
        "p": [45.000000000000014, 0.0],
        "q": [45.0, 12.5],
        "p3": p3([45.0, 0.0]),
        "q3": p3([45.0, 12.5]),
        "theta_deg": 90.0,
        "objective": "friction",
        "perturbed": True,
        "phi_deg": 3.1415926535897936,
        "friction_use": 0.14366,
        "mu_required": 0.054914,
        "delta": 14.375000000000002,
        "torque": 0.0211522,
        "width": 12.5,
    }
    best = {
        "rank": 1,
        "features": ["r0e1", "r0e7"],
        "mode": "squeeze",
        "p": [60.0, 17.8125],
        "q": [0.0, 17.8125],
        "p3": p3([60.0, 17.8125]),
        "q3": p3([0.0, 17.8125]),
        "theta_deg": 180.0,
        "objective": "both",
        "perturbed": False,
        "phi_deg": 0.0,
        "friction_use": 0.0,
        "mu_required": 0.0,
        "delta": 0.0,
        "torque": 0.0,
        "width": 60.0,
    }
    return {
        "schema_version": "1",
        "units": "mm",
        "mass_kg": 0.150,
        "params": {
            "mu": 0.4,
            "epsilon": 0.25,
            "max_opening": 80.0,
            "min_opening": 5.0,
            "corner_angle_deg": 20.0,
            "rank_by": "friction",
            "mode": "squeeze",
            "collinear_tol": 1e-9,
            "simplify_tolerance": 0.0,
        },
        "slice": {
            "rings": [{"id": 0, "polygon": 0, "kind": "outer", "points": outer}],
            "com": [30.0, 17.8125],
            "com_in_material": True,
            "area": 1575.0,
            "part_from_plane": part_from_plane,
        },
        "features": [
            {
                "id": "r0e0",
                "kind": "edge",
                "ring": 0,
                "start": outer[0],
                "end": outer[1],
                "normal_deg": 90.0,
                "half_angle_deg": alpha,
            },
            {
                "id": "r0e1",
                "kind": "edge",
                "ring": 0,
                "start": outer[1],
                "end": outer[2],
                "normal_deg": 180.0,
                "half_angle_deg": alpha,
            },
            {
                "id": "r0v4",
                "kind": "reflex",
                "ring": 0,
                "start": outer[4],
                "end": outer[4],
                "normal_deg": 225.0,
                "half_angle_deg": alpha + 45.0,
            },
            {
                "id": "r0e7",
                "kind": "edge",
                "ring": 0,
                "start": outer[7],
                "end": outer[0],
                "normal_deg": 0.0,
                "half_angle_deg": alpha,
            },
        ],
        "corners": [outer[i] for i in (0, 1, 2, 3, 6, 7)],
        "counts": {"pairs_total": 36, "pairs_friction_ok": 3, "grips": 2},
        "pairs": [
            {
                "features": ["r0e1", "r0e7"],
                "mode": "squeeze",
                "beta_deg": 0.0,
                "gamma_deg": 0.0,
                "grips": [best],
                "reason": None,
                "cones": [],
            },
            {
                "features": ["r0e0", "r0v4"],
                "mode": "squeeze",
                "beta_deg": 45.0,
                "gamma_deg": 16.23,
                "grips": [perturbed],
                "reason": None,
                "cones": [{"apex": [45.0, 12.5], "theta_min_deg": 68.2, "theta_max_deg": 90.0}],
            },
            {
                "features": ["r0e0", "r0e3"],
                "mode": "squeeze",
                "beta_deg": 0.0,
                "gamma_deg": 0.0,
                "grips": [],
                "reason": "accessibility",
                "cones": [],
            },
        ],
        "grips": [best, perturbed],
        "grippable": True,
        "warnings": ["com from the mesh's mass properties after a repair (3 holes filled)"],
        "part": {
            "name": "bracket_ü",
            "path": "/designs/export/bracket_ü.stl",
            "format": "stl",
            "sha256": "ab" * 32,
            "bytes": 68484,
            "up_axis": "y",
            "com3": [0.0, 7.25, -2.1875],
            "com_source": "repaired",
        },
    }


HASH_A = "3f2a9c1d0e4b" + "a" * 52
HASH_B = "9a8b7c6d5e4f" + "b" * 52
T0_NS = 1_777_777_777_000_000_000  # 2026-05-03T03:09:37Z


def session(command: str = "gripwatch watch parts/") -> dict[str, Any]:
    """A session record as the commands give it: the resolved config and the command."""
    from gripwatch.config import load_config

    return {"config": load_config().to_json(), "command": command}


def write_u_plan(writer: Any, *, revision: int = 1, saved_at_ns: int = T0_NS) -> None:
    """Write ``u_result()`` as part ``u`` (``/p/u.stl``, content ``HASH_A``): the plan of
    the tests where only its revision and save time matter."""
    writer.write_plan(
        u_result(),
        path="/p/u.stl",
        name="u",
        content_hash=HASH_A,
        revision=revision,
        saved_at_ns=saved_at_ns,
    )


def trapezoid_revisions() -> list[dict[str, Any]]:
    """Four saves of part ``trap``: the keywords of write_plan (or write_error) plus result.

    1: 40 x (20, 24), 2 grips. 2: stretched to 160 wide, past the 150 stroke: the
    right/left grip is lost and the bottom/top grip moves (lost 2, gained 1), best
    mu_required 0 -> tan(gamma). 3: the file does not load (an error). 4: a 40 x 20
    rectangle, 2 grips again, compared with revision 2.
    """
    path = "/designs/export/trap.stl"
    return [
        {
            "result": trapezoid_result(40.0, 20.0, 24.0),
            "path": path,
            "name": "trap",
            "content_hash": HASH_A,
            "revision": 1,
            "saved_at_ns": T0_NS,
        },
        {
            "result": trapezoid_result(160.0, 20.0, 24.0),
            "path": path,
            "name": "trap",
            "content_hash": HASH_B,
            "revision": 2,
            "saved_at_ns": T0_NS + 60_000_000_000,
        },
        {
            "error": {"stage": "load", "message": f"{path}: no triangles in the file"},
            "path": path,
            "name": "trap",
            "revision": 3,
            "saved_at_ns": T0_NS + 120_000_000_000,
        },
        {
            "result": trapezoid_result(40.0, 20.0, 20.0),
            "path": path,
            "name": "trap",
            "content_hash": HASH_A,
            "revision": 4,
            "saved_at_ns": T0_NS + 180_000_000_000,
        },
    ]


def write_revisions(writer: Any, revisions: list[dict[str, Any]]) -> None:
    """Write ``trapezoid_revisions()``-style entries: a plan, or an error when 'error'."""
    for rev in revisions:
        ident = {k: rev[k] for k in ("path", "name", "revision", "saved_at_ns")}
        if "error" in rev:
            writer.write_error(**ident, **rev["error"])
        else:
            writer.write_plan(rev["result"], content_hash=rev["content_hash"], **ident)
