"""Independent slice model, validity check and measures of parallel-jaw grips.

Written from docs/grip-model.md alone, as the truth the planner is
tested against: nothing here imports or mirrors ``planner``. Lengths are in the slice's
units, angles in radians; every tolerance is a named constant below, lengths relative to the
bounding-box diagonal of the slice.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.prepared import PreparedGeometry, prep

__all__ = [
    "ANG_TOL", "MIN_WIDTH_REL", "REL_TOL", "Feature", "Measures", "OracleParams", "SliceModel",
    "build_model",
    "check_grip", "contact_rounding", "measures", "wrap",
]

Mode = Literal["squeeze", "expand"]

REL_TOL = 1e-9
"""Length tolerance as a fraction of the slice's bounding-box diagonal."""
ANG_TOL = 1e-9
"""Angle tolerance of the friction rules, radians."""
MIN_WIDTH_REL = 1e-6
"""Contacts closer than this (fraction of the diagonal, the scale docs/grip-model.md compares
delta on) are one point: d = (q - p) / |q - p| is then numerical noise, so such a "grip"
has no axis at all (two jaws cannot close on a single point either)."""


def wrap(angle_rad: float) -> float:
    """``angle_rad`` wrapped into (-pi, pi]."""
    a = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if a == -math.pi else a


def _angle_between(u: np.ndarray, v: np.ndarray) -> float:
    """Unsigned angle between two vectors, accurate near 0 (atan2 of cross and dot)."""
    return math.atan2(abs(float(u[0] * v[1] - u[1] * v[0])), float(u @ v))


@dataclass(frozen=True, slots=True)
class OracleParams:
    """The planner parameters the oracle reads (docs/grip-model.md)."""

    mu: float = 0.5
    epsilon: float = 0.5
    max_opening: float = math.inf
    min_opening: float = 0.0
    corner_angle_deg: float = 20.0
    collinear_tol: float = 1e-9

    @property
    def alpha_rad(self) -> float:
        # docs/grip-model.md: cones are capped at the cone of mu = 100
        return math.atan(min(self.mu, 100.0))

    @classmethod
    def of(cls, params: Any) -> OracleParams:
        """Copy the fields of any object carrying them (e.g. ``planner.PlanParams``)."""
        if isinstance(params, OracleParams):
            return params
        names = ("mu", "epsilon", "max_opening", "min_opening", "corner_angle_deg",
                 "collinear_tol")
        return cls(**{n: float(getattr(params, n)) for n in names})


@dataclass(frozen=True, slots=True)
class Feature:
    """A contact feature: an edge, or a reflex vertex (start == end).

    ``normal_rad`` is the inward normal (for a reflex vertex the bisector of its edges'
    normals); ``fan_half_rad`` is half the angle between a reflex vertex's edge normals
    (0 for an edge), so the friction half-angle is ``alpha + fan_half_rad``.
    """

    index: int
    kind: str
    ring: int
    start: tuple[float, float]
    end: tuple[float, float]
    normal_rad: float
    fan_half_rad: float

    def half_angle(self, alpha_rad: float) -> float:
        return alpha_rad + self.fan_half_rad

    @property
    def normal(self) -> np.ndarray:
        return np.array([math.cos(self.normal_rad), math.sin(self.normal_rad)])


