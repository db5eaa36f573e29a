"""Infeasibility that is proven or not claimed: the feasible window of tau in (3.6).

The probes of the tau search are points; a window narrower than their spacing can lie between
two of them. :func:`cslqr_lib.sls.search.locate_window` settles the rest of ``[tau_min, 1]`` by
relaxations ``R(a, b)`` (L1 level ``b``, tightening at ``a``), so that ``InfeasibleError`` comes
with a proof and a search that can neither find nor exclude a window says so.
"""
import dataclasses
import math

import control as ct
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.sls.constraints import max_violation
from cslqr_lib.sls.loop import FEAS_TOL
from cslqr_lib.sls.search import RELAX_RTOL, SEARCH_RTOL, TauSearch, locate_window, minimise_over_tau
from cslqr_lib.sls.solver import ProvenInfeasible


def interval_oracle(lo, hi):
    """evaluate/relax of a problem feasible exactly on ``[lo, hi]`` (value ``(t - c)^2 + 1``)."""
    calls = {"evaluate": 0, "relax": 0}

    def evaluate(t):
        calls["evaluate"] += 1
        return ((t - (lo + hi) / 2) ** 2 + 1, 2 * (t - (lo + hi) / 2)) if lo <= t <= hi else (
            math.inf, math.nan)

    def relax(a, b):
        calls["relax"] += 1
        return 0.0 if (a <= hi and b >= lo) else math.inf      # R(a, b) meets [lo, hi]
    return evaluate, relax, calls


@pytest.mark.parametrize("lo, hi", [(0.4312, 0.4315), (0.1015, 0.1020), (0.9990, 0.99905)])
def test_a_window_between_the_probes_is_found(lo, hi):
    evaluate, relax, calls = interval_oracle(lo, hi)
    best, seen = minimise_over_tau(evaluate, 0.1)
    assert best is None                                # the probes alone step over it
    window = locate_window(evaluate, relax, 0.1, seen)
    assert window.tau is not None and lo <= window.tau <= hi
    assert not window.unsettled
    assert calls["relax"] <= 40


def test_no_window_is_proven_over_the_whole_interval():
    evaluate, relax, _ = interval_oracle(2.0, 3.0)       # feasible nowhere in [tau_min, 1]
    _, seen = minimise_over_tau(evaluate, 0.2)
    window = locate_window(evaluate, relax, 0.2, seen)
    assert window.tau is None and not window.unsettled
    edges = sorted(window.proven_empty)                  # the proven intervals cover [0.2, 1]
    assert edges[0][0] == 0.2 and edges[-1][1] == 1.0
    assert all(a2 == b1 for (_, b1), (a2, _) in zip(edges, edges[1:]))


def test_a_relaxation_that_never_excludes_leaves_the_search_unsettled():
    """Feasible relaxations but no feasible point: nothing is claimed (the resolution stops it)."""
    window = locate_window(lambda t: (math.inf, math.nan), lambda a, b: 0.0, 0.3, {},
                           resolution=0.05, max_relaxations=200)
    assert window.tau is None and not window.proven_empty
    assert window.n_relaxations < 200                   # stopped by the resolution
    assert all(b - a <= 0.05 * 0.7 for a, b in window.unsettled)
    assert sum(b - a for a, b in window.unsettled) == pytest.approx(0.7)
    small = locate_window(lambda t: (math.inf, math.nan), lambda a, b: 0.0, 0.3, {},
                          max_relaxations=5)           # or by the budget
    assert small.n_relaxations == 5 and small.unsettled


@dataclasses.dataclass(frozen=True)
class _Numbers:
    tau: float
    c_tau_rate: float
    a: float          # stands for the tightening, fixed at the left end in R(a, b)


class _Point:
    def __init__(self, value, slope):
        self.value, self.slope, self.n_solves = value, slope, 2


def interval_program(lo, hi, fail_below=None):
    """The ``solve``/``numbers`` pair TauSearch drives, for a program feasible exactly on
    ``[lo, hi]``: ``numbers(t)`` is a dict, ``solve`` raises like loop.solve (ProvenInfeasible
    outside the window, SolverFailedError below ``fail_below``)."""
    calls = []

    def numbers(t):
        return _Numbers(tau=t, c_tau_rate=1.0, a=t)

    def solve(nb, rtol, slope=False):
        calls.append((nb, rtol, slope))
        a, b = nb.a, nb.tau                           # R(a, b) keeps a's tightening, b's level
        if fail_below is not None and a < fail_below:
            raise cl.SolverFailedError("injected")
        if not (a <= hi and b >= lo):
            raise ProvenInfeasible("injected")
        c = (lo + hi) / 2
        calls[-1] += ("point",)
        return _Point((a - c) ** 2 + 1, 2 * (a - c))
    return solve, numbers, calls


def test_tau_search_finds_a_window_between_the_probes_by_its_relaxations():
    """The closure shared by synthesize and largest_sigma_eta: the probes miss the window,
    the relaxations (tau = b, c_tau_rate = 0, at rtol RELAX_RTOL) locate it, the search restarts
    there and every solve is counted."""
    solve, numbers, calls = interval_program(0.4312, 0.4315)
    search = TauSearch(lambda nb, **kw: solve(nb, **kw), numbers, n_chain=4)
    t = search.run(0.1)
    assert t is not None and 0.4312 <= t <= 0.4315 and t in search.points
    assert search.window is not None and search.window.tau is not None
    relaxations = [c[0] for c in calls if c[1] == RELAX_RTOL]
    assert relaxations and all(nb.c_tau_rate == 0.0 for nb in relaxations)
    assert all(c[2] for c in calls if c[1] == SEARCH_RTOL)           # exact solves: with slope
    points = sum(1 for c in calls if c[-1] == "point")
    assert search.n_solves == len(calls) + points       # 2 per point returned, 1 per proof


