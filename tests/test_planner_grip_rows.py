"""The array paths a plan takes for all pairs at once, against their one-at-a-time forms.

- ``early.early_reasons`` settles most pairs before any search; ``batch.solve_batch``,
  given every pair, reaches its verdicts job by job. On random slices both must agree
  on every pair the early path settles, and the early path must settle only pairs with
  no grip.
- ``early.PieceTable.pairs`` lays out every piece pair of many feature pairs; it must
  list exactly the pairs a double loop lists.
- ``grip_rows.grip_rows`` computes every grip's points and measures as columns; on random
  pieces and directions they must equal, bit for bit, what ``grip_geometry.point_on_piece``
  and ``friction.friction_measures`` give for one grip; the ``Grip`` objects made from
  the columns must equal those made one at a time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, note, settings
from oracle_shapes import Case, cases
from test_planner_batched import friction_pairs

from planner.early import PieceTable, early_reasons
from planner.friction import friction_measures, pair_angles
from planner.frozen_fill import from_columns
from planner.geometry import wrap_pi
from planner.grip_geometry import point_on_piece
from planner.grip_rows import AngleColumns, Solved, grip_rows
from planner.lines import ContactPiece
from planner.pair_results import AngleTable
from planner.pair_solver import AxisChoice, PairSolution
from planner.pair_table import REASONS
from planner.plan_chunk import _solve
from planner.result import Grip

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    phases=(Phase.explicit, Phase.reuse, Phase.generate),
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(cases())
def test_early_verdicts_are_the_batch_verdicts(case: Case) -> None:
    note(case.describe())
    ctx, ia, ib, beta, modes = friction_pairs(case)
    model = ctx.model
    fa = np.concatenate([ia] * len(modes))
    fb = np.concatenate([ib] * len(modes))
    sign = np.repeat([1 if m == "squeeze" else -1 for m in modes], len(ia))
    table = AngleTable(model, ctx.alpha, fa, fb, np.concatenate([beta] * len(modes)))
    early = early_reasons(ctx.piece_table, fa, fb, sign.astype(np.int64),
                          table.columns.nu_a, table.arcs, ctx.tol)
    every = _solve(ctx, table, fa.astype(np.int64), fb.astype(np.int64), sign.astype(np.int64),
                   list(range(len(fa))))
    settled = [i for i, code in enumerate(early.tolist()) if code >= 0]
    note(f"{len(settled)} of {len(fa)} pairs settled early")
    for i in settled:
        sol = every[i]
        assert isinstance(sol, PairSolution), (fa[i], fb[i])
        assert sol.best_phi is None and sol.best_delta is None, (fa[i], fb[i])
        assert sol.reason == REASONS[early[i]], (fa[i], fb[i], sol.reason, early[i])


def test_piece_table_pairs_every_piece_of_a_with_every_piece_of_b() -> None:
    rng = np.random.default_rng(3)
    counts = [2, 0, 3, 1, 2]
    pieces = [tuple(_piece(rng, False) for _ in range(c)) for c in counts]
    table = PieceTable.of(pieces)
    fa, fb = np.array([0, 2, 1, 4, 2, 3]), np.array([2, 4, 3, 0, 3, 2])
    owner, row_a, row_b = table.pairs(fa, fb)
    got = list(zip(owner.tolist(), row_a.tolist(), row_b.tolist(), strict=True))
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    want = [(j, first[a] + i, first[b] + k) for j, (a, b) in enumerate(zip(fa, fb, strict=True))
            for i in range(counts[a]) for k in range(counts[b])]
    assert got == want
    for j, a, b in got:  # the rows hold the pieces' own numbers
        assert table.rows.start[a].tolist() == pieces[fa[j]][a - first[fa[j]]].start.tolist()
        assert table.rows.start[b].tolist() == pieces[fb[j]][b - first[fb[j]]].start.tolist()


def _piece(rng: np.random.Generator, point: bool) -> ContactPiece:
    start = rng.uniform(-50, 50, 2)
    end = start if point else start + rng.uniform(-20, 20, 2)
    return ContactPiece(0, start, end, start, end, -1 if point else 3, (1,) if point else (3, 4))


def test_grip_columns_equal_the_one_grip_definitions() -> None:
    rng = np.random.default_rng(7)
    com = np.array([1.5, -2.25])
    n = 400
    alpha_a, alpha_b = rng.uniform(0.0, 0.8, n), rng.uniform(0.0, 0.8, n)
    alpha_a[::17] = 0.0  # frictionless contacts: the share of a zero cone
    fan_a, fan_b = rng.uniform(0, 0.5, n) * (rng.random(n) < 0.3), np.zeros(n)
    nu_a, nu_b = rng.uniform(-math.pi, math.pi, n), rng.uniform(-math.pi, math.pi, n)
    angles = [pair_angles(nu_a[k], nu_b[k], alpha_a[k] + fan_a[k], alpha_b[k] + fan_b[k],
                          fan_a[k], fan_b[k]) for k in range(n)]
    columns = AngleColumns(*(np.array([getattr(a, f) for a in angles]) for f in (
        "nu_a", "alpha_a", "alpha_b", "beta", "gamma", "half_fan_a", "half_fan_b")))
    solved = []
    for k in range(n):
        choices = []
        for _ in range(2):
            a, b = _piece(rng, rng.random() < 0.2), _piece(rng, rng.random() < 0.2)
            # along feature a's normal at times: a zero cone then takes no share
            psi = float(nu_a[k] + (0.0 if k % 17 == 0 else rng.uniform(-1, 1)))
            choices.append(AxisChoice(psi, float(rng.uniform(-30, 30)), 0.0, a, b))
        if k % 5 == 0:  # the same axis found by both optima: one grip, marked "both"
            choices[1] = choices[0]
        solved.append(Solved(k, k, choices[0], choices[1], k % 3 == 0, k % 4 == 0))
    rows = grip_rows(solved, columns, com, 1e-9)
    g = 0
    for s in solved:
        both = s.best_phi is s.best_delta
        for choice, objective, perturbed in (
            [(s.best_phi, "both", s.phi_perturbed or s.delta_perturbed)] if both else
            [(s.best_phi, "friction", s.phi_perturbed), (s.best_delta, "torque",
                                                          s.delta_perturbed)]):
            p = point_on_piece(choice.a, choice.psi_rad, choice.c, com)
            q = point_on_piece(choice.b, choice.psi_rad, choice.c, com)
            dx, dy = q[0] - p[0], q[1] - p[1]
            width = math.hypot(dx, dy)
            m = friction_measures(float(wrap_pi(choice.psi_rad - nu_a[s.k])), angles[s.k])
            assert rows.owner[g] == s.owner and rows.objective[g] == objective
            assert rows.perturbed[g] == perturbed
            assert rows.p[g].tolist() == p.tolist() and rows.q[g].tolist() == q.tolist()
            assert rows.width[g] == width and rows.theta_rad[g] == math.atan2(dy, dx)
            assert rows.delta[g] == abs(dx * (com[1] - p[1]) - dy * (com[0] - p[0])) / width
            assert (rows.phi_rad[g], rows.friction_use[g], rows.mu_required[g]) == (
                m.phi_rad, m.friction_use, m.mu_required)
            g += 1
    assert g == len(rows.owner)


def test_grips_made_from_columns_equal_grips_made_one_by_one() -> None:
    """``from_columns`` fills the slots of a frozen ``Grip`` directly; every field
    must come out as ``Grip(*values)`` sets it, and a row with a field too few or too
    many must be refused, not half made."""
    rng = np.random.default_rng(4)
    rows = []
    for i in range(50):
        p, q = rng.normal(size=2), rng.normal(size=2)
        rows.append((("r0e1", f"r0v{i}"), ["squeeze", "expand"][i % 2], p, q,
                     float(rng.normal()), ["friction", "torque", "both"][i % 3], bool(i % 2),
                     float(rng.random()), float(rng.random()), float(rng.random()),
                     float(rng.random()), None if i % 4 else float(rng.random()),
                     float(rng.random() * 9), None if i % 3 else i))
    made = from_columns(Grip, rows)
    assert made == [Grip(*values) for values in rows]
    assert [g.to_json() for g in made] == [Grip(*values).to_json() for values in rows]
    for bad in (rows[0][:-1], (*rows[0], 1)):
        with pytest.raises(ValueError):
            from_columns(Grip, [bad])


def test_a_class_that_checks_its_fields_is_not_filled_past_its_check() -> None:
    """Filling slots skips ``__post_init__``: a class with one must be made by its own
    ``__init__``, so ``from_columns`` refuses it rather than skip its check."""

    @dataclass(frozen=True, slots=True)
    class Checked:
        x: float

        def __post_init__(self) -> None:
            if self.x < 0:
                raise ValueError("x < 0")

    with pytest.raises(TypeError, match="__post_init__"):
        from_columns(Checked, [(-1.0,)])
