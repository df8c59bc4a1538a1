"""The batched accessible search and cones against the per-pair reference search.

``planner.access_batch`` evaluates the blocked pairs of a plan together; ``pair_solver``'s
per-pair search is the simpler statement of the same candidate argument. On random slices
both must find the same optima (phi and delta) for every feature pair, blocked or not,
and every cone the plan reports must be one the per-pair path reports too.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, Phase, given, note, settings
from oracle_shapes import Case, cases

import planner
from planner.access_batch import search_accessible
from planner.cones import accessibility_cones
from planner.contact_pairs import relevance
from planner.friction import friction_ok
from planner.geometry import wrap_pi
from planner.pair_solver import arcs_psi, solve_pair
from planner.plan_context import PlanContext, pair_angles_of, pair_problem, plan_context
from planner.slice_model import build_slice_model

SETTINGS = settings(max_examples=80, deadline=None, derandomize=True,
                    phases=(Phase.explicit, Phase.reuse, Phase.generate),
                    suppress_health_check=[HealthCheck.too_slow])


def friction_pairs(case: Case) -> tuple[PlanContext, np.ndarray, np.ndarray, np.ndarray,
                                         list[str]]:
    """The case's plan context, its feature pairs (a, b) passing the friction test with
    their beta, and its modes."""
    params = planner.PlanParams(**case.params)
    model = build_slice_model(case.geometry, com=case.com,
                              corner_angle_rad=math.radians(params.corner_angle_deg),
                              collinear_tol=params.collinear_tol)
    ctx = plan_context(model, params, None)
    ia, ib = np.triu_indices(model.n_features, k=1)
    half = ctx.alpha + model.feat_half_fan_rad
    beta = wrap_pi(model.feat_normal_rad[ib] + math.pi - model.feat_normal_rad[ia])
    ok = friction_ok(beta, half[ia], half[ib])
    modes = ["squeeze", "expand"] if params.mode == "both" else [params.mode]
    return ctx, ia[ok], ib[ok], beta[ok], modes


def _problems(case: Case) -> tuple[list[planner.pair_solver.PairProblem], float]:
    ctx, ia, ib, _, modes = friction_pairs(case)
    probs = [pair_problem(ctx, int(a), int(b), mode, pair_angles_of(ctx, int(a), int(b)))
             for mode in modes for a, b in zip(ia, ib, strict=True)]
    return probs, ctx.tol


def _same(x: planner.pair_solver.AxisChoice | None, y: planner.pair_solver.AxisChoice | None,
          tol: float) -> bool:
    if x is None or y is None:
        return x is y
    return abs(x.phi_rad - y.phi_rad) <= 1e-9 and abs(x.delta - y.delta) <= 10 * tol


@SETTINGS
@given(cases())
def test_batched_search_finds_the_per_pair_optima(case: Case) -> None:
    note(case.describe())
    probs, tol = _problems(case)
    batched = search_accessible(probs)
    checked = 0
    for prob, (acc_phi, acc_delta) in zip(probs, batched, strict=True):
        free = planner.pair_solver._search(prob, arcs_psi(prob.angles), accessible=False,
                                           with_width=True)
        if free[0] is None:
            assert acc_phi is None and acc_delta is None
            continue
        ref = planner.pair_solver._search(prob, arcs_psi(prob.angles), accessible=True,
                                          with_width=True)
        assert _same(acc_phi, ref[0], tol), (acc_phi, ref[0])
        assert _same(acc_delta, ref[1], tol), (acc_delta, ref[1])
        checked += 1
    note(f"{checked} pairs compared")


@SETTINGS
@given(cases())
def test_batched_cones_are_the_per_pair_cones(case: Case) -> None:
    """Cones of one optimum alone equal the cones computed with all the plan's others,
    with or without the search's relevance."""
    note(case.describe())
    probs, _ = _problems(case)
    rel = relevance(probs)
    items, positions = [], []
    for position, prob in enumerate(probs):
        sol = solve_pair(prob)
        for choice, flag in ((sol.best_phi, sol.phi_perturbed),
                             (sol.best_delta, sol.delta_perturbed)):
            if flag and choice is not None:
                items.append((prob, choice, sol.arcs_psi))
                positions.append(position)
    together = planner.cones.cones_of(items)
    # the plan's way: the pairs and relevant blockers of the search, not worked out again
    # (the per-pair search's choices hold the problems' own pieces, as the batched ones do)
    shared = planner.cones.cones_of(items, (rel, positions))
    for (prob, choice, arcs), cones, reused in zip(items, together, shared, strict=True):
        alone = accessibility_cones(prob, choice, arcs)
        assert len(alone) == len(cones) == len(reused)
        for x, y in [*zip(alone, cones, strict=True), *zip(alone, reused, strict=True)]:
            assert np.allclose(x.apex, y.apex, rtol=0, atol=1e-12)
            assert abs(x.theta_min_rad - y.theta_min_rad) <= 1e-12
            assert abs(x.theta_max_rad - y.theta_max_rad) <= 1e-12
