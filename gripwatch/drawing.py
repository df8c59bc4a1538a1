"""What a picture of one plan shows, in plane coordinates: shared by the rerun log and the SVG.

Pure functions over a plan result (docs/result-format.md). Both the viewer and the static
picture are built from :func:`plan_drawing`, so they always agree on which grips are shown,
their colours, their labels and the size of every cone and jaw.

Sizes are fractions of the slice's bounding-box diagonal (``scale``), so a 1 mm part and a
1 m part look alike:

- jaw arrows are ``JAW_FRACTION * scale`` long (squeeze: from outside onto each contact;
  expand: from inside the opening onto each contact, at most 45 % of the width);
- friction cones are ``CONE_FRACTION * scale`` long, opened ``half_angle_deg`` either side
  of the contact feature's inward normal;
- an accessibility cone is drawn as the double fan of axis lines through its apex, each
  line ``max(width / 2, ACCESS_FRACTION * scale)`` long on either side.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import chain
from typing import Any

import numpy as np
import numpy.typing as npt

from gripwatch.errors import GripwatchError
from gripwatch.numbers import tidy

__all__ = [
    "ACCESS_FRACTION",
    "LABEL_FRACTION",
    "CONE_FRACTION",
    "JAW_FRACTION",
    "PALETTE",
    "GripDrawing",
    "PlanDrawing",
    "ResultFormatError",
    "grip_label",
    "part_from_plane",
    "plan_drawing",
    "rank_color",
    "HOLE_RGB",
]

JAW_FRACTION = 0.12
CONE_FRACTION = 0.08
ACCESS_FRACTION = 0.10
LABEL_FRACTION = 0.06
_ARC_STEPS = 16  # segments per cone arc: smooth at any zoom, cheap for five grips

# Rank 1 first. Red (com, errors), grey (slice) and cyan (holes) are not grip colours.
HOLE_RGB = (23, 190, 207)
PALETTE: tuple[tuple[int, int, int], ...] = (
    (44, 160, 44),  # green
    (31, 119, 180),  # blue
    (255, 127, 14),  # orange
    (148, 103, 189),  # purple
    (140, 86, 75),  # brown
    (227, 119, 194),  # pink
    (188, 189, 34),  # olive
)

Points2D = npt.NDArray[np.float64]  # (n, 2) float, plane coordinates


class ResultFormatError(GripwatchError, ValueError):
    """A plan result (or mesh) that does not follow docs/result-format.md.

    Attributes
    ----------
    what : str
        The key or argument at fault, e.g. ``grips[2].features``.
    problem : str
        What is wrong with it.
    """

    def __init__(self, what: str, problem: str) -> None:
        self.what = what
        self.problem = problem
        super().__init__(f"plan result {what}: {problem}")


@dataclass(frozen=True, slots=True)
class GripDrawing:
    """One shown grip: its contacts, jaws, friction cones and accessibility cones."""

    rank: int
    p: Points2D  # (2,) contact on feature a
    q: Points2D  # (2,) contact on feature b
    color: tuple[int, int, int]
    label: str
    label_xy: Points2D  # (2,) where the label goes: beyond a jaw, off the slice
    label_dir: Points2D  # (2,) unit vector pointing away from the part there
    jaw_origins: Points2D  # (2, 2) arrow tails, jaw at p then jaw at q
    jaw_vectors: Points2D  # (2, 2) arrow vectors, tips on the contacts
    friction_cones: tuple[Points2D, Points2D]  # closed outlines at p and at q
    access_cones: tuple[Points2D, ...]  # closed outlines (perturbed grips only)
    perturbed: bool


@dataclass(frozen=True, slots=True)
class PlanDrawing:
    """Everything a picture of one plan shows, in plane coordinates."""

    outers: tuple[Points2D, ...]  # closed rings (first point repeated), CCW
    holes: tuple[Points2D, ...]  # closed rings, CW
    com: Points2D  # (2,)
    shown: tuple[GripDrawing, ...]  # the top N grips, rank order
    grips_total: int
    scale: float  # slice bounding-box diagonal (1.0 if degenerate)
    bounds: tuple[float, float, float, float]  # min x, min y, max x, max y


def rank_color(rank: int) -> tuple[int, int, int]:
    """RGB colour of a grip by its rank (1-based; the palette repeats after 7)."""
    return PALETTE[(max(rank, 1) - 1) % len(PALETTE)]


def grip_label(grip: Mapping[str, Any], *, units: str = "", what: str = "grip") -> str:
    """``#1 μ=0.268 δ=1.5 mm``: rank, the friction coefficient it needs, com distance."""
    unit = f" {units}" if units else ""
    mu = _num(grip, "mu_required", what)
    delta = _num(grip, "delta", what)
    width = abs(float(grip.get("width") or 0.0))
    mu, delta = tidy(mu), tidy(delta, width)
    return f"#{grip.get('rank')} μ={mu:.3g} δ={delta:.3g}{unit}"