@dataclass(frozen=True)
class SliceModel:
    """The slice (docs/grip-model.md): oriented rings, merged edges, corners, features.

    ``rings[i]`` is an (n, 2) float array without the closing point, material on the left.
    ``edges`` is (E, 2, 2): start and end of every edge of every ring. ``corners`` is (K, 2).
    """

    rings: tuple[np.ndarray, ...]
    ring_is_outer: tuple[bool, ...]
    edges: np.ndarray
    corners: np.ndarray
    vertices: np.ndarray
    features: tuple[Feature, ...]
    geometry: MultiPolygon
    com: np.ndarray
    com_given: bool
    area: float
    diag: float
    tol: float
    eroded: PreparedGeometry
    corner_angle_deg: float

    def match_feature(self, kind: str, start: Sequence[float], end: Sequence[float],
                      normal_deg: float | None = None) -> Feature:
        """The feature with this kind and geometry (either direction for an edge). Where
        two rings touch, two reflex vertices share a point: ``normal_deg`` then picks the
        one whose normal is nearest."""
        s = np.asarray(start, float)
        e = np.asarray(end, float)
        tol = 1e-7 * self.diag
        found = []
        for f in self.features:
            if f.kind != kind:
                continue
            fs, fe = np.asarray(f.start), np.asarray(f.end)
            if (np.linalg.norm(fs - s) <= tol and np.linalg.norm(fe - e) <= tol) or (
                np.linalg.norm(fs - e) <= tol and np.linalg.norm(fe - s) <= tol
            ):
                found.append(f)
        if not found:
            raise LookupError(f"no {kind} feature from {list(s)} to {list(e)} in the slice")
        if normal_deg is None or len(found) == 1:
            return found[0]
        return min(found, key=lambda f: abs(math.remainder(
            math.degrees(f.normal_rad) - normal_deg, 360.0)))

    def resolve(self, feature: Feature | Mapping[str, Any]) -> Feature:
        """An oracle feature from itself or from a result's feature dict (by geometry)."""
        if isinstance(feature, Feature):
            return feature
        normal = feature.get("normal_deg")
        return self.match_feature(str(feature["kind"]), feature["start"], feature["end"],
                                  None if normal is None else float(normal))


def _signed_area(pts: np.ndarray) -> float:
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _turns(pts: np.ndarray) -> np.ndarray:
    """Signed turn at every vertex (radians, left turns positive)."""
    u = pts - np.roll(pts, 1, axis=0)
    v = np.roll(pts, -1, axis=0) - pts
    cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    dot = np.sum(u * v, axis=1)
    return np.arctan2(cross, dot)


def _clean_ring(coords: Sequence[Sequence[float]], *, outer: bool,
                collinear_tol: float, merge_len: float = 0.0) -> np.ndarray:
    pts = np.asarray(coords, dtype=float)
    if pts.ndim != 2 or pts.shape[1] < 2:
        raise ValueError("ring coordinates must be (n, 2)")
    pts = pts[:, :2]
    if not np.all(np.isfinite(pts)):
        raise ValueError("ring has non-finite coordinates")
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    keep = np.ones(len(pts), bool)
    keep[1:] = np.any(pts[1:] != pts[:-1], axis=1)
    pts = pts[keep]
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise ValueError("ring has fewer than 3 distinct vertices")
    area = _signed_area(pts)
    if (area < 0) == outer:
        pts = pts[::-1].copy()
    # points closer than the touching slack are one vertex (docs/grip-model.md): walk the
    # ring as oriented, keeping a point only when it is farther than that from the last kept
    kept = [pts[0]]
    for x in pts[1:]:
        if float(np.hypot(*(x - kept[-1]))) > merge_len:
            kept.append(x)
    while len(kept) > 1 and float(np.hypot(*(kept[-1] - kept[0]))) <= merge_len:
        kept.pop()
    pts = np.array(kept)
    if len(pts) < 3:
        raise ValueError("ring has fewer than 3 distinct vertices")
    # Merge collinear neighbours one vertex at a time, smallest turn first, so the result
    # does not depend on where the ring starts. The tip of a spike or slit whose sides
    # meet at less than the tolerance goes the same way (its turn is within it of pi).
    while len(pts) > 3:
        turn = np.abs(_turns(pts))
        t = np.minimum(turn, math.pi - turn)
        # a spike or slit no wider than the touching slack (its shorter side times the
        # sine of its angle) goes first
        u = pts - np.roll(pts, 1, axis=0)
        v = np.roll(pts, -1, axis=0) - pts
        width = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) / np.maximum(
            np.hypot(u[:, 0], u[:, 1]), np.hypot(v[:, 0], v[:, 1]))
        t = np.where((turn > 0.5 * math.pi) & (width <= merge_len), -1.0, t)
        i = int(np.argmin(t))
        if t[i] >= collinear_tol:
            break
        pts = np.delete(pts, i, axis=0)
    return pts


