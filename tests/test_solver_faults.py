"""Failures injected into the conic solvers: a raising solver, an inaccurate status and a point
that violates a constraint are each retried through the fallback chain (cslqr_lib.sls.solver)
and the answer is still certified; when every solver fails, SolverFailedError is raised and no
numbers are returned."""
import numpy as np
import pytest
from cvxpy import settings as s
from cvxpy.error import SolverError
from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL
from cvxpy.reductions.solvers.conic_solvers.scs_conif import SCS

import cslqr_lib as cl
from cslqr_lib.sls.constraints import max_violation, tightening
from cslqr_lib.sls.loop import FEAS_TOL

UNC = cl.Uncertainty.uniform(0.02)
L = 10


@pytest.fixture(scope="module")
def prob(di_prob):
    return di_prob.replace(x0=np.array([-0.5, 0.25]))


@pytest.fixture(scope="module")
def reference(prob):
    return cl.synthesize(prob, L, uncertainty=UNC, gamma=0.5, tau=0.5)


def _certified(res, prob):
    """The certificate of gamma = tau = 0.5, checked in numpy to the engine's own tolerances."""
    G = np.concatenate([UNC.eps_A_2 * res.phi_x, UNC.eps_B_2 * res.phi_u], axis=1)
    lower, upper, _ = cl.hinf_bounds(G, rtol=1e-6)
    v = np.linalg.norm(res.V, 2)
    # The engine certified sqrt2 ||.||_Hinf + ||V|| <= 0.5 with its own upper bound: no lower bound
    # on the norm may exceed it, and this bracket (width 1e-6) ends within 1e-6 of it.
    assert np.sqrt(2) * lower + v <= 0.5
    assert np.sqrt(2) * upper + v <= 0.5 * (1 + 1e-6)
    c = tightening(res.tau, res.sigma_w_eff, prob.x0)
    assert max_violation(prob.X.F, prob.X.b, res.phi_x, prob.x0, res.sigma_w_eff, c, 1) <= FEAS_TOL
    assert max_violation(prob.U.F, prob.U.b, res.phi_u, prob.x0, res.sigma_w_eff, c, 0) <= FEAS_TOL
    assert res.l1 <= 0.5 + FEAS_TOL                    # the engine's numpy re-check (sls/loop.py)


def _count(monkeypatch, cls):
    calls = []
    original = cls.solve_via_data

    def counting(self, *a, **k):
        calls.append(self.name())
        return original(self, *a, **k)
    monkeypatch.setattr(cls, "solve_via_data", counting)
    return calls


def test_raising_clarabel_falls_back_to_scs(prob, reference, monkeypatch):
    def broken(self, *a, **k):
        raise SolverError("injected: Clarabel crashed")
    monkeypatch.setattr(CLARABEL, "solve_via_data", broken)
    scs = _count(monkeypatch, SCS)
    res = cl.synthesize(prob, L, uncertainty=UNC, gamma=0.5, tau=0.5)
    assert scs, "SCS (the last entry of the chain) was never tried"
    _certified(res, prob)
    assert res.cost == pytest.approx(reference.cost, rel=1e-3)


def test_inaccurate_status_with_a_violating_point_is_not_accepted(prob, monkeypatch):
    # The status word here is the test's own injection (the same on every processor), and the
    # verdict is _certified's numpy residuals. The robust cut loop keeps an inaccurate answer
    # only when its numpy re-check certifies it (sls/solver.py, "Inaccurate answers";
    # tests/test_certifiable.py injects inaccurate answers with good points): here Clarabel's
    # point is also corrupted, so it must be rejected and what is returned instead (SCS's)
    # must meet the certificate. The near-infeasibility probe before SCS solves with Clarabel
    # too, so it reads the injected word, never "infeasible", and cannot stop the chain.
    original = CLARABEL.invert

    def inaccurate(self, solution, inverse_data):
        out = original(self, solution, inverse_data)
        out.status = s.OPTIMAL_INACCURATE
        return out
    monkeypatch.setattr(CLARABEL, "invert", inaccurate)
    _corrupting(CLARABEL, monkeypatch)
    scs = _count(monkeypatch, SCS)
    res = cl.synthesize(prob, L, uncertainty=UNC, gamma=0.5, tau=0.5)
    assert scs
    _certified(res, prob)


def _corrupting(cls, monkeypatch):
    """Make ``cls`` return a point far from its solution (every variable tripled)."""
    original = cls.invert

    def corrupt(self, solution, inverse_data):
        out = original(self, solution, inverse_data)
        out.primal_vars = {k: 3.0 * np.asarray(v) + 1.0 for k, v in out.primal_vars.items()}
        return out
    monkeypatch.setattr(cls, "invert", corrupt)


def test_violating_point_is_rejected_and_retried(prob, monkeypatch):
    _corrupting(CLARABEL, monkeypatch)
    scs = _count(monkeypatch, SCS)
    res = cl.synthesize(prob, L, uncertainty=UNC, gamma=0.5, tau=0.5)
    assert scs
    _certified(res, prob)


@pytest.mark.parametrize("robust", [True, False], ids=["robust", "nominal"])
def test_when_every_solver_fails_nothing_is_returned(prob, monkeypatch, robust):
    _corrupting(CLARABEL, monkeypatch)
    _corrupting(SCS, monkeypatch)
    kw = dict(uncertainty=UNC, gamma=0.5, tau=0.5) if robust else {}
    with pytest.raises(cl.SolverFailedError, match="violating the constraints") as info:
        cl.synthesize(prob, L, **kw)
    assert "CLARABEL" in str(info.value) and "SCS" in str(info.value)


def _failing_above(monkeypatch, tau_fail):
    """Make every solve of the tau search fail (SolverFailedError) at tau >= tau_fail."""
    from cslqr_lib.sls import synthesis
    numbers, solve = synthesis.Design.numbers, synthesis.Design.solve
    failed = []

    def loading(self, tau=0.0, level=None):
        self.injected_tau = tau
        return numbers(self, tau, level)

    def failing(self, nums, **kw):
        if self.injected_tau >= tau_fail:
            failed.append(self.injected_tau)
            raise cl.SolverFailedError("injected: every solver returned optimal_inaccurate")
        return solve(self, nums, **kw)
    monkeypatch.setattr(synthesis.Design, "numbers", loading)
    monkeypatch.setattr(synthesis.Design, "solve", failing)
    return failed


def test_failing_tau_bounds_the_search_like_an_infeasible_one(prob, monkeypatch):
    free = cl.synthesize(prob, L, uncertainty=UNC)
    failed = _failing_above(monkeypatch, 0.75 * free.tau)
    res = cl.synthesize(prob, L, uncertainty=UNC)
    assert failed and res.info["tau_failures"]
    assert res.tau < 0.75 * free.tau                   # the answer comes from where solves worked
    assert res.bound >= free.bound * (1 - 1e-4)   # certified, maybe worse
    _certified(res, prob)


def test_search_where_every_tau_fails_raises_solver_failed(prob, monkeypatch):
    _failing_above(monkeypatch, 0.0)
    with pytest.raises(cl.SearchInconclusiveError, match="infeasibility not proven") as info:
        cl.synthesize(prob, L, uncertainty=UNC)
    assert isinstance(info.value, cl.SolverFailedError)      # still a failed solve
    assert "every solver failed at tau" in str(info.value)