def _vec(value: Any, n: int, what: str) -> Points2D:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ResultFormatError(what, f"expected {n} numbers, got {value!r}") from exc
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ResultFormatError(what, f"expected {n} finite numbers, got {value!r}")
    return arr


def _num(obj: Mapping[str, Any], key: str, what: str) -> float:
    value = obj.get(key) if isinstance(obj, Mapping) else None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ResultFormatError(f"{what}.{key}", f"expected a finite number, got {value!r}")
    return float(value)


def part_from_plane(result: Mapping[str, Any]) -> npt.NDArray[np.float64]:
    """The slice's 4x4 plane-to-part matrix; identity for 2D parts (``part_from_plane`` null).

    Raises
    ------
    ResultFormatError
        if the matrix is not 4x4 finite with last row ``[0, 0, 0, 1]``.
    """
    raw = result.get("slice", {}).get("part_from_plane")
    if raw is None:
        return np.eye(4)
    try:
        m = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ResultFormatError("slice.part_from_plane", "expected a 4x4 matrix") from exc
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise ResultFormatError("slice.part_from_plane", f"expected 4x4 finite, got {raw!r}")
    if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0]):
        raise ResultFormatError("slice.part_from_plane", f"last row must be 0 0 0 1, got {m[3]}")
    return m


def _points(points: Any) -> Points2D:
    """A ring's points as an (n, 2) array; (0,) when they are not pairs of numbers.

    The JSON's list of [x, y] lists is flattened through ``fromiter``, twice as fast as
    ``asarray`` on a large slice; anything else takes the general way."""
    if isinstance(points, list) and points:
        try:
            pairs = set(map(len, points)) == {2}  # every point two numbers, or none flattened
            if pairs:
                flat = np.fromiter(chain.from_iterable(points), np.float64, count=2 * len(points))
                return flat.reshape(-1, 2)
        except (TypeError, ValueError):
            return np.zeros(0)
    try:
        return np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        return np.zeros(0)


def _rings(result: Mapping[str, Any]) -> tuple[list[Points2D], list[Points2D]]:
    outers: list[Points2D] = []
    holes: list[Points2D] = []
    for i, ring in enumerate(result.get("slice", {}).get("rings", [])):
        what = f"slice.rings[{i}]"
        pts = _points(ring.get("points", []))
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3 or not np.all(np.isfinite(pts)):
            raise ResultFormatError(what, "points must be at least 3 finite [x, y] pairs")
        if not np.array_equal(pts[0], pts[-1]):
            pts = np.vstack([pts, pts[:1]])
        kind = ring.get("kind")
        if kind == "outer":
            outers.append(pts)
        elif kind == "hole":
            holes.append(pts)
        else:
            raise ResultFormatError(f"{what}.kind", f"expected 'outer' or 'hole', got {kind!r}")
    return outers, holes


def _unit(angle_rad: float | npt.NDArray[np.float64]) -> Points2D:
    return np.stack([np.cos(angle_rad), np.sin(angle_rad)], axis=-1)