def test_tau_search_treats_failed_solves_as_edges():
    solve, numbers, _ = interval_program(0.2, 0.9, fail_below=0.5)
    search = TauSearch(lambda nb, **kw: solve(nb, **kw), numbers, n_chain=4)
    t = search.run(0.1)
    assert t is not None and t >= 0.5                   # found where the solves work
    assert search.failures and all(f < 0.5 for f in search.failures)
    assert all(search.evaluations[f][0] == math.inf for f in search.failures)


def mass_spring(x0_position, eps=0.002):
    """Lightly damped mass-spring (2 rad/s, damping 0.05) with a 0.3 s actuator lag, ZOH at
    0.1 s, boxes (1, 2, 3) and 4, sigma_w = 0.01, designed on a perturbed estimate."""
    wn, zeta, lag = 2.0, 0.05, 0.3
    A = np.array([[0, 1, 0], [-wn ** 2, -2 * zeta * wn, 1], [0, 0, -1 / lag]])
    B = np.array([[0], [0], [1 / lag]])
    sysd = ct.c2d(ct.ss(A, B, np.eye(3), 0), 0.1)
    true = cl.LinearSystem(np.asarray(sysd.A), np.asarray(sysd.B))
    unc = cl.Uncertainty.uniform(eps)
    est = cl.perturb(true, unc, rng=np.random.default_rng(0))
    F = np.vstack([np.eye(3), -np.eye(3)])
    prob = cl.ConstrainedLQR(system=est, Q=np.eye(3), R=np.eye(1),
                             X=cl.Polytope(F, np.array([1, 2, 3, 1, 2, 3.0])),
                             U=cl.Polytope.box(1, 4.0), x0=np.array([x0_position, 0, 0]),
                             sigma_w=0.01)
    return prob, unc


def test_mass_spring_narrow_window_is_designed():
    """The case of the issue: the window is about [0.135, 0.149] in [0.126, 1); the probes miss
    it, the relaxations find it, and the design is certified and no worse than tau = 0.14."""
    prob, unc = mass_spring(0.5)
    res = cl.synthesize(prob, 30, uncertainty=unc)
    assert 0.134 < res.tau < 0.150
    assert res.l1 <= res.tau + FEAS_TOL          # the engine's numpy re-check (sls/loop.py)
    c_tau = res.tau / (1 - res.tau) * max(res.sigma_w_eff, np.abs(prob.x0).max())
    assert max_violation(prob.X.F, prob.X.b, res.phi_x, prob.x0, res.sigma_w_eff, c_tau, 1) <= FEAS_TOL
    assert max_violation(prob.U.F, prob.U.b, res.phi_u, prob.x0, res.sigma_w_eff, c_tau, 0) <= FEAS_TOL
    fixed = cl.synthesize(prob, 30, uncertainty=unc, tau=0.14)
    assert res.bound <= fixed.bound * (1 + 1e-3)


def test_mass_spring_infeasible_with_proof_and_rows():
    """A little further from the origin no tau works: the error says so with its proof, finds
    the nominal problem feasible and names the rows."""
    prob, unc = mass_spring(0.7)
    with pytest.raises(cl.InfeasibleError) as info:
        cl.synthesize(prob, 30, uncertainty=unc)
    msg = str(info.value)
    assert "nominal problem is feasible" in msg and "proven empty" in msg
    assert info.value.family == "state/input polytope G^tau: state rows"
    assert "paper_l1" not in msg


def test_nominal_infeasibility_is_named_first(di_prob):
    """x0 outside what any FIR response can steer within the box: the nominal problem fails too,
    and the message says so (the exact FIR problem failing is no proof by itself: (3.6)'s free
    tail can make a problem feasible that V = 0 is not, tests/test_jstar.py)."""
    prob = di_prob.replace(x0=np.array([7.9, 3.0]))
    with pytest.raises(cl.InfeasibleError) as info:
        cl.synthesize(prob, 10, uncertainty=cl.Uncertainty.uniform(0.01))
    assert info.value.family.startswith("state/input polytope G_x, G_u (nominal)")
    assert "the free tail V of (3.6) does not rescue it (proven)" in str(info.value)


def test_l1_infeasibility_offers_a_longer_fir_not_the_printed_bound(di_prob):
    """At eps = 0.05 and L = 3 the smallest L1 term is above 1 (about 1.16) and below it at
    L = 6 (about 0.87): "increase L" is offered, the unsound printed bound never."""
    unc = cl.Uncertainty.uniform(0.05)
    assert cl.smallest_tau(di_prob, unc, 3) >= 1 > cl.smallest_tau(di_prob, unc, 6)
    with pytest.raises(cl.InfeasibleError) as info:
        cl.synthesize(di_prob, 3, uncertainty=unc)
    assert info.value.family == "L1 robustness (tau)"
    assert "increase L" in str(info.value) and "paper_l1" not in str(info.value)
