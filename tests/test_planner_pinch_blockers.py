"""The blockers of jaw paths where rings of one polygon touch (``planner.pinch_blockers``):
an edge split at a hole's corner on its middle, the material there shared out among the
vertices, and the certificate's runs stopped there."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from planner.pinch_blockers import pinch_groups, pinch_layout, shared_wedges
from planner.plan_context import _next_edge
from planner.slice_model import build_slice_model

SQUARE = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
# a triangular hole whose corner X = (5, 0) touches the middle of the bottom edge
TRI = Polygon(SQUARE, [[(5.0, 0.0), (8.0, 4.0), (2.0, 4.0)]])


def test_blockers_split_the_edge_at_the_pinch_and_share_its_material() -> None:
    model = build_slice_model(TRI, com=None, corner_angle_rad=0.0, collinear_tol=1e-9)
    b = pinch_layout(model, _next_edge(model), 1e-9 * model.diag).blockers
    # the bottom edge (0) ends at X, and a piece of it (id 0) runs on from X
    assert b.edge_end[0].tolist() == [5.0, 0.0]
    assert b.edge_start[7].tolist() == [5.0, 0.0] and b.edge_end[7].tolist() == [10.0, 0.0]
    assert b.edge_id is not None and b.edge_id.tolist() == [0, 1, 2, 3, 4, 5, 6, 0]
    # the material at X is the half-plane above the bottom edge minus the hole's cone:
    # [0, 53.13] goes to the split point (vertex 7), [126.87, 180] to the hole's corner
    deg = np.degrees
    assert deg(b.wedge_start_rad[7]) == pytest.approx(0.0)
    assert deg(b.wedge_width_rad[7]) == pytest.approx(math.degrees(math.atan2(4, 3)))
    assert deg(b.wedge_start_rad[4]) % 360 == pytest.approx(180 - math.degrees(math.atan2(4, 3)))
    assert deg(b.wedge_width_rad[4]) == pytest.approx(math.degrees(math.atan2(4, 3)))
    # the certificate's runs stop at X on both rings
    assert b.edge_next is not None
    assert b.edge_next[0] == -1 and b.edge_next[6] == -1 and b.edge_next[7] == 1


def _blockers(geom: Polygon):  # type: ignore[no-untyped-def]
    model = build_slice_model(geom, com=None, corner_angle_rad=0.0, collinear_tol=1e-9)
    return model, pinch_layout(model, _next_edge(model), 1e-9 * model.diag).blockers


def test_without_a_pinch_the_blockers_are_the_slice_s_edges_and_vertices() -> None:
    model, b = _blockers(Polygon(SQUARE, [[(2.0, 2.0), (4.0, 2.0), (3.0, 4.0)]]))
    assert b.edge_id is None
    assert np.array_equal(b.edge_start, model.edge_start)
    assert np.array_equal(b.edge_end, model.edge_end)
    assert np.array_equal(b.wedge_width_rad, model.wedge_width_rad)
    assert b.edge_next is not None and (b.edge_next >= 0).all()


def test_an_edge_touched_at_two_points_is_split_at_both_in_order() -> None:
    two = Polygon(SQUARE, [[(7.0, 0.0), (8.0, 2.0), (6.0, 2.0)], [(2.5, 0.0), (3.5, 2.0),
                                                                  (1.5, 2.0)]])
    model, b = _blockers(two)
    n = len(model.edge_start)
    # the bottom edge: (0, 0) to (2.5, 0), then (2.5, 0) to (7, 0), then (7, 0) to (10, 0)
    assert b.edge_end[0].tolist() == [2.5, 0.0]
    assert [b.edge_start[n].tolist(), b.edge_end[n].tolist()] == [[2.5, 0.0], [7.0, 0.0]]
    assert [b.edge_start[n + 1].tolist(), b.edge_end[n + 1].tolist()] == [[7.0, 0.0], [10.0, 0.0]]
    assert b.edge_id is not None and b.edge_id[n:].tolist() == [0, 0]
    assert b.edge_next is not None and b.edge_next[0] == -1 and b.edge_next[n] == -1
    assert b.edge_next[n + 1] == 1  # on to the right edge


def test_a_hole_corner_on_another_hole_s_edge_splits_that_edge() -> None:
    geom = Polygon(SQUARE, [[(5.0, 0.0), (7.0, 3.0), (3.0, 3.0)], [(5.0, 3.0), (7.0, 6.0),
                                                                   (3.0, 6.0)]])
    model, b = _blockers(geom)
    n = len(model.edge_start)
    # the bottom edge at (5, 0), and the lower hole's top edge at the upper hole's corner
    assert sorted(tuple(x) for x in b.edge_start[n:].tolist()) == [(5.0, 0.0), (5.0, 3.0)]
    at = n + int(np.flatnonzero((b.edge_start[n:] == [5.0, 3.0]).all(axis=1))[0])
    assert b.edge_id is not None
    assert model.edge_ring[b.edge_id[at]] == 1 and math.degrees(b.wedge_width_rad[at]) < 180


def test_three_vertices_at_one_point_share_the_material_in_three_pieces() -> None:
    # an outer vertex's half-plane [0, 180) deg and two holes' wedges, one missing the
    # cone 30..60 deg, the other 100..150 deg
    start = np.radians([0.0, 60.0, 150.0])
    width = np.radians([180.0, 330.0, 310.0])
    points = np.zeros((3, 2))
    (group,) = pinch_groups(points, np.array([0, 1, 2]), np.array([0, 0, 0]), 1e-9)
    assert sorted(group) == [0, 1, 2]
    s, w, shared = shared_wedges(start, width, [group])
    assert shared == [True]
    assert np.degrees(s) == pytest.approx([0.0, 60.0, 150.0])
    assert np.degrees(w) == pytest.approx([30.0, 40.0, 30.0])


def test_wedges_that_do_not_overlap_as_at_a_pinch_are_kept() -> None:
    # the second wedge's start (200 deg) lies outside the first ([0, 180)): no pinch of
    # one polygon's rings looks so, and the group keeps its own wedges
    start, width = np.radians([0.0, 200.0]), np.radians([180.0, 300.0])
    s, w, shared = shared_wedges(start, width, [[0, 1]])
    assert shared == [False]
    assert np.array_equal(s, start) and np.array_equal(w, width)


def test_vertices_of_one_ring_or_of_other_islands_are_no_pinch() -> None:
    points = np.zeros((3, 2))
    assert pinch_groups(points, np.array([0, 0, 1]), np.array([0, 0, 0]), 1e-9) == []
    assert pinch_groups(points[:2], np.array([0, 1]), np.array([0, 1]), 1e-9) == []
