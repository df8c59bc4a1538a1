"""Screw-thread sections for the property tests (a hypothesis strategy).

A bolt cut along its axis is two zigzag flanks around a core; a nut's bore is the same
profile as a hole in a block. Their roots and crests stand one pitch apart along each
flank, so the segment between two of them runs through a tooth or across a groove, and
an opening equal to that distance (or a hair less) puts the opening bound exactly on two
vertices. Both found planner faults: an expand path through a tooth between two roots,
and a squeeze between two crests just wider than the opening.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from oracle_more_shapes import _usable
from oracle_shapes import Case
from shapely import affinity
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry

__all__ = ["thread_cases"]


def _flank(x_root: float, x_crest: float, pitch: float, n: int,
           lead: float) -> list[tuple[float, float]]:
    """Root, crest, root, ... up one flank from y = 0; ``lead`` moves each crest along the
    axis by that fraction of a pitch (an asymmetric, buttress-like tooth)."""
    pts: list[tuple[float, float]] = []
    for i in range(n):
        pts.append((x_root, i * pitch))
        pts.append((x_crest, (i + 0.5 + lead) * pitch))
    pts.append((x_root, n * pitch))
    return pts


@st.composite
def _thread(draw: st.DrawFn) -> tuple[BaseGeometry, float]:
    n = draw(st.integers(2, 5))
    pitch = draw(st.sampled_from([0.5, 1.0, 1.25]))
    depth = draw(st.sampled_from([0.25, 0.4, 0.6])) * pitch
    lead = draw(st.sampled_from([0.0, 0.0, 0.1, -0.2]))
    core = draw(st.sampled_from([0.5, 1.0, 2.0]))
    bore = draw(st.booleans())
    crest = core - depth if bore else core + depth
    right = _flank(core, crest, pitch, n, lead)
    left_lead = -lead if draw(st.booleans()) else lead
    left = [(-x, y) for x, y in _flank(core, crest, pitch, n, left_lead)]
    if draw(st.booleans()):  # half a pitch out of phase, as a helix's section is
        left = [(x, min(y + 0.5 * pitch, n * pitch)) for x, y in left]
    profile = Polygon(right + left[::-1]).buffer(0)
    assume(profile.geom_type == "Polygon" and profile.is_valid)
    if bore:
        wall = draw(st.sampled_from([0.5, 1.0]))
        block = box(-core - 2 * depth - wall, -0.5, core + 2 * depth + 1.0, n * pitch + 0.5)
        geom = block.difference(profile)
    else:
        geom = profile
    assume(geom.geom_type == "Polygon" and geom.is_valid)
    if draw(st.booleans()):
        angle = draw(st.sampled_from([0.0, 90.0, draw(st.floats(0, 180))]))
        geom = affinity.rotate(geom, angle, origin=(0, 0))
    scale = draw(st.sampled_from([1.0, 1.0, 7.3, 0.013]))
    geom = affinity.scale(geom, scale, scale, origin=(0, 0))
    geom = affinity.translate(geom, draw(st.sampled_from([0.0, 3.7, -123.4])),
                              draw(st.sampled_from([0.0, 55.5])))
    assume(_usable(geom, 40))
    return geom, scale


@st.composite
def thread_cases(draw: st.DrawFn) -> Case:
    """A thread section with an opening through two of its vertices, expand mode weighted up."""
    geom, scale = draw(_thread())
    rings = [geom.exterior, *geom.interiors]
    coords = np.concatenate([np.asarray(r.coords)[:-1] for r in rings])
    i = draw(st.integers(0, len(coords) - 1))
    # two roots or two crests of one flank most often: a tooth or a groove between them
    if draw(st.booleans()):
        j = (i + draw(st.sampled_from([2, 2, 2, -2, 4]))) % len(coords)
    else:
        j = draw(st.integers(0, len(coords) - 1))
    dist = float(np.hypot(*(coords[i] - coords[j])))
    assume(dist > 0)
    minx, miny, maxx, maxy = geom.bounds
    com = None if draw(st.booleans()) else (
        minx + draw(st.sampled_from([0.5, draw(st.floats(0, 1))])) * (maxx - minx),
        miny + draw(st.sampled_from([0.5, draw(st.floats(0, 1))])) * (maxy - miny))
    shave = draw(st.sampled_from([0.0, 0.0, 1e-10, 1e-9, 1e-8]))
    max_opening = draw(st.sampled_from([dist * (1 - shave), 100.0 * scale]))
    params = {"mu": draw(st.sampled_from([0.0, 0.1, 0.3, 0.6, 1.0, 2.0])),
              "epsilon": draw(st.sampled_from([0.0, 0.05, 0.25])) * scale,
              "max_opening": max_opening,
              "min_opening": draw(st.sampled_from([0.0, 0.0, 0.3 * dist])),
              "corner_angle_deg": draw(st.sampled_from([0.0, 20.0, 45.0, 90.0, 120.0])),
              "mode": draw(st.sampled_from(["expand", "expand", "both", "squeeze"])),
              "rank_by": draw(st.sampled_from(["friction", "torque"]))}
    assume(params["min_opening"] <= params["max_opening"])
    return Case(geom, com, params)
