"""A plan in chunks, its pair entries kept as columns, and other layouts of one computation.

A plan solves its (pair, mode) entries in chunks of ``ENTRIES_PER_CHUNK`` so that its memory
stays bounded; every entry depends on its own pair alone, so any chunk size must give the
same plan, bit for bit. The entries come back as a ``PairTable`` that makes each
``PairResult`` when asked; it must behave as the tuple of those results would.
"""

from __future__ import annotations

import importlib
import json
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, note, settings
from oracle_shapes import Case, cases
from shapely.geometry import Polygon

import planner
from gripwatch.bench import shapes
from planner.directions import bounds_active
from planner.pair_table import REASONS, PairTable
from planner.result import ConeResult, Grip, PairResult

# the module, not the function planner exports under the same name
plan_module = importlib.import_module("planner.plan")


# slices whose plans must not depend on how their entries are laid out
LAYOUT_CASES = [
    (shapes.star(23), "squeeze"),
    (shapes.gear(40), "both"),
    (Polygon([(0, 0), (40, 0), (40, 30), (25, 30), (25, 10), (15, 10), (15, 30), (0, 30)],
             [[(3, 3), (8, 3), (8, 8), (3, 8)]]), "both"),
]


@pytest.mark.parametrize("shape, mode", LAYOUT_CASES)
def test_any_chunk_size_gives_the_same_plan(shape: Polygon, mode: str,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    params = planner.PlanParams(mu=0.5, epsilon=0.5, max_opening=150.0, mode=mode)
    whole = json.dumps(planner.plan(shape, params=params).to_json())
    monkeypatch.setattr(plan_module, "ENTRIES_PER_CHUNK", 7)
    chunked = json.dumps(planner.plan(shape, params=params).to_json())
    assert chunked == whole
    monkeypatch.setattr(plan_module, "_PAIRS_PER_BLOCK", 5)  # friction test, row by row
    assert json.dumps(planner.plan(shape, params=params).to_json()) == whole


@pytest.mark.parametrize("shape, mode", [(shapes.gear(40), "both"), (shapes.random_polygon(30),
                                                                     "squeeze")])
def test_the_jaw_path_test_on_the_whole_matrix_or_on_gathered_cells_agrees(
        shape: Polygon, mode: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """``jaw_blocking.blocked_intervals`` switches between two layouts of one computation by how
    busy its cells are; forced to either, a plan must come out the same, bit for bit."""
    params = planner.PlanParams(mu=0.5, epsilon=0.5, max_opening=150.0, mode=mode)
    lines_module = importlib.import_module("planner.jaw_blocking")
    monkeypatch.setattr(lines_module, "_DENSE_FROM", 0.0)
    dense = json.dumps(planner.plan(shape, params=params).to_json())
    monkeypatch.setattr(lines_module, "_DENSE_FROM", 2.0)
    assert json.dumps(planner.plan(shape, params=params).to_json()) == dense


def _bounds_active_without_shortcut(a: Any, b: Any, min_width: float, max_width: float,
                                    unmet_slack: float | None = None) -> Any:
    return bounds_active(a, b, min_width, max_width)  # ignores the out-of-reach shortcut


@pytest.mark.parametrize("shape, max_opening, min_opening", [
    (shapes.gear(48), 80.0, 0.0), (shapes.random_polygon(40), 70.0, 0.0),
    (shapes.star(23), 150.0, 60.0)])
def test_pieces_out_of_the_strokes_reach_get_the_same_verdicts_without_its_events(
        shape: Polygon, max_opening: float, min_opening: float,
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Contact pairs no chord of which meets the opening bounds skip the bounds' events
    (``directions.bounds_active`` with ``unmet_slack``); with the shortcut turned off,
    the plan, reasons included, must be the same. The strokes here leave many pairs out
    of reach."""
    params = planner.PlanParams(mu=0.5, epsilon=0.5, max_opening=max_opening,
                                min_opening=min_opening, mode="both")
    fast = planner.plan(shape, params=params).to_json()
    reasons = [p["reason"] for p in fast["pairs"]]
    assert reasons.count("opening") > 10 and fast["grips"]
    batch_module = importlib.import_module("planner.batch")
    monkeypatch.setattr(batch_module, "bounds_active", _bounds_active_without_shortcut)
    assert json.dumps(planner.plan(shape, params=params).to_json()) == json.dumps(fast)


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(case=cases())
def test_on_random_slices_the_out_of_reach_shortcut_changes_nothing(
        case: Case, monkeypatch: pytest.MonkeyPatch) -> None:
    note(case.describe())
    params = planner.PlanParams(**case.params)
    fast = json.dumps(planner.plan(case.geometry, params=params, com=case.com).to_json())
    batch_module = importlib.import_module("planner.batch")
    with monkeypatch.context() as m:
        m.setattr(batch_module, "bounds_active", _bounds_active_without_shortcut)
        slow = json.dumps(planner.plan(case.geometry, params=params, com=case.com).to_json())
    assert slow == fast


def _grip(features: tuple[str, str]) -> Grip:
    return Grip(features, "squeeze", np.array([0.0, 0.0]), np.array([1.0, 0.0]), 0.0, "both",
                True, 0.0, 0.1, 0.0, 0.0, None, 1.0, 1)


def test_pair_table_entries_are_the_results_they_stand_for() -> None:
    names = ["r0e0", "r0e1", "r0e2", "r1v0"]
    a, b = np.array([0, 0, 2], dtype=np.int32), np.array([1, 3, 3], dtype=np.int32)
    beta, gamma = np.array([3.0, -2.5, 0.5]), np.array([1.5, -1.0, 0.25])
    reason = np.array([-1, 1, 3, 0, 2, -1], dtype=np.int8)  # two modes of three pairs
    grips = {0: (_grip(("r0e0", "r0e1")),), 5: (_grip(("r0e2", "r1v0")),)}
    cones = {0: (ConeResult(np.array([1.0, 2.0]), -0.5, 0.5),)}
    table = PairTable(names, a, b, beta, gamma, ("squeeze", "expand"), reason, grips, cones)
    want = []
    for i in range(6):
        k, mode = i % 3, ("squeeze", "expand")[i // 3]
        code = int(reason[i])
        want.append(PairResult((names[a[k]], names[b[k]]), mode, float(beta[k]),
                               float(gamma[k]), grips.get(i, ()),
                               None if code < 0 else REASONS[code], cones.get(i, ())))
    assert len(table) == 6
    assert list(table) == want and table == tuple(want)
    assert table[-1] == want[5] and table[1:4] == tuple(want[1:4])
    assert table[4].reason == "opening" and table[4].mode == "expand"
    assert table[4].features == ("r0e0", "r1v0") and table[4].gamma_rad == -1.0
    with pytest.raises(IndexError):
        table[6]
    assert table != tuple(want[:5])
    # its JSON, written without building the entries, is theirs value for value
    assert table.entries_json() == [w.to_json() for w in want]
    assert table.entries_json()[0]["cones"] == [{"apex": [1.0, 2.0],
                                                 "theta_min_deg": math.degrees(-0.5),
                                                 "theta_max_deg": math.degrees(0.5)}]


def test_a_plan_counts_its_entries_as_the_pairs_and_modes() -> None:
    square = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)])
    res = planner.plan(square, params=planner.PlanParams(mode="both"))
    # 4 edges: 6 pairs, of which the 2 opposite pairs pass the friction test, in 2 modes
    assert res.pairs_total == 12 and len(res.pairs) == 4
    assert [p.mode for p in res.pairs] == ["squeeze", "squeeze", "expand", "expand"]
    squeeze = [p for p in res.pairs if p.mode == "squeeze"]
    assert all(len(p.grips) == 1 and p.reason is None for p in squeeze)
    assert all(math.isclose(abs(p.beta_rad), 0.0, abs_tol=1e-12) for p in res.pairs)