def _xy(pt: np.ndarray) -> tuple[float, float]:
    return (float(pt[0]), float(pt[1]))


def _polygons(geometry: BaseGeometry) -> list[Polygon]:
    if isinstance(geometry, Polygon):
        return [geometry]
    if isinstance(geometry, MultiPolygon):
        return list(geometry.geoms)
    raise TypeError(f"expected a Polygon or MultiPolygon, got {geometry.geom_type}")


def build_model(geometry: BaseGeometry, *, com: Sequence[float] | None = None,
                corner_angle_deg: float = 20.0, collinear_tol: float = 1e-9) -> SliceModel:
    """The slice model of a shapely Polygon or MultiPolygon.

    Parameters
    ----------
    geometry : the slice, any orientation, possibly with holes and islands.
    com : projected center of mass; the area centroid when None.
    corner_angle_deg : convex vertices turning at least this much are corners.
    collinear_tol : neighbouring edges turning less than this (radians) are merged.
    """
    rings: list[np.ndarray] = []
    outer_flags: list[bool] = []
    polys: list[Polygon] = []
    x0, y0, x1, y1 = geometry.bounds
    merge_len = REL_TOL * math.hypot(x1 - x0, y1 - y0)
    for poly in _polygons(geometry):
        ext = _clean_ring(poly.exterior.coords, outer=True, collinear_tol=collinear_tol,
                          merge_len=merge_len)
        holes = [_clean_ring(r.coords, outer=False, collinear_tol=collinear_tol,
                             merge_len=merge_len) for r in poly.interiors]
        rings.append(ext)
        outer_flags.append(True)
        rings.extend(holes)
        outer_flags.extend([False] * len(holes))
        polys.append(Polygon(ext, holes))
    shape = MultiPolygon(polys)
    # moments about a vertex of the slice: about the origin they cancel far from it
    base = rings[0][0]
    area = sum(_signed_area(r - base) for r in rings)
    if com is None:
        # Area centroid: sum over rings of the signed triangle-fan moments.
        cx = cy = 0.0
        for r in rings:
            x, y = r[:, 0] - base[0], r[:, 1] - base[1]
            xn, yn = np.roll(x, -1), np.roll(y, -1)
            cr = x * yn - xn * y
            cx += float(np.sum((x + xn) * cr)) / 6.0
            cy += float(np.sum((y + yn) * cr)) / 6.0
        com_xy = base + np.array([cx / area, cy / area])
    else:
        com_xy = np.asarray(com, dtype=float)
    all_pts = np.concatenate(rings)
    lo, hi = all_pts.min(axis=0), all_pts.max(axis=0)
    diag = float(np.linalg.norm(hi - lo))
    tol = REL_TOL * diag
    edges: list[np.ndarray] = []
    corners: list[np.ndarray] = []
    features: list[Feature] = []
    corner_rad = math.radians(corner_angle_deg)
    for ri, r in enumerate(rings):
        turn = _turns(r)
        nxt = np.roll(r, -1, axis=0)
        for i in range(len(r)):
            dx, dy = nxt[i] - r[i]
            features.append(Feature(len(features), "edge", ri, _xy(r[i]), _xy(nxt[i]),
                                    wrap(math.atan2(dy, dx) + math.pi / 2), 0.0))
            edges.append(np.array([r[i], nxt[i]]))
        for i in range(len(r)):
            if turn[i] > 0 and turn[i] >= corner_rad - math.radians(0.05):  # documented
                corners.append(r[i])
            elif turn[i] < 0:
                dx, dy = r[i] - r[i - 1]
                n_in = math.atan2(dy, dx) + math.pi / 2  # normal of the edge arriving
                features.append(Feature(len(features), "reflex", ri, _xy(r[i]),
                                        _xy(r[i]), wrap(n_in + turn[i] / 2),
                                        abs(float(turn[i])) / 2))
    eroded = shape.buffer(-tol, quad_segs=4)
    return SliceModel(
        rings=tuple(rings), ring_is_outer=tuple(outer_flags), edges=np.array(edges),
        corners=np.array(corners).reshape(-1, 2), vertices=all_pts, features=tuple(features),
        geometry=shape, com=com_xy, com_given=com is not None, area=area, diag=diag, tol=tol,
        eroded=prep(eroded), corner_angle_deg=corner_angle_deg,
    )


