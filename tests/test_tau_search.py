"""The search over tau (sls/search.py, sls/tau_model.py) never ends worse than a tau it
evaluated, and ends within a stated tolerance of the best tau of a dense grid on the shapes the
optimal value of (3.6) takes: a kink at the minimiser, steep sides near the edges of a narrow
feasible window, slopes missing where the cut loop ended at its round limit, or wrong.

The case that found it: Section 6's double integrator at eps = 0.05699 (its largest certifiable
eps at L = 20), where the slope-bracket search ended at bound 414.1 against 311.4 at the fixed
tau = 0.85: a point without a slope on the descent side stopped it (its bisection step fell on
that point). The oracles below reproduce that shape at no cost (the old search fails each of the
first three tests); the engine tests reproduce it on a cheap real program with the slopes
withheld, and on the paper-scale case itself.
"""
import dataclasses
import math
import types

import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.config import FAST
from cslqr_lib.model import section6
from cslqr_lib.sls.search import SEARCH_RTOL, XTOL, TauSearch, minimise_over_tau
from cslqr_lib.sls.solver import ProvenInfeasible
from cslqr_lib.sls.synthesis import Design

# The measured shape at eps = 0.05699, L = 20 (tau_min = 0.8069): feasible on about
# [0.8458, 0.8512], value ~ 311 at the kink tau = 0.85, ~1500 at both edges.
TAU_MIN, EDGE_LO, EDGE_HI, KINK = 0.8069, 0.8458, 0.8512, 0.85


def kinked(slope_ok=lambda t, f: f < 400, wrong_slopes=False):
    """An oracle with the measured shape: ``max(c1 / (t - a), c2 / (b - t))`` on the window
    (convex, a kink where the two meet at ``KINK``), ``inf`` outside; slopes only where
    ``slope_ok`` (the cut loop near ``gamma = 1`` ends at its round limit without one), or of
    the wrong sign everywhere."""
    c1, c2 = 311 * (KINK - EDGE_LO), 311 * (EDGE_HI - KINK)

    def f(t):
        if not EDGE_LO < t < EDGE_HI:
            return math.inf, math.nan
        left, right = c1 / (t - EDGE_LO), c2 / (EDGE_HI - t)
        v = max(left, right)
        g = -c1 / (t - EDGE_LO) ** 2 if left >= right else c2 / (EDGE_HI - t) ** 2
        if wrong_slopes:
            return v, -g
        return v, (g if slope_ok(t, v) else math.nan)
    return f


def grid_min(f, lo, hi, n=20001):
    return min(f(t)[0] for t in np.linspace(lo, hi, n))


def check_result(f, best, seen, rtol):
    """Never worse than a point it evaluated; within ``rtol`` of the dense grid's best."""
    assert best in seen and all(seen[best][0] <= v[0] for v in seen.values())
    assert seen[best][0] <= grid_min(f, EDGE_LO, EDGE_HI) * (1 + rtol)


@pytest.mark.parametrize("start", [0.8503, 0.8479, 0.8465])
def test_kinked_window_with_missing_slopes(start):
    """From where the window search restarts (0.8503 in the measured case), with slopes only
    below value 400 (as measured): within 0.1 % of the grid's best (the old search: 33 %)."""
    f = kinked()
    out = {}
    best, seen = minimise_over_tau(f, TAU_MIN, start=start, outcome=out)
    check_result(f, best, seen, 1e-3)
    assert out["stop"] in ("model", "resolution") and len(seen) <= 24


def test_kinked_window_without_any_slope():
    """Values alone (every cut loop at its round limit): the secants still find the kink."""
    f = kinked(slope_ok=lambda t, v: False)
    best, seen = minimise_over_tau(f, TAU_MIN, start=0.8503)
    check_result(f, best, seen, 1e-3)


def test_wrong_slopes_cost_evaluations_not_the_answer():
    """Every slope of the wrong sign (inaccurate duals): a tangent only steers and never stops
    the search, so it ends where the values put it, within 0.5 % of the grid's best (the
    resolution ``XTOL (1 - tau_min)`` times the steepest side, about 1.6 %, is what is
    guaranteed)."""
    f = kinked(wrong_slopes=True)
    best, seen = minimise_over_tau(f, TAU_MIN, start=0.8503)
    check_result(f, best, seen, 5e-3)


