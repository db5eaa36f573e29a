"""A tau just inside the edge of the feasible window costs about one solve, not a minute: when
the interior-point entries of the chain give no answer (an error, an inaccurate status, a point
the re-check rejects), the program tightened by NEAR_SLACK is tried before the first-order solver
(sls/solver.py), and a proof that it is infeasible stops the chain with a failure, never with a
claim of infeasibility. The verdicts are numpy residuals and the certified brackets, not status
words.

The case was found by scanning tau near the window edges: Section 6's double integrator at
eps = 0.05699... (the largest certifiable eps at L = 20, ``cl.largest_certifiable_eps``), where at
tau = 0.84552 every Clarabel entry ended inaccurate and SCS then ran 200000 iterations (56 s).
Since the robust cut loop keeps an inaccurate answer that its numpy re-check certifies
(sls/solver.py, "Inaccurate answers"), that tau gives a certified design, still without SCS.
"""
import cvxpy as cp
import numpy as np
import pytest
from cvxpy.error import SolverError
from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL
from cvxpy.reductions.solvers.conic_solvers.scs_conif import SCS

import cslqr_lib as cl
from cslqr_lib.config import FAST
from cslqr_lib.model import section6
from cslqr_lib.sls import loop, solver
from cslqr_lib.sls.solver import NEAR_SLACK, NearInfeasible
from cslqr_lib.sls.synthesis import Design

EPS = 0.05699279419546162
L = 20
EDGE_TAU = 0.8455184125231028     # just inside the left edge of the window (about 0.8455-0.87)


@pytest.fixture(scope="module")
def case():
    return section6.problem(), cl.Uncertainty.uniform(EPS)


def _scs_calls(monkeypatch):
    calls = []
    original = SCS.solve_via_data

    def counting(self, *a, **k):
        calls.append(1)
        return original(self, *a, **k)
    monkeypatch.setattr(SCS, "solve_via_data", counting)
    return calls


def test_edge_tau_costs_no_first_order_solve_and_never_claims_infeasibility(case, monkeypatch,
                                                                          assert_certified):
    """Either a design certified in numpy (an inaccurate answer the re-check certifies) or the
    near-infeasibility failure, on any processor; never SCS's 200000 iterations, never a proof."""
    prob, unc = case
    scs = _scs_calls(monkeypatch)
    try:
        res = cl.synthesize(prob, L, uncertainty=unc, tau=EDGE_TAU)
    except cl.SolverFailedError as exc:
        assert isinstance(exc, NearInfeasible), exc
        assert not isinstance(exc, cl.InfeasibleError)        # a failure, never a proof
        assert f"tightened by {NEAR_SLACK:g}" in str(exc)
    else:
        assert_certified(res, prob, unc)
        assert res.tau == EDGE_TAU
    assert not scs                                             # SCS's 200000 iterations skipped


class _Failing(CLARABEL):
    """An interior-point entry that stops with a numerical failure (as Clarabel does at the
    double integrator's L = 5, eps = 9.6e-4, tau = 0.01961: three failures, then SCS)."""
    def name(self):
        return "FAILING"

    def solve_via_data(self, *args, **kwargs):
        raise SolverError("injected: Solver 'FAILING' failed")


@pytest.mark.parametrize("near", ["no point has 0.001 slack", ""], ids=["near", "not near"])
def test_an_entry_that_failed_also_runs_the_check_before_the_first_order_solver(monkeypatch,
                                                                               near):
    x = cp.Variable()
    problem = cp.Problem(cp.Minimize(x), [x >= 1])
    scs, checks = _scs_calls(monkeypatch), []

    def check():
        checks.append(1)
        return near
    run = dict(chain=[("CLARABEL", {}), ("SCS", {})], instances={"CLARABEL": _Failing()},
               near_infeasible=check)
    if near:
        with pytest.raises(NearInfeasible, match="FAILING"):
            solver.solve(problem, **run)
        assert not scs
    else:
        assert solver.solve(problem, **run) == "SCS" and scs
        assert abs(x.value - 1) <= 1e-4
    assert checks == [1]


@pytest.mark.skipif(FAST, reason="paper scale (about 5 s of CPU): runs without CSLQR_FAST=1; "
                    "tests/test_tau_window.py keeps the mass-spring window in fast mode")
def test_the_search_keeps_the_window_next_to_the_edge_tau(case, assert_certified):
    """The optimised synthesis meets the edge tau, treats it as an edge and returns a design
    certified in numpy, with more slack than the check asks for (gamma <= 1 - NEAR_SLACK)."""
    prob, unc = case
    res = cl.synthesize(prob, L, uncertainty=unc)
    assert_certified(res, prob, unc)
    assert EDGE_TAU < res.tau < 0.87
    assert res.gamma <= 1 - NEAR_SLACK


def test_check_leaves_a_program_with_slack_alone_and_restores_it(case):
    """At a tau inside the window the tightened program has a point (the check says nothing), and
    every Parameter is restored exactly."""
    prob, unc = case
    design = Design(prob, L, unc)
    design.program.bank.clear()
    design.program.load(design.numbers(0.85))
    P = design.program.par
    before = {k: np.array(P[k].value, dtype=float) for k in ("b_x", "b_u", "tau", "p1")}
    assert loop.near_infeasibility_check(design.program)() == ""
    for k, v in before.items():
        np.testing.assert_array_equal(np.asarray(P[k].value, dtype=float), v)


def test_check_proves_infeasible_what_is_infeasible_even_loosened(case):
    """Below the smallest achievable L1 term (the linear program cl.smallest_tau, an independent
    number) by more than the slack, the loosened program is infeasible too: the check raises the
    chain's proof instead of a failure, and restores the Parameters."""
    from cslqr_lib.sls.solver import ProvenInfeasible
    prob, unc = case
    tau = 0.5
    assert tau < cl.smallest_tau(prob, unc, L) * (1 - 2 * NEAR_SLACK)
    design = Design(prob, L, unc)
    design.program.bank.clear()
    design.program.load(design.numbers(tau))
    P = design.program.par
    before = float(P["tau"].value)
    with pytest.raises(ProvenInfeasible, match="loosened"):
        loop.near_infeasibility_check(design.program)()
    assert float(P["tau"].value) == before