@dataclass(frozen=True, slots=True)
class Measures:
    """The measures (docs/grip-model.md) of one grip, recomputed from p and q (radians inside)."""

    theta_rad: float      # direction of d = (q - p) / |q - p|, ccw from +x
    rel_theta_rad: float  # signed angle from a's normal to the force at p
    beta_rad: float
    gamma_rad: float
    phi_rad: float
    friction_use: float
    mu_required: float
    delta: float
    width: float


def _share(dev: float, half: float) -> float:
    if half > 0:
        return dev / half
    return 0.0 if dev <= ANG_TOL else math.inf


def pair_angles(fa: Feature, fb: Feature, alpha_rad: float) -> tuple[float, float]:
    """(beta, gamma) of the pair (a, b), radians."""
    beta = wrap(fb.normal_rad + math.pi - fa.normal_rad)
    ha, hb = fa.half_angle(alpha_rad), fb.half_angle(alpha_rad)
    gamma = 0.0 if ha + hb == 0 else beta * ha / (ha + hb)
    return beta, gamma


def measures(model: SliceModel, p: Sequence[float], q: Sequence[float], fa: Feature,
             fb: Feature, *, alpha_rad: float, mode: Mode) -> Measures:
    """The measures of the grip with contacts ``p`` on ``fa`` and ``q`` on ``fb``."""
    p_xy, q_xy = np.asarray(p, float), np.asarray(q, float)
    width = float(np.linalg.norm(q_xy - p_xy))
    d = (q_xy - p_xy) / width
    force = d if mode == "squeeze" else -d
    beta, gamma = pair_angles(fa, fb, alpha_rad)
    rel = wrap(math.atan2(force[1], force[0]) - fa.normal_rad)
    dev_b = wrap(rel - beta)
    ha, hb = fa.half_angle(alpha_rad), fb.half_angle(alpha_rad)
    use = max(_share(abs(rel), ha), _share(abs(dev_b), hb))
    need = max(max(0.0, abs(rel) - fa.fan_half_rad), max(0.0, abs(dev_b) - fb.fan_half_rad))
    com_rel = model.com - p_xy
    delta = abs(float(d[0] * com_rel[1] - d[1] * com_rel[0]))
    return Measures(math.atan2(d[1], d[0]), rel, beta, gamma, abs(wrap(rel - gamma)), use,
                    math.tan(need), delta, width)


def _on_feature(model: SliceModel, x: np.ndarray, f: Feature) -> bool:
    s, e = np.asarray(f.start), np.asarray(f.end)
    if f.kind == "reflex":
        return bool(np.linalg.norm(x - s) <= 10 * model.tol)
    u = e - s
    lam = float(np.clip((x - s) @ u / (u @ u), 0.0, 1.0))
    return bool(np.linalg.norm(s + lam * u - x) <= 10 * model.tol)


def contact_rounding(p: np.ndarray, q: np.ndarray) -> float:
    """How far contacts rounded to doubles can be from the true ones: a few units in the
    last place of their coordinates' magnitude."""
    return 2.0 * float(np.finfo(float).eps) * float(np.max(np.abs(np.concatenate([p, q]))))


def _material_for(model: SliceModel, turn: float) -> PreparedGeometry:
    """The material a grip's jaw paths must not enter: eroded by ``tol``, and on a grip so
    narrow that its contacts, rounded to doubles, only fix its axis to ``turn`` radians,
    by what that turn moves a path across the slice as well (contacts 3e-8 apart near
    coordinates of 10 turn the axis by 3e-7 rad, 2e-8 at a vertex 0.06 away)."""
    extra = 2.0 * model.diag * turn
    if extra <= 0.1 * model.tol:
        return model.eroded
    return prep(model.geometry.buffer(-(model.tol + extra), quad_segs=4))