def test_not_convex_falls_back_to_golden_section_on_the_bracket():
    """A unimodal value that is not convex (``sqrt|t - c|``): the secants fail the residual check,
    the model is off, and golden section narrows the best point's bracket to the resolution."""
    c = 0.6137

    def f(t):
        return math.sqrt(abs(t - c)) + 1.0, math.nan
    out = {}
    best, seen = minimise_over_tau(f, 0.1, outcome=out, max_evals=60)
    assert out["convex"] is False and out["stop"] == "resolution"
    assert abs(best - c) <= 2 * XTOL * 0.9
    assert all(seen[best][0] <= v[0] for v in seen.values())


def test_flat_slope_stops_at_once():
    """Neither the L1 constraint nor the tightening binds (slope 0): one evaluation."""
    best, seen = minimise_over_tau(lambda t: (4.7, 0.0), 0.2)
    assert len(seen) == 1 and best == pytest.approx(0.2 + 0.3 * 0.8)


@pytest.mark.parametrize("seed", range(40))
def test_random_convex_windows(seed):
    """Random convex values on random windows (a smooth part, a kink, steep edges), slopes
    withheld at random: within ftol plus the grid's resolution of the grid's best, in the
    budget."""
    rng = np.random.default_rng(seed)
    tau_min = rng.uniform(0.05, 0.8)
    a = tau_min + rng.uniform(0, 0.5) * (1 - tau_min)
    b = a + rng.uniform(0.002, 1.0) * (1 - a)
    c = a + rng.uniform(0.1, 0.9) * (b - a)
    k1, k2, q, e = rng.uniform(0, 50), rng.uniform(0, 50), rng.uniform(0, 200), rng.uniform(0, 1e-3)
    drop = rng.uniform(0, 1)

    def f(t):
        if not a < t < b:
            return math.inf, math.nan
        v = 1 + q * (t - c) ** 2 + (k1 * (c - t) if t < c else k2 * (t - c)) + e * (
            1 / (t - a) + 1 / (b - t))
        g = 2 * q * (t - c) + (-k1 if t < c else k2) + e * (-1 / (t - a) ** 2 + 1 / (b - t) ** 2)
        return v, (g if math.sin(1e4 * t) > 2 * drop - 1 else math.nan)
    best, seen = minimise_over_tau(f, tau_min, start=0.5 * (a + b))
    grid = np.linspace(a, b, 5001)[1:-1]
    assert seen[best][0] <= min(f(t)[0] for t in grid) * (1 + 1e-3)
    assert all(seen[best][0] <= v[0] for v in seen.values())


# ---- the engine ---------------------------------------------------------------------------

def _withheld_slopes(design):
    """TauSearch on ``design`` with every slope withheld (as where each cut loop ends at its
    round limit): the search must work on the certified values alone."""
    def solve(numbers, **kw):
        pt = design.solve(numbers, **kw)
        pt.slope = math.nan
        return pt
    return TauSearch(solve, lambda t: design.numbers(t, None), 4)


def test_engine_values_alone_match_the_best_fixed_tau(assert_certified):
    """Section 6 at L = 12, eps = 0.0565 (near its largest certifiable eps, 0.05666; a kink at
    tau = 0.85): the search on the certified values alone ends within 1 % of the best value of
    a grid of fixed tau (the slope-bracket search ended 8 % above it), and its point is
    certified."""
    prob, unc, L = section6.problem(), cl.Uncertainty.uniform(0.0565), 12
    design = Design(prob, L, unc)
    design.program.bank.clear()
    search = _withheld_slopes(design)
    t_best = search.run(cl.smallest_tau(prob, unc, L))
    assert t_best is not None and search.outcome["stop"] in ("model", "resolution")
    found = search.points[t_best].value
    values = []
    for t in np.linspace(0.8490, 0.8510, 9):
        try:
            values.append(design.solve(design.numbers(t), rtol=SEARCH_RTOL).value)
        except (cl.InfeasibleError, cl.SolverFailedError):
            pass
    assert len(values) >= 3
    assert found <= min(values) * (1 + 1e-2)
    res = design.result(search.points[t_best], t_best, None, search.n_solves)
    assert_certified(res, prob, unc)


