"""cl.largest_certifiable_eps (issue 17): the largest uniform model error with a certificate
(3.6), bracketed by a certified design and a proof of infeasibility.

The real engine on the double integrator (the cheap plant of the library; every plant at paper
scale in benchmarks/plants.py), and the bisection's bookkeeping on a fake engine whose answers
are known: a window where the engine can neither certify nor prove is reported as not proven."""
import contextlib
import io
import math
import re
from pathlib import Path

import numpy as np
import pytest

import cslqr_lib as cl
import cslqr_lib.sls.certifiable as certifiable
import cslqr_lib.sls.search as search
from cslqr_lib.model import plants
from cslqr_lib.sls.loop import FEAS_TOL
from cslqr_lib.sls.certifiable import feasible_design

L = 6


README = Path(__file__).resolve().parents[1] / "README.md"


def readme_snippet():
    """The python block of README's 'Will it certify?' subsection."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("### Will it certify?"):]
    return re.search(r"^```python\n(.*?)^```", section, re.S | re.M).group(1)


@pytest.fixture(scope="module")
def di_bracket():
    """The README's snippet as written (the double integrator at L = 6): its prob and r."""
    ns = {}
    with contextlib.redirect_stdout(io.StringIO()) as out:
        exec(readme_snippet(), ns)
    assert "CertifiableEps(eps=" in out.getvalue()
    assert ns["r"].L == L and np.array_equal(ns["prob"].x0, plants.double_integrator_plant().x0)
    return ns["prob"], ns["r"]


def test_design_at_095_certified_and_105_proven_infeasible(di_bracket):
    prob, r = di_bracket
    assert r.proven and r.design is not None and 0 < r.eps < r.eps_infeasible
    assert r.eps_infeasible <= (1 + certifiable.RTOL) * r.eps * (1 + 1e-12)
    assert r.eps < r.eps_l1 and r.proof and r.family.startswith("state/input polytope")
    res = cl.synthesize(prob, L, uncertainty=cl.Uncertainty.uniform(0.95 * r.eps))
    assert res.l1 <= res.tau + FEAS_TOL and res.gamma < 1
    with pytest.raises(cl.InfeasibleError) as info:
        cl.synthesize(prob, L, uncertainty=cl.Uncertainty.uniform(1.05 * r.eps))
    assert info.value.proof


def test_the_design_is_certified_at_its_eps_by_numpy(di_bracket):
    # The eps-dependent terms of (3.6) evaluated on the returned responses, independently of
    # the solver: the L1 term at eps is below tau, the H-infinity term below gamma < 1.
    _, r = di_bracket
    res, e = r.design, r.eps
    assert res.uncertainty == cl.Uncertainty.uniform(e)
    l1 = cl.l1_robustness(res.phi_x, res.phi_u, res.V, e, e)
    assert l1 <= res.tau + FEAS_TOL
    stacked = np.concatenate([res.phi_x, res.phi_u], axis=1)
    lower, upper, _ = cl.hinf_bounds(stacked)
    v = np.linalg.norm(res.V, 2)
    assert math.sqrt(2) * e * upper + v < 1                 # the H-infinity term, certified
    assert math.sqrt(2) * e * lower + v <= res.gamma        # the engine's gamma is not below it


def test_repr_is_short_and_says_proven(di_bracket):
    _, r = di_bracket
    text = repr(r)
    assert len(text) < 300 and "proven" in text and "NOT" not in text
    assert r.ratio == pytest.approx(r.eps_infeasible / r.eps)
    assert all(outcome in ("certified", "infeasible", "unsettled") for _, outcome, _ in r.probes)