def check_grip(model: SliceModel, grip: Mapping[str, Any] | Sequence[Sequence[float]],
               feature_a: Feature | Mapping[str, Any], feature_b: Feature | Mapping[str, Any],
               params: Any, mode: Mode, *, opening_slack: float | None = None,
               direction: np.ndarray | None = None) -> str | None:
    """Which rule of docs/grip-model.md the grip breaks, or None when it is valid.

    Parameters
    ----------
    model : the slice (from :func:`build_model`).
    grip : ``{"p": [x, y], "q": [x, y], ...}`` or ``(p, q)``; p lies on ``feature_a``.
    feature_a, feature_b : oracle features, or feature dicts of a result (matched by
        geometry, so the normals used are the oracle's own).
    params : anything with ``mu``, ``epsilon``, ``min_opening``, ``max_opening``.
    mode : ``"squeeze"`` or ``"expand"``.
    opening_slack : how far the width may pass the opening bounds (default: the model's
        tol) and the least width (default: 1e-6 of it). A check that a cone cannot go on
        uses a rounding slack instead: where the chord length is stationary in the
        direction, a slack of tol alone admits a tilt of sqrt(2 tol / width) radians.
    direction : the axis's unit direction where it is known exactly (a cone check gives
        the axis as apex and direction). The axis is then not the one the rounded
        contacts fix, so their rounding does not turn it.

    Returns
    -------
    None, or one of ``"feature"`` (contacts not on distinct features), ``"degenerate"``
    (p and q coincide, so there is no axis), ``"friction"``, ``"accessibility"``,
    ``"opening"``, ``"stay-out"``.
    """
    prm = OracleParams.of(params)
    fa, fb = model.resolve(feature_a), model.resolve(feature_b)
    if isinstance(grip, Mapping):
        p, q = np.asarray(grip["p"], float), np.asarray(grip["q"], float)
    else:
        p, q = np.asarray(grip[0], float), np.asarray(grip[1], float)
    width = float(np.linalg.norm(q - p))
    if fa.index == fb.index:
        return "feature"
    if not (_on_feature(model, p, fa) and _on_feature(model, q, fb)):
        return "feature"
    # the planner's rule: contacts closer than MIN_WIDTH_REL of the diagonal are one point
    # (with the opening's rounding slack where one is given: near a sharp corner the width
    # changes by 1e-7 of itself over the 0.001 degrees a cone check steps)
    # (far from the origin, rounding the contacts to doubles moves them by ``rounding``
    # and turns a narrow axis by ``turn``: 1e-7 and 1e-5 rad for a width of 0.02 at 1e9)
    rounding = contact_rounding(p, q)
    turn = 0.0 if direction is not None else 2.0 * rounding / width if width > 0 else math.inf
    min_width = MIN_WIDTH_REL * model.diag
    if width < (min_width * (1.0 - 1e-6) if opening_slack is None
                else min_width - opening_slack) - 2.0 * rounding:
        return "degenerate"
    d = (q - p) / width if direction is None else np.asarray(direction, float)
    force = d if mode == "squeeze" else -d
    alpha = prm.alpha_rad
    if _angle_between(force, fa.normal) > fa.half_angle(alpha) + ANG_TOL + turn:
        return "friction"
    if _angle_between(-force, fb.normal) > fb.half_angle(alpha) + ANG_TOL + turn:
        return "friction"
    far = 4.0 * model.diag + float(np.linalg.norm(p - model.vertices[0]))
    if mode == "squeeze":
        paths = [LineString([p, p - far * d]), LineString([q, q + far * d])]
    else:
        paths = [LineString([p, q])]
    if any(_material_for(model, turn).intersects(path) for path in paths):
        return "accessibility"
    # (the planner allows tol too: a width at its very end, recomputed from the rounded
    # contacts, can pass it by their rounding)
    slack = (model.tol if opening_slack is None else opening_slack) + 2.0 * rounding
    if not (prm.min_opening - slack <= width <= prm.max_opening + slack):
        return "opening"
    if len(model.corners) and prm.epsilon > 0:
        for x in (p, q):
            if float(np.min(np.linalg.norm(model.corners - x, axis=1))) < prm.epsilon - model.tol:
                return "stay-out"
    return None