def _fan(apex: Points2D, lo_rad: float, hi_rad: float, length: float) -> Points2D:
    """Closed outline apex -> arc from lo to hi at ``length`` -> apex, shape (k, 2)."""
    arc = apex + length * _unit(np.linspace(lo_rad, hi_rad, _ARC_STEPS + 1))
    return np.vstack([apex, arc, apex])


def _friction_cone(feature: Mapping[str, Any], apex: Points2D, length: float) -> Points2D:
    what = f"features[{feature.get('id')!r}]"
    normal = math.radians(_num(feature, "normal_deg", what))
    half = math.radians(min(_num(feature, "half_angle_deg", what), 179.0))
    return _fan(apex, normal - half, normal + half, length)


def _access_cones(
    grip: Mapping[str, Any],
    pairs: Sequence[Mapping[str, Any]],
    length: float,
    drawn: set[int],
) -> tuple[Points2D, ...]:
    """Double fans for the cones of the pair this grip came from (matched by its rank).

    A pair's cones are drawn once, with its best-ranked shown grip (``drawn`` holds the
    indices of pairs already drawn and is updated).
    """
    out: list[Points2D] = []
    for j, pair in enumerate(pairs):
        if j in drawn or not any(g.get("rank") == grip["rank"] for g in pair.get("grips", [])):
            continue
        drawn.add(j)
        for k, cone in enumerate(pair.get("cones") or []):
            what = f"pairs[{j}].cones[{k}]"
            apex = _vec(cone.get("apex"), 2, f"{what}.apex")
            lo_deg = _num(cone, "theta_min_deg", what)
            hi_deg = _num(cone, "theta_max_deg", what)
            if lo_deg > hi_deg:
                raise ResultFormatError(what, f"theta_min_deg {lo_deg} > theta_max_deg {hi_deg}")
            lo, hi = math.radians(lo_deg), math.radians(hi_deg)
            # An axis line runs both ways through the apex: draw the fan and its mirror.
            out.append(
                np.vstack(
                    [_fan(apex, lo, hi, length), _fan(apex, lo + math.pi, hi + math.pi, length)]
                )
            )
    return tuple(out)


def _jaws(p: Points2D, q: Points2D, mode: str, scale: float) -> tuple[Points2D, Points2D]:
    width = float(np.linalg.norm(q - p))
    d = (q - p) / width if width > 0 else np.array([1.0, 0.0])
    length = JAW_FRACTION * scale
    if mode == "expand":
        # Jaws open inside the slot: they travel outward from between the contacts.
        length = min(length, 0.45 * width) if width > 0 else length
        vectors = np.array([-length * d, length * d])
    else:
        vectors = np.array([length * d, -length * d])
    tips = np.array([p, q])
    return tips - vectors, vectors