class _FakeEngine:
    """Certifies below ``a``, cannot decide in ``[a, b)``, proves infeasibility from ``b``."""

    def __init__(self, a, b):
        self.a, self.b, self.calls, self.optimised = a, b, [], []

    def synthesize(self, prob, L, uncertainty, sigma_eta):
        e = uncertainty.eps_A_inf
        self.calls.append(e)
        if e < self.a:
            return ("design", e)
        if e < self.b:
            raise cl.SearchInconclusiveError(f"unsettled at {e}")
        raise cl.InfeasibleError(f"infeasible at {e}", family="fake family", proof="fake proof")

    def optimise(self, prob, L, uncertainty, sigma_eta):
        """The final synthesis at the certified end: the optimised design there."""
        e = uncertainty.eps_A_inf
        self.optimised.append(e)
        return ("optimised", e)


def _fake(monkeypatch, a, b, l1=0.5):
    engine = _FakeEngine(a, b)
    monkeypatch.setattr(certifiable, "feasible_design", engine.synthesize)    # the probes
    monkeypatch.setattr(certifiable, "synthesize", engine.optimise)           # the design kept
    # smallest_tau linear in eps with slope 1/l1: the L1 threshold is l1
    monkeypatch.setattr(certifiable, "smallest_tau", lambda prob, unc, L: unc.eps_A_inf / l1)
    return engine


def test_bisection_brackets_a_decided_edge(monkeypatch, di_bracket):
    engine = _fake(monkeypatch, 0.0123, 0.0123)
    r = certifiable.largest_certifiable_eps(di_bracket[0], 5)
    assert r.proven and r.eps < 0.0123 <= r.eps_infeasible <= 1.04 * r.eps
    assert r.eps_l1 == pytest.approx(0.5) and r.family == "fake family"
    assert len(engine.calls) <= certifiable.MAX_PROBES
    assert r.design == ("optimised", r.eps) and engine.optimised == [r.eps] and r.optimised


def test_an_unsettled_window_is_not_called_proven(monkeypatch, di_bracket):
    _fake(monkeypatch, 0.01, 0.02)
    r = certifiable.largest_certifiable_eps(di_bracket[0], 5)
    assert not r.proven and r.unsettled
    assert r.eps < 0.01 and r.eps_infeasible >= 0.02       # each end is what it claims
    assert all(r.eps < u < r.eps_infeasible for u in r.unsettled)
    assert "NOT proven" in repr(r)


def test_no_design_at_any_eps_and_none_at_zero_is_proven(monkeypatch, di_bracket):
    # infeasible everywhere, eps = 0 included: proven nowhere, by the proof at eps = 0
    engine = _fake(monkeypatch, 0.0, 0.0)
    r = certifiable.largest_certifiable_eps(di_bracket[0], 5, max_probes=30)
    assert r.eps == 0.0 == r.eps_infeasible and r.design is None and r.proven and r.nowhere
    assert engine.calls[-1] == 0.0 and r.probes[-1][:2] == (0.0, "infeasible")
    assert r.ratio == math.inf and "proven infeasible at eps = 0" in repr(r)


def test_no_design_above_the_floor_but_feasible_at_zero_is_not_proven(monkeypatch, di_bracket):
    _fake(monkeypatch, 1e-12, 1e-12)
    r = certifiable.largest_certifiable_eps(di_bracket[0], 5, max_probes=30)
    assert r.eps == 0.0 and r.design is None and not r.proven and not r.nowhere
    assert 0 < r.eps_infeasible < certifiable.EPS_FLOOR * certifiable.STEP_DOWN
    assert r.probes[-1][:2] == (0.0, "certified")


def test_a_nominal_proof_sends_the_search_to_zero_at_once(monkeypatch, di_bracket):
    # the first probe finds even the nominal problem infeasible: eps = 0 is tried next and its
    # proof ends the search (no walk down to the floor)
    engine = _fake(monkeypatch, 0.0, 0.0)

    def nominal(prob, L, uncertainty, sigma_eta):
        engine.calls.append(uncertainty.eps_A_inf)
        raise cl.InfeasibleError("nominal", family="state/input polytope G_x, G_u (nominal): "
                                 "state rows", proof="fake proof")
    monkeypatch.setattr(certifiable, "feasible_design", nominal)
    r = certifiable.largest_certifiable_eps(di_bracket[0], 5)
    assert r.nowhere and r.proven and len(engine.calls) == 2 and engine.calls[1] == 0.0


