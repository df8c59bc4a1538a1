"""Compare a plan result (docs/result-format.md) with the independent oracle.

:func:`disagreements` returns every way a result departs from the oracle's truth, as
one-line strings, so a failing test lists all of them at once together with the input that
reproduces them.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from oracle import PairTruth, search
from oracle_model import (
    ANG_TOL,
    OracleParams,
    SliceModel,
    check_grip,
    contact_rounding,
    measures,
    pair_angles,
)
from shapely.geometry import LineString, Point
from shapely.prepared import prep

__all__ = ["PHI_TOL_RAD", "DELTA_TOL_REL", "cone_not_maximal", "cone_problems", "disagreements",
           "grip_problems", "index_features", "opening_band", "pair_key", "strict_model"]

PHI_TOL_RAD = 1e-6
"""Optimality slack for phi (docs/grip-model.md)."""
DELTA_TOL_REL = 1e-6
"""Optimality slack for delta, as a fraction of the bounding-box diagonal (docs/grip-model.md)."""
TIE_PHI_RAD = 1e-9
TIE_DELTA_REL = 1e-9
"""Lexicographic ties are only judged on a plateau at zero (phi = 0: every axis along the
balanced direction; delta = 0: every axis through the com). Elsewhere an optimum is a
single axis, or sits on a smooth curve where a delta within 1e-9 of the least can belong to
an axis whose phi differs by much more, so a fuzzy tie would accuse a correct answer."""


def _phi_slack(model: SliceModel, *widths: float) -> float:
    """``PHI_TOL_RAD``, or more on narrow grips: the oracle's search lets a contact move by
    its length slack ``tol``, which turns an axis of width ``w`` by up to ``2 tol / w``
    radians (a grip across a hole a thousandth of the slice's size, say)."""
    w = min(widths)
    return PHI_TOL_RAD + (2.0 * model.tol / w if w > 0 else math.inf)


def _delta_slack(model: SliceModel, grip: Mapping[str, Any], *widths: float) -> float:
    """``DELTA_TOL_REL`` of the diagonal, plus what the turn of ``_phi_slack`` moves the
    axis at the com: the distance from the com to the grip times that angle."""
    p, q = np.asarray(grip["p"], float), np.asarray(grip["q"], float)
    lever = float(np.linalg.norm(0.5 * (p + q) - model.com)) + 0.5 * float(grip["width"])
    turn = _phi_slack(model, float(grip["width"]), *widths) - PHI_TOL_RAD
    return DELTA_TOL_REL * model.diag + lever * turn


def _printed_turn(grip: Mapping[str, Any]) -> float:
    """How far the axis of a grip can turn (radians) between its true contacts and ``p``,
    ``q`` as printed, each rounded to doubles: far from the origin a narrow grip's
    direction is only known to that (2e-12 of 1e4 across 2e-5 is 1e-7 rad)."""
    p, q = np.asarray(grip["p"], float), np.asarray(grip["q"], float)
    width = float(np.linalg.norm(q - p))
    return 2.0 * contact_rounding(p, q) / width if width > 0 else math.inf


def _deg_close(a: float, b: float, tol: float = 1e-6) -> bool:
    return abs(math.remainder(a - b, 360.0)) <= tol


def index_features(model: SliceModel, doc: Mapping[str, Any]) -> tuple[dict[str, int],
                                                                       list[str]]:
    """Map each result feature id to the oracle feature with the same geometry."""
    ids: dict[str, int] = {}
    problems: list[str] = []
    for f in doc["features"]:
        try:
            of = model.match_feature(f["kind"], f["start"], f["end"], f["normal_deg"])
        except LookupError as exc:
            problems.append(f"feature {f['id']}: {exc}")
            continue
        ids[f["id"]] = of.index
        if not _deg_close(f["normal_deg"], math.degrees(of.normal_rad), 1e-7):
            problems.append(f"feature {f['id']}: normal_deg {f['normal_deg']} != "
                            f"{math.degrees(of.normal_rad)}")
    if sorted(ids.values()) != list(range(len(model.features))):
        missing = set(range(len(model.features))) - set(ids.values())
        problems.append("features differ: oracle features not in the result: "
                        + "; ".join(f"{model.features[i].kind} {model.features[i].start}"
                                    f"->{model.features[i].end}" for i in sorted(missing)))
    return ids, problems


def pair_key(ia: int, ib: int, mode: str) -> tuple[int, int, str]:
    return (min(ia, ib), max(ia, ib), mode)


def grip_problems(model: SliceModel, g: Mapping[str, Any], ia: int, ib: int, params: Any,
                  mode: str, where: str) -> list[str]:
    """Validity and recomputed measures (docs/grip-model.md) of one reported grip."""
    prm = OracleParams.of(params)
    fa, fb = model.features[ia], model.features[ib]
    rule = check_grip(model, g, fa, fb, prm, mode)
    out = []
    if rule is not None:
        out.append(f"{where}: grip p={g['p']} q={g['q']} breaks {rule}")
        return out
    m = measures(model, g["p"], g["q"], fa, fb, alpha_rad=prm.alpha_rad, mode=mode)
    want = {
        "theta_deg": math.degrees(m.theta_rad), "phi_deg": math.degrees(m.phi_rad),
        "friction_use": m.friction_use, "mu_required": m.mu_required, "delta": m.delta,
        "width": m.width,
    }
    turn = _printed_turn(g)
    # the planner's axis passes within tol of a vertex contact, not through it, and its
    # phi and friction measures are that axis's: they may differ from those of the line
    # through p and q by the angle 2 tol subtends across the grip (docs/grip-model.md)
    tilt = turn + (2.0 * model.tol / m.width if "reflex" in (fa.kind, fb.kind) else 0.0)
    slack = {
        "theta_deg": math.degrees(turn),
        "phi_deg": math.degrees(tilt),
        "friction_use": tilt / prm.alpha_rad if prm.alpha_rad > 0 else 0.0,
        "mu_required": tilt * (1.0 + m.mu_required**2),
    }
    for key, value in want.items():
        got = g.get(key)
        if got is None:
            out.append(f"{where}: {key} missing")
            continue
        if key == "theta_deg":
            ok = _deg_close(got, value, 1e-6 + slack[key])
        elif key in ("delta", "width"):
            ok = abs(got - value) <= 1e-7 * model.diag
        else:
            ok = math.isclose(got, value, rel_tol=1e-6, abs_tol=1e-6 + slack[key])
        if not ok:
            out.append(f"{where}: {key} reported {got!r}, recomputed {value!r}")
    return out


def _line_meets(model: SliceModel, apex: np.ndarray, d: np.ndarray, ia: int,
                vertex_rel: float = 1e-7) -> np.ndarray | None:
    """Where the line through ``apex`` along ``d`` meets feature ``ia`` (None: it misses);
    a reflex vertex counts as met within ``vertex_rel`` of the diagonal."""
    f = model.features[ia]
    s, e = np.asarray(f.start), np.asarray(f.end)
    n = np.array([-d[1], d[0]])
    if f.kind == "reflex":
        return s if abs(float(n @ (s - apex))) <= vertex_rel * model.diag else None
    den = float(n @ (e - s))
    if abs(den) < 1e-15:
        return None
    lam = float(n @ (apex - s)) / den
    if not -1e-9 <= lam <= 1 + 1e-9:
        return None
    return s + min(max(lam, 0.0), 1.0) * (e - s)


def cone_problems(model: SliceModel, cone: Mapping[str, Any], ia: int, ib: int, params: Any,
                  mode: str, where: str, samples: int = 7) -> list[str]:
    """Every sampled axis of an accessibility cone must give a valid grip on the pair."""
    lo, hi = float(cone["theta_min_deg"]), float(cone["theta_max_deg"])
    if not hi >= lo:
        return [f"{where}: cone range [{lo}, {hi}] is empty"]
    apex = np.asarray(cone["apex"], float)
    for psi in np.linspace(lo, hi, samples):
        d = np.array([math.cos(math.radians(psi)), math.sin(math.radians(psi))])
        p = _line_meets(model, apex, d, ia)
        q = _line_meets(model, apex, d, ib)
        if p is None or q is None:
            return [f"{where}: cone apex {list(apex)} axis at {psi} deg misses a feature"]
        if float((q - p) @ d) <= 0:
            return [f"{where}: cone apex {list(apex)} axis at {psi} deg gives q behind p"]
        rule = check_grip(model, (p, q), model.features[ia], model.features[ib], params, mode)
        if rule is not None:
            return [f"{where}: cone apex {list(apex)} [{lo}, {hi}] deg: axis at {psi} deg "
                    f"(p={list(p)}, q={list(q)}) breaks {rule}"]
    return []


def _axis_valid(model: SliceModel, apex: np.ndarray, psi_deg: float, ia: int, ib: int,
                params: Any, mode: str) -> bool:
    d = np.array([math.cos(math.radians(psi_deg)), math.sin(math.radians(psi_deg))])
    # a step beyond the cone's end turns the line through a vertex contact near the apex
    # by less than the usual slack for meeting it: only a line through it meets it
    p = _line_meets(model, apex, d, ia, vertex_rel=1e-12)
    q = _line_meets(model, apex, d, ib, vertex_rel=1e-12)
    if p is None or q is None or float((q - p) @ d) <= 0:
        return False
    # (the axis is the exact line through the apex, not the one the rounded contacts fix:
    # 1e4 from the origin contacts 0.01 apart fix it only to 1e-9 rad, which moves a jaw
    # path 100 away by more than a 0.001 deg step moves it there)
    rounding = 1e-13 * max(1.0, float(params.max_opening) if math.isfinite(
        float(params.max_opening)) else 1.0)
    # check_grip widens the opening bounds by the contacts' rounding to doubles, which far
    # from the origin is 1e3 times that (a width of 0.01 at x = 1e4 is known to 4e-12):
    # an axis beyond a cone's end must be valid by more than that to show the cone short
    return check_grip(model, (p, q), model.features[ia], model.features[ib], params,
                      mode, opening_slack=rounding - 2.0 * contact_rounding(p, q),
                      direction=d) is None


def cone_not_maximal(model: SliceModel, cone: Mapping[str, Any], ia: int, ib: int,
                     params: Any, mode: str, where: str, step_deg: float = 1e-3,
                     strict: Callable[[], SliceModel] | None = None) -> list[str]:
    """A cone is the whole run of valid axes through its apex: just beyond either end of
    its range (``step_deg`` out) the axis must not be a valid grip.

    With ``strict`` (giving the oracle with the planner's margins, built only when asked)
    an axis beyond must be valid there too: far from its apex a step of 1e-3 deg can move
    a jaw path by less than the oracle's tol into the material, where the planner's
    margin already sees it blocked."""
    apex = np.asarray(cone["apex"], float)
    out = []
    for end, sign in ((float(cone["theta_min_deg"]), -1.0), (float(cone["theta_max_deg"]), 1.0)):
        beyond = end + sign * step_deg
        if _axis_valid(model, apex, beyond, ia, ib, params, mode) and (
                strict is None or _axis_valid(strict(), apex, beyond, ia, ib, params, mode)):
            out.append(f"{where}: cone apex {list(apex)} ends at {end} deg, but the axis "
                       f"{step_deg} deg beyond is valid: the range is not the whole run")
    return out


def _only_by_slack(model: SliceModel, strict: SliceModel, witness: Any, prm: OracleParams,
                   mode: str) -> bool:
    """Whether the oracle's grip is valid only by its slacks, which are wider than the
    planner's (docs/grip-model.md):
    - its force lies outside a contact's friction cone (past ``alpha``, beyond a reflex
      contact's fan) by more than rounding: the planner's friction arcs are exact;
    - a contact lies inside a corner's stay-out disk by more than rounding: the planner's
      disks shrink by 1e-13 of the diagonal (or the coordinates' rounding), the oracle's
      by ``tol`` (1e-9 of it);
    - a jaw path runs inside the material, deeper than the planner's rounding margin
      (1e-3 tol) but within the ``tol`` the oracle erodes it by."""
    if math.atan(witness.m.mu_required) > prm.alpha_rad + 1e-12:
        return True
    p, q = np.asarray(witness.p, float), np.asarray(witness.q, float)
    if prm.epsilon > 0 and len(model.corners):
        for x in (p, q):
            gap = float(np.min(np.linalg.norm(model.corners - x, axis=1)))
            if gap < prm.epsilon - 1e-12 * model.diag:
                return True
    d = (q - p) / float(np.linalg.norm(q - p))
    far = 4.0 * model.diag + float(np.linalg.norm(p - model.vertices[0]))
    paths = ([LineString([p, p - far * d]), LineString([q, q + far * d])]
             if mode == "squeeze" else [LineString([p, q])])
    return any(strict.eroded.intersects(path) for path in paths)


def strict_model(model: SliceModel) -> SliceModel:
    """The oracle with a thousandth of its length slack: the planner's margins."""
    tol = 1e-3 * model.tol
    return replace(model, tol=tol, eroded=prep(model.geometry.buffer(-tol, quad_segs=4)))


class _StrictSearch:
    """The oracle with a thousandth of its length slack (the planner's margins), built for
    one result only when a pair asks for it, and its searches, once per mode."""

    def __init__(self, model: SliceModel, params: Any) -> None:
        self._base, self._params = model, params
        self._truths: dict[str, dict[tuple[int, int], PairTruth]] = {}
        self._narrowed: dict[str, dict[tuple[int, int], PairTruth]] = {}
        self.band = opening_band(model, params)

    @functools.cached_property
    def model(self) -> SliceModel:
        return strict_model(self._base)

    def truth(self, mode: str, key: tuple[int, int]) -> PairTruth | None:
        if mode not in self._truths:
            self._truths[mode] = search(self.model, self._params, mode)
        return self._truths[mode].get(key)

    def narrowed_truth(self, mode: str, key: tuple[int, int]) -> PairTruth | None:
        """The search with the planner's margins and the opening bounds pulled in by
        ``band``: every grip it finds is valid for the planner, whatever the rounding."""
        if mode not in self._narrowed:
            prm = OracleParams.of(self._params)
            narrow = replace(prm, min_opening=prm.min_opening + self.band,
                             max_opening=prm.max_opening - self.band)
            self._narrowed[mode] = search(self.model, narrow, mode)
        return self._narrowed[mode].get(key)


def opening_band(model: SliceModel, params: Any) -> float:
    """How far the oracle's widths can pass the planner's opening slack by rounding alone.

    The oracle finds contacts in absolute coordinates, so a width is known to a few ulps
    of the coordinates: 4.5e-12 at 1e4, more than the planner's slack of 1e-12 of the
    bound. Where a pair's valid axes form a thin band at an opening bound (parallel faces
    exactly ``max_opening`` apart), that difference alone can move its delta optimum far
    along the faces. 0 where the coordinates are small enough."""
    bound = float(OracleParams.of(params).max_opening)
    # every contact lies within the vertices' bounds, so rounds at most as they do
    rounding = contact_rounding(model.vertices, model.vertices)
    return max(0.0, 4.0 * rounding - 1e-12 * max(1.0, bound if math.isfinite(bound) else 1.0))


def _optimality(model: SliceModel, truth: PairTruth, grips: Sequence[Mapping[str, Any]],
                where: str, prm: OracleParams, mode: str, key: tuple[int, int],
                strict: _StrictSearch) -> list[str]:
    """Whether the pair's grips reach the oracle's optima. Far from the origin a complaint
    stands only if the search with the opening bounds pulled in by the oracle's rounding
    (``opening_band``) makes it too: a grip only it finds lies where the two sides' widths
    differ by their rounding."""
    out = _optima_reached(model, truth, grips, where, prm, mode, key, strict)
    if not out or strict.band <= 0:
        return out
    narrowed = strict.narrowed_truth(mode, key)
    if narrowed is None:
        return []
    return _optima_reached(model, narrowed, grips, where, prm, mode, key, None)


def _optima_reached(model: SliceModel, truth: PairTruth, grips: Sequence[Mapping[str, Any]],
                    where: str, prm: OracleParams, mode: str, key: tuple[int, int],
                    strict: _StrictSearch | None) -> list[str]:
    """``_optimality`` against one truth; ``strict`` None: the truth is the strict one."""
    out = []
    diag = model.diag
    # a pair whose grips all lie in the band the oracle's slacks add may have none in the
    # planner's narrower one (a grip it reports is still checked for validity): when both
    # optima lie there, the search is run again with the planner's margins, and only a
    # grip it finds beyond that band counts (elsewhere the phi and delta slacks below
    # cover an optimum in the band)
    def in_band(t: PairTruth | None) -> bool:
        return t is None or all(w is None or _only_by_slack(model, strict.model, w, prm, mode)
                                for w in (t.best_phi, t.best_delta))

    if not grips and strict is not None and in_band(truth):
        found = strict.truth(mode, key)
        if in_band(found):
            return out
        assert found is not None
        truth = found
    if truth.best_phi is not None and not grips:
        return [f"{where}: no grip, but the oracle finds p={list(truth.best_phi.p)} "
                f"q={list(truth.best_phi.q)} (phi {math.degrees(truth.best_phi.m.phi_rad)} deg)"]
    if not grips or truth.best_phi is None or truth.best_delta is None:
        return out
    phis = [math.radians(g["phi_deg"]) for g in grips]
    deltas = [g["delta"] for g in grips]
    o_phi, o_delta = truth.best_phi.m, truth.best_delta.m
    fric = [g for g in grips if g["objective"] in ("friction", "both")]
    torq = [g for g in grips if g["objective"] in ("torque", "both")]
    if len(fric) != 1 or len(torq) != 1:
        out.append(f"{where}: objectives {[g['objective'] for g in grips]}")
        return out
    gp, gd = fric[0], torq[0]
    phi_slack = _phi_slack(model, gp["width"], o_phi.width)
    if math.radians(gp["phi_deg"]) > o_phi.phi_rad + phi_slack:
        out.append(f"{where}: best phi {gp['phi_deg']} deg > oracle "
                   f"{math.degrees(o_phi.phi_rad)} deg at p={list(truth.best_phi.p)} "
                   f"q={list(truth.best_phi.q)}")
    elif (o_phi.phi_rad <= TIE_PHI_RAD and math.radians(gp["phi_deg"]) <= TIE_PHI_RAD
          and gp["delta"] > o_phi.delta + DELTA_TOL_REL * diag):
        out.append(f"{where}: best-phi grip ties phi but delta {gp['delta']} > oracle "
                   f"{o_phi.delta} at p={list(truth.best_phi.p)} q={list(truth.best_phi.q)}")
    delta_slack = _delta_slack(model, gd, o_delta.width)
    if gd["delta"] > o_delta.delta + delta_slack:
        out.append(f"{where}: best delta {gd['delta']} > oracle {o_delta.delta} at "
                   f"p={list(truth.best_delta.p)} q={list(truth.best_delta.q)}")
    elif (o_delta.delta <= TIE_DELTA_REL * diag and gd["delta"] <= TIE_DELTA_REL * diag
          and math.radians(gd["phi_deg"]) > o_delta.phi_rad + PHI_TOL_RAD):
        out.append(f"{where}: best-delta grip ties delta but phi {gd['phi_deg']} deg > oracle "
                   f"{math.degrees(o_delta.phi_rad)} deg at p={list(truth.best_delta.p)} "
                   f"q={list(truth.best_delta.q)}")
    if min(phis) > o_phi.phi_rad + phi_slack or min(deltas) > o_delta.delta + delta_slack:
        out.append(f"{where}: pair optimum worse than the oracle's")
    # Ignoring accessibility can only help; if that helps, the reported grip is perturbed.
    if truth.free_phi is not None and not gp["perturbed"]:
        f_phi, f_delta = truth.free_phi
        g_phi = math.radians(gp["phi_deg"])
        if f_phi < g_phi - _phi_slack(model, gp["width"]) or (
                f_phi <= TIE_PHI_RAD and g_phi <= TIE_PHI_RAD
                and f_delta < gp["delta"] - DELTA_TOL_REL * diag):
            out.append(f"{where}: best-phi grip not flagged perturbed, but an inaccessible "
                       f"grip has phi {math.degrees(f_phi)} deg, delta {f_delta}")
    if truth.free_delta is not None and not gd["perturbed"]:
        f_delta, f_phi = truth.free_delta
        if f_delta < gd["delta"] - _delta_slack(model, gd) or (
                f_delta <= TIE_DELTA_REL * diag and gd["delta"] <= TIE_DELTA_REL * diag
                and f_phi < math.radians(gd["phi_deg"]) - PHI_TOL_RAD):
            out.append(f"{where}: best-delta grip not flagged perturbed, but an inaccessible "
                       f"grip has delta {f_delta}, phi {math.degrees(f_phi)} deg")
    return out


def _ranking(doc: Mapping[str, Any], params: Any, tol: float) -> list[str]:
    out = []
    grips = doc["grips"]
    if [g["rank"] for g in grips] != list(range(1, len(grips) + 1)):
        out.append(f"ranks {[g['rank'] for g in grips]} are not 1..n")
    key = "friction_use" if params.rank_by == "friction" else "delta"
    values = [g[key] for g in grips]
    # measures within their rounding tie (docs/grip-model.md): friction use in steps of
    # 1e-12, delta in steps of the touching slack, so a tie can go either way by less
    step = 1e-12 if key == "friction_use" else max(tol, 1e-12)
    if any(b < a - step * (1.0 + 1e-6) for a, b in zip(values, values[1:], strict=False)):
        out.append(f"ranked list not sorted by {key}: {values}")
    if doc["counts"]["grips"] != len(grips) or doc["grippable"] != bool(grips):
        out.append("counts.grips / grippable disagree with the ranked list")
    eps = params.epsilon

    def near(g: Mapping[str, Any], h: Mapping[str, Any], margin: float) -> bool:
        gp, gq, hp, hq = (np.asarray(x, float) for x in (g["p"], g["q"], h["p"], h["q"]))
        same = max(np.linalg.norm(gp - hp), np.linalg.norm(gq - hq))
        swap = max(np.linalg.norm(gp - hq), np.linalg.norm(gq - hp))
        return bool(min(same, swap) <= eps + margin)

    for i, g in enumerate(grips):
        for h in grips[:i]:
            if eps > 0 and near(g, h, -1e-9 * max(1.0, eps)):
                out.append(f"rank {g['rank']} is within epsilon of rank {h['rank']}")
    def key(g: Mapping[str, Any]) -> tuple[Any, ...]:
        return (tuple(g["features"]), tuple(g["p"]), tuple(g["q"]), g["mode"])

    ranked = {key(g): g["rank"] for g in grips}
    for pr in doc["pairs"]:
        for g in pr["grips"]:
            r = ranked.get(key(g))
            if g["rank"] != r:
                out.append(f"pair grip p={g['p']} q={g['q']} rank {g['rank']} but ranked {r}")
            if g["rank"] is None and not any(near(g, h, 1e-9 * max(1.0, eps)) for h in grips):
                out.append(f"pair grip p={g['p']} q={g['q']} dropped but not near a ranked one")
    return out


def _on_friction_boundary(model: SliceModel, ia: int, ib: int, params: Any) -> bool:
    """The pair's ``|beta|`` lies within rounding of the friction test's bound (with its
    slack): both answers are right, and the two sides compute beta differently."""
    fa, fb = model.features[ia], model.features[ib]
    alpha = OracleParams.of(params).alpha_rad
    beta, _ = pair_angles(fa, fb, alpha)
    bound = fa.half_angle(alpha) + fb.half_angle(alpha) + ANG_TOL
    return abs(abs(beta) - bound) <= 1e-12


def disagreements(model: SliceModel, doc: Mapping[str, Any], params: Any,
                  truths: dict[str, dict[tuple[int, int], PairTruth]] | None = None
                  ) -> list[str]:
    """Every disagreement between a plan result and the oracle (empty: they agree)."""
    modes = ["squeeze", "expand"] if params.mode == "both" else [params.mode]
    if truths is None:
        truths = {m: search(model, params, m) for m in modes}
    ids, out = index_features(model, doc)
    if out:
        return out
    strict = _StrictSearch(model, params)

    n = len(model.features)
    com = np.asarray(doc["slice"]["com"], float)
    if np.linalg.norm(com - model.com) > 1e-9 * model.diag:
        out.append(f"com {list(com)} != oracle {list(model.com)}")
    if model.geometry.boundary.distance(Point(model.com)) > 1e-6 * model.diag:
        inside = bool(model.geometry.contains(Point(model.com)))
        if doc["slice"]["com_in_material"] != inside:
            out.append(f"com_in_material {doc['slice']['com_in_material']} != {inside}")
    corners = np.asarray(doc["corners"], float).reshape(-1, 2)
    if len(corners) != len(model.corners) or any(
            np.min(np.linalg.norm(model.corners - c, axis=1)) > 1e-9 * model.diag
            for c in corners):
        out.append(f"corners {corners.tolist()} != oracle {model.corners.tolist()}")
    seen = set()
    listed_on_boundary = 0
    for pr in doc["pairs"]:
        mode = pr.get("mode", params.mode)
        ia, ib = ids[pr["features"][0]], ids[pr["features"][1]]
        key = pair_key(ia, ib, mode)
        fa, fb = model.features[ia], model.features[ib]
        where = (f"{mode} pair {fa.kind} {fa.start}->{fa.end} / {fb.kind} {fb.start}->{fb.end}")
        if key in seen:
            out.append(f"{where}: listed twice")
        seen.add(key)
        truth = truths.get(mode, {}).get(key[:2])
        if _on_friction_boundary(model, ia, ib, params):
            listed_on_boundary += 1
            if truth is None:
                continue
        if truth is None:
            out.append(f"{where}: listed, but it fails the friction test")
            continue
        beta, gamma = pair_angles(fa, fb, OracleParams.of(params).alpha_rad)
        # beta = +-180 deg is one angle, but gamma, its share, then has two values
        share = gamma / beta if beta else 0.0
        gammas = [math.degrees(gamma) + turn * 360.0 * share for turn in (0, -1, 1)]
        if not abs(abs(math.degrees(beta)) - 180.0) <= 1e-6:
            gammas = gammas[:1]
        if not (_deg_close(pr["beta_deg"], math.degrees(beta))
                and any(_deg_close(pr["gamma_deg"], g) for g in gammas)):
            out.append(f"{where}: beta/gamma {pr['beta_deg']}/{pr['gamma_deg']} != "
                       f"{math.degrees(beta)}/{math.degrees(gamma)}")
        for g in pr["grips"]:
            if [ids[x] for x in g["features"]] != [ia, ib] or g["mode"] != mode:
                out.append(f"{where}: grip features/mode {g['features']} {g['mode']}")
            out += grip_problems(model, g, ia, ib, params, mode, where)
        if bool(pr["grips"]) == (pr["reason"] is not None):
            out.append(f"{where}: grips {len(pr['grips'])} with reason {pr['reason']!r}")
        out += _optimality(model, truth, pr["grips"], where, OracleParams.of(params), mode,
                           key[:2], strict)
        for cone in pr["cones"]:
            out += cone_problems(model, cone, ia, ib, params, mode, where)
            out += cone_not_maximal(model, cone, ia, ib, params, mode, where,
                                    strict=lambda: strict.model)
    if len(modes) == 1:
        off_boundary = [k for k in truths[modes[0]]
                        if not _on_friction_boundary(model, k[0], k[1], params)]
        want_ok = len(off_boundary) + listed_on_boundary
        counts = doc["counts"]
        if counts["pairs_total"] != n * (n - 1) // 2 or counts["pairs_friction_ok"] != want_ok:
            out.append(f"counts {counts} != pairs_total {n * (n - 1) // 2}, "
                       f"pairs_friction_ok {want_ok}")
    for mode in modes:
        for (ia, ib) in truths[mode]:
            if _on_friction_boundary(model, ia, ib, params):
                continue
            if pair_key(ia, ib, mode) not in seen:
                fa, fb = model.features[ia], model.features[ib]
                out.append(f"{mode} pair {fa.kind} {fa.start}->{fa.end} / {fb.kind} "
                           f"{fb.start}->{fb.end} passes the friction test but is not listed")
    return out + _ranking(doc, params, model.tol)