def _label_at(
    rank: int, origins: Points2D, vectors: Points2D, scale: float
) -> tuple[Points2D, Points2D]:
    """(position, outward unit vector) of a grip's label.

    Beyond the q jaw for odd ranks, the p jaw for even ones, staggered outward by rank:
    neighbouring grips then put their labels on different sides and heights, which keeps
    the labels of parallel grips apart (the viewer does not move overlapping labels).
    """
    k = 1 if rank % 2 else 0
    v = vectors[k]
    n = float(np.linalg.norm(v))
    out = -v / n if n > 0 else np.array([0.0, 1.0])
    return origins[k] + out * (LABEL_FRACTION * scale) * (1 + (rank - 1) // 2), out


def _bounds(outers: Sequence[Points2D], com: Points2D) -> tuple[float, float, float, float]:
    pts = np.vstack([*outers, com[None, :]]) if outers else com[None, :]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _grip_drawing(
    grip: Mapping[str, Any],
    what: str,
    *,
    features: Mapping[str, Mapping[str, Any]],
    pairs: Sequence[Mapping[str, Any]],
    drawn: set[int],
    scale: float,
    units: str,
) -> GripDrawing:
    """One shown grip; ``drawn`` collects the pairs whose accessibility cones are drawn."""
    p = _vec(grip.get("p"), 2, f"{what}.p")
    q = _vec(grip.get("q"), 2, f"{what}.q")
    ids = list(grip.get("features", []))
    if len(ids) != 2 or any(fid not in features for fid in ids):
        raise ResultFormatError(f"{what}.features", f"expected two feature ids, got {ids!r}")
    rank = grip.get("rank")
    if isinstance(rank, bool) or not isinstance(rank, int) or rank < 1:
        raise ResultFormatError(f"{what}.rank", f"expected a whole number >= 1, got {rank!r}")
    origins, vectors = _jaws(p, q, str(grip.get("mode", "squeeze")), scale)
    label_xy, label_dir = _label_at(rank, origins, vectors, scale)
    cone_len = CONE_FRACTION * scale
    perturbed = bool(grip.get("perturbed", False))
    access_len = max(0.5 * float(np.linalg.norm(q - p)), ACCESS_FRACTION * scale)
    return GripDrawing(
        rank=rank,
        p=p,
        q=q,
        color=rank_color(rank),
        label=grip_label(grip, units=units, what=what),
        label_xy=label_xy,
        label_dir=label_dir,
        jaw_origins=origins,
        jaw_vectors=vectors,
        friction_cones=(
            _friction_cone(features[ids[0]], p, cone_len),
            _friction_cone(features[ids[1]], q, cone_len),
        ),
        access_cones=_access_cones(grip, pairs, access_len, drawn) if perturbed else (),
        perturbed=perturbed,
    )


def plan_drawing(result: Mapping[str, Any], *, top_n: int = 5) -> PlanDrawing:
    """Build the picture of one plan: slice rings, com and the top ``top_n`` grips.

    Parameters
    ----------
    result : a plan result (docs/result-format.md); it is only read, never changed.
    top_n : how many of the ranked grips to draw (>= 0); the rest stay in the data.

    Returns
    -------
    PlanDrawing
        in plane coordinates (the result's ``units``).

    Raises
    ------
    ResultFormatError
        naming the key when the result does not follow the format (e.g. a grip whose
        feature id is not in ``features``, a non-finite coordinate).
    """
    if isinstance(top_n, bool) or not isinstance(top_n, int) or top_n < 0:
        raise ResultFormatError("top_n", f"expected a whole number >= 0, got {top_n!r}")
    outers, holes = _rings(result)
    com = _vec(result.get("slice", {}).get("com"), 2, "slice.com")
    bounds = _bounds(outers, com)
    diag = math.hypot(bounds[2] - bounds[0], bounds[3] - bounds[1])
    scale = diag if diag > 0 else 1.0
    grips = list(result.get("grips", []))
    needed = {
        fid for g in grips[:top_n] for fid in (g.get("features") or []) if isinstance(fid, str)
    }
    # Only the shown grips' features: a large slice has tens of thousands of them, and
    # ``f["id"]`` takes half the time of ``f.get("id")``: the tolerant way only if needed
    all_features = result.get("features", [])
    try:
        features = {f["id"]: f for f in all_features if f["id"] in needed}
    except (KeyError, TypeError):  # a feature without an id is named below, if shown
        features = {f["id"]: f for f in all_features if f.get("id") in needed}
    pairs = list(result.get("pairs", []))
    shown: list[GripDrawing] = []
    drawn: set[int] = set()
    for i, grip in enumerate(grips[:top_n]):
        shown.append(
            _grip_drawing(
                grip,
                f"grips[{i}]",
                features=features,
                pairs=pairs,
                drawn=drawn,
                scale=scale,
                units=str(result.get("units", "")),
            )
        )
    return PlanDrawing(
        outers=tuple(outers),
        holes=tuple(holes),
        com=com,
        shown=tuple(shown),
        grips_total=len(grips),
        scale=scale,
        bounds=bounds,
    )