def test_l1_threshold_is_the_lp_edge(di_bracket):
    prob, r = di_bracket
    t_hi = cl.smallest_tau(prob, cl.Uncertainty.uniform(r.eps_l1), L)
    t_lo = cl.smallest_tau(prob, cl.Uncertainty.uniform(r.eps_l1 / (1 + 2 * certifiable.LP_RTOL)), L)
    assert t_hi >= 1 > t_lo


# The feasibility probes (module docstring of cslqr_lib.sls.certifiable): the same bracket as
# full syntheses, the design at .eps the optimised one, and no infeasibility without a proof.

#: The brackets of the graph Laplacian at L = 3 with every probe a full synthesize (measured on
#: the commit before the feasibility probes, and by optimise_probes=True): (eps, eps_infeasible).
LAPLACIAN_L3 = (0.16004, 0.16532)


def test_feasibility_probes_give_the_bracket_of_full_syntheses(di_bracket):
    prob, r = di_bracket
    full = cl.largest_certifiable_eps(prob, L, optimise_probes=True)
    assert full.proven and r.proven
    assert r.eps == pytest.approx(full.eps, rel=certifiable.RTOL)
    assert r.eps_infeasible == pytest.approx(full.eps_infeasible, rel=certifiable.RTOL)
    assert r.family == full.family
    assert r.optimised and full.optimised


def test_laplacian_bracket_is_the_one_of_full_syntheses():
    prob = plants.graph_laplacian().problem()
    r = cl.largest_certifiable_eps(prob, 3)
    assert r.proven and r.optimised
    assert r.eps == pytest.approx(LAPLACIAN_L3[0], rel=certifiable.RTOL)
    assert r.eps_infeasible == pytest.approx(LAPLACIAN_L3[1], rel=certifiable.RTOL)


def test_the_design_at_eps_is_a_fresh_synthesis_there(di_bracket):
    prob, r = di_bracket
    fresh = cl.synthesize(prob, L, uncertainty=cl.Uncertainty.uniform(r.eps))
    res = r.design
    assert r.optimised and res.info["tau_search"]["stop"] != "first feasible"
    assert res.tau == pytest.approx(fresh.tau, rel=1e-6)
    assert res.bound == pytest.approx(fresh.bound, rel=1e-4)        # FINAL_RTOL
    assert res.gamma == pytest.approx(fresh.gamma, rel=1e-4)
    assert np.allclose(res.phi_x, fresh.phi_x, atol=1e-5)
    assert np.allclose(res.phi_u, fresh.phi_u, atol=1e-5)


def test_the_infeasible_end_carries_its_proof(di_bracket):
    prob, r = di_bracket
    with pytest.raises(cl.InfeasibleError) as info:
        feasible_design(prob, L, cl.Uncertainty.uniform(r.eps_infeasible))
    assert info.value.proof and "proven empty" in info.value.proof
    assert info.value.family == r.family and r.proof == info.value.proof


def test_far_above_the_edge_one_relaxation_proves_the_whole_window(di_bracket):
    # The first probe, just below the L1 edge: R(tau_min, 1) proven infeasible covers every
    # tau at once, no exact evaluation needed
    prob, r = di_bracket
    eps = r.eps_l1 / (1 + certifiable.RTOL) ** 0.5
    assert r.probes[0][:2] == (pytest.approx(eps), "infeasible")
    with pytest.raises(cl.InfeasibleError) as info:
        feasible_design(prob, L, cl.Uncertainty.uniform(eps))
    assert info.value.proof.startswith("1 intervals covering")