def test_synthesize_is_never_worse_than_a_tau_it_evaluated(assert_certified):
    """The optimised synthesis returns a bound no larger than any value its search evaluated,
    a certified design, and says how the search ended."""
    prob, unc = section6.problem(), cl.Uncertainty.uniform(0.05)
    res = cl.synthesize(prob, 8, uncertainty=unc)
    assert_certified(res, prob, unc)
    finite = [v for _, v in res.info["tau_evaluations"] if math.isfinite(v)]
    assert res.bound <= min(finite) * (1 + 1e-12)
    assert res.info["tau_search"]["stop"] in ("model", "resolution")
    fixed = cl.synthesize(prob, 8, uncertainty=unc, tau=0.85)
    assert res.bound <= fixed.bound * (1 + 1e-3)


@pytest.mark.skipif(FAST, reason="paper scale (about 40 s of CPU): runs without CSLQR_FAST=1; "
                    "the oracles and the L = 8 case keep the shape in fast mode")
def test_the_near_edge_case_of_the_finding(assert_certified):
    """eps = 0.05699, L = 20: the optimised bound is within 0.5 % of the best of fixed tau
    around the kink (311.4 at 0.85; the slope-bracket search ended at 414.1), and certified."""
    prob, unc, L = section6.problem(), cl.Uncertainty.uniform(0.05699279419546162), 20
    res = cl.synthesize(prob, L, uncertainty=unc)
    assert_certified(res, prob, unc)
    fixed = []
    for t in (0.8498, 0.8499, 0.85, 0.8501, 0.8502):
        fixed.append(cl.synthesize(prob, L, uncertainty=unc, tau=t).bound)
    assert res.bound <= min(fixed) * (1 + 5e-3)


def _fake_search(feasible, relaxation_feasible):
    """A TauSearch whose exact program at tau is feasible iff ``feasible(tau)`` and whose
    relaxation R(a, b) has a point iff ``relaxation_feasible(a, b)``; else a solver's proof."""
    @dataclasses.dataclass
    class Nb:
        tau: float
        a: float
        c_tau_rate: float = 1.0

    def solve(numbers, rtol, slope=False, **kw):
        ok = (feasible(numbers.tau) if numbers.c_tau_rate else
              relaxation_feasible(numbers.a, numbers.tau))
        if not ok:
            raise ProvenInfeasible("fake: infeasible")
        return types.SimpleNamespace(n_solves=1, value=1.0, slope=math.nan, lower=1.0)
    return TauSearch(solve, lambda t: Nb(tau=t, a=t), n_chain=4)


def test_feasibility_probe_of_an_empty_window_costs_few_relaxations():
    # The 12-state quadrotor at L = 20, eps = 1e-3: R(tau_min, 1) has a point, every exact
    # evaluation and every interval is infeasible. The probe cut the window at every PROBES
    # fraction (13 relaxations of 10-28 CPU s each); now at FEASIBLE_CUTS, still a proof.
    tau_min = 0.12
    s = _fake_search(lambda t: False, lambda a, b: (a, b) == (tau_min, 1.0))
    assert s.run(tau_min, stop_at_first_feasible=True) is None
    assert not s.window.unsettled and s.window.n_relaxations <= 7
    covered = sorted(s.window.proven_empty)
    assert covered[0][0] == tau_min and covered[-1][1] == 1.0
    assert all(b1 == a2 for (_, b1), (a2, _) in zip(covered, covered[1:]))


def test_feasibility_probe_still_finds_a_narrow_window_near_tau_min():
    # Feasible only on [tau_min + 1e-4 span, tau_min + 2e-4 span]: no cut lies there, so the
    # relaxations that contain it must be bisected down to it (the window is an interval of
    # tau: R(a, b) has a point iff [a, b] meets it).
    tau_min = 0.12
    lo, hi = tau_min + 1e-4 * (1 - tau_min), tau_min + 2e-4 * (1 - tau_min)
    s = _fake_search(lambda t: lo <= t <= hi, lambda a, b: a <= hi and b >= lo)
    t = s.run(tau_min, stop_at_first_feasible=True)
    assert t is not None and lo <= t <= hi and t in s.points