def test_the_probe_design_is_certified_at_some_tau(di_bracket):
    prob, r = di_bracket
    e = 0.95 * r.eps
    res = feasible_design(prob, L, cl.Uncertainty.uniform(e))
    assert res.info["tau_search"]["stop"] == "first feasible"
    assert cl.l1_robustness(res.phi_x, res.phi_u, res.V, e, e) <= res.tau + FEAS_TOL
    stacked = np.concatenate([res.phi_x, res.phi_u], axis=1)
    _, upper, _ = cl.hinf_bounds(stacked)
    assert math.sqrt(2) * e * upper + np.linalg.norm(res.V, 2) < 1


def test_no_infeasibility_without_a_proof(monkeypatch, di_bracket):
    # Every relaxation R(a, b) fails to solve: nothing can prove the window empty, so the probe
    # just above the edge (every exact evaluation infeasible) must not claim infeasibility.
    prob, r = di_bracket
    monkeypatch.setattr(search.TauSearch, "relax", lambda self, a, b, *args, **kw: math.nan)
    with pytest.raises(cl.SearchInconclusiveError):
        feasible_design(prob, L, cl.Uncertainty.uniform(r.eps_infeasible))
    out = cl.largest_certifiable_eps(prob, L, max_probes=2)
    assert out.eps_infeasible == out.eps_l1 and out.family == "L1 robustness (tau)"
    assert out.unsettled and not out.proven


def _counted_solves(monkeypatch, inaccurate):
    """Count every cvxpy solve; with ``inaccurate``, every optimal answer of the cut-adding
    Clarabel interface is reported as ``optimal_inaccurate`` (what Clarabel's AlmostSolved gives
    on the 12-state quadrotor at L = 20: residuals 1e-11, duality gap 3e-7 against 1e-8)."""
    import cvxpy as cp
    calls = []
    original = cp.Problem.solve

    def solve(self, *args, **kwargs):
        out = original(self, *args, **kwargs)
        name = getattr(kwargs.get("solver"), "name", lambda: str(kwargs.get("solver")))()
        calls.append(name)
        if inaccurate and name == "CSLQR_CLARABEL" and self.status == cp.OPTIMAL:
            self._status = cp.OPTIMAL_INACCURATE
        return out
    monkeypatch.setattr(cp.Problem, "solve", solve)
    return calls


def test_an_inaccurate_answer_the_recheck_certifies_ends_the_chain(monkeypatch, di_bracket):
    # The cut loop certifies its points itself (dynamics re-imposed, numpy re-check, certified
    # H-infinity bracket), so an answer the solver calls inaccurate but that passes is taken:
    # the probe costs the solves it costs with optimal answers, where the chain used to go on
    # to two more Clarabel entries, the near-infeasibility check and SCS at every cut round
    # (on the quadrotor: 14+ CPU minutes without finishing one probe).
    # The status word is the test's own injection, set only on answers Clarabel called optimal,
    # so both runs take the same path on any processor; the verdicts are numpy residuals and
    # the certified bracket, and the solve counts are compared with this processor's own run
    # with the words left alone (SCS no more often than there).
    prob, r = di_bracket
    e = 0.95 * r.eps
    with monkeypatch.context() as m:
        exact = _counted_solves(m, inaccurate=False)
        feasible_design(prob, L, cl.Uncertainty.uniform(e))
    inexact = _counted_solves(monkeypatch, inaccurate=True)
    res = feasible_design(prob, L, cl.Uncertainty.uniform(e))
    assert len(inexact) <= len(exact) + 2
    assert inexact.count("CSLQR_SCS") <= exact.count("CSLQR_SCS")
    assert cl.l1_robustness(res.phi_x, res.phi_u, res.V, e, e) <= res.tau + FEAS_TOL
    _, upper, _ = cl.hinf_bounds(np.concatenate([res.phi_x, res.phi_u], axis=1))
    assert math.sqrt(2) * e * upper + np.linalg.norm(res.V, 2) < 1
    # the relaxation's value is lowered by Clarabel's own duality gap: still a lower bound
    assert res.lower <= res.bound * (1 + 1e-9)
