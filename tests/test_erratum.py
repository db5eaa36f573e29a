"""errata.md, erratum 1 (cslqr_lib.theory.erratum, cslqr_lib.analysis.model_errors) and Theorem 3.1 on sampled true systems."""
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis import closed_loop, model_errors as delta
from cslqr_lib.theory import counterexample, erratum


@pytest.fixture(scope="module")
def robust(di, di_prob):
    unc = cl.Uncertainty.uniform(0.03)
    est = cl.perturb(di, unc, rng=np.random.default_rng(0))
    return cl.synthesize(di_prob.replace(system=est), L=12, uncertainty=unc, gamma=0.6, tau=0.6), unc


def test_true_response_two_ways(robust):
    """Phi (I + delta_L)^{-1} by series division equals the state-space closed loop."""
    res, unc = robust
    dA, dB = delta.vertex_errors(2, 1, unc)[5]
    true = delta.shifted(res.problem.system, dA, dB)
    px, pu = delta.true_response(res.phi_x, res.phi_u, res.V, dA, dB, 40)
    qx, qu = closed_loop.responses(res.controller(), true, 40)
    assert np.allclose(px, qx, atol=1e-10) and np.allclose(pu, qu, atol=1e-10)


def test_printed_l1_bound_is_exceeded_but_sound_holds(robust):
    res, unc = robust
    c = erratum.compare_l1(res.phi_x, res.phi_u, res.V, unc)
    assert c.printed < c.realised <= c.sound * (1 + 1e-12)
    assert c.printed_is_violated
    assert c.sound <= 2 * c.printed + 1e-12
    dA, dB = c.worst_error
    assert delta.in_budget(dA, dB, unc)


def test_scalar_case_sum_is_attained():
    """n = d = 1, aligned signs: ||Delta_A phi_x + Delta_B phi_u||_L1 = eA ||phi_x|| + eB ||phi_u||."""
    phi_x = np.array([[[1.0]], [[0.5]], [[0.25]]])
    phi_u = np.array([[[-0.4]], [[-0.2]], [[-0.1]]])
    unc = cl.Uncertainty.uniform(0.1)
    c = erratum.compare_l1(phi_x, phi_u, None, unc)
    assert c.sound == pytest.approx(0.1 * 1.75 + 0.1 * 0.7)
    assert c.realised == pytest.approx(c.sound)
    assert c.printed == pytest.approx(0.175)


def test_vertex_errors_are_on_the_budget(di):
    unc = cl.Uncertainty(eps_A_2=0.05, eps_B_2=0.02, eps_A_inf=0.04, eps_B_inf=0.03)
    errs = delta.vertex_errors(2, 1, unc)
    assert len(errs) == (2 * 4) * (2 * 2)
    for dA, dB in errs:
        assert delta.in_budget(dA, dB, unc)
        assert np.abs(dA).max() == pytest.approx(0.04) and np.abs(dB).max() == pytest.approx(0.02)


def test_sound_controller_stays_in_its_tube_on_vertex_systems(robust):
    """Theorem 3.1 with the sound bound, checked exactly: every vertex true system keeps the
    worst case inside the tightened tube G^tau (uses at most all of the tightening) and inside b."""
    res, unc = robust
    tight = counterexample.tightest_problem(res)
    for dA, dB in delta.vertex_errors(2, 1, unc):
        m = counterexample.margins(tight, delta.shifted(res.problem.system, dA, dB), T=200)
        assert m.stable and m.tightening_used <= 1 + 1e-9 and m.utilisation <= 1 + 1e-9
        assert not m.leaves_tube and not m.violated


def test_tightest_problem_is_active(robust):
    res, _ = robust
    tight = counterexample.tightest_problem(res)
    assert np.all(tight.problem.X.b <= res.problem.X.b + 1e-12)
    m = counterexample.margins(tight, res.problem.system, T=200)
    assert m.utilisation < 1                           # the design model has slack ...
    assert 0 < m.tightening_used <= 1                 # ... the tail V alone uses some of the tightening


def test_search_reports_consistently(robust):
    res, unc = robust
    rep = counterexample.search_violation(counterexample.tightest_problem(res), n_random=4, n_starts=1, maxfev=15)
    assert rep.n_checked >= 32 + 4
    assert set(rep.by_stage) == {"vertices", "random", "optimised"}
    assert rep.best_utilisation == pytest.approx(max(u for u, _ in rep.by_stage.values()))
    assert delta.in_budget(*rep.best_error, unc) and delta.in_budget(*rep.tightening_error, unc)
    assert 0 < rep.best_tightening_used <= 1 and not rep.tube_exit_found
    assert not rep.violation_found                      # sound bound: Theorem 3.1 holds


def test_feasibility_limits(di_prob):
    """With the sound bound the L1 term rules out smaller eps than with the printed one."""
    p = erratum.feasibility_limit(di_prob, 10, paper_l1=True, tol=1e-3)
    s = erratum.feasibility_limit(di_prob, 10, paper_l1=False, tol=1e-3)
    assert 0 < s < p
    assert erratum.smallest_tau_curve(di_prob, 10, [s - 2e-3], False)[0] < 1
    assert erratum.smallest_tau_curve(di_prob, 10, [s + 2e-3], False)[0] >= 1
    with pytest.raises(ValueError, match="eps_hi"):
        erratum.feasibility_limit(di_prob, 10, eps_hi=0.01)


def test_margins_rejects_excitation(robust, di_prob):
    res, unc = robust
    import dataclasses
    with pytest.raises(ValueError, match="sigma_eta"):
        counterexample.margins(dataclasses.replace(res, sigma_eta=0.1), di_prob.system)


def test_smallest_gamma_bounds_every_feasible_gamma(robust, di_prob):
    res, unc = robust
    g_min = erratum.smallest_gamma(res.problem, unc, res.L)
    assert 0 < g_min <= res.gamma + 1e-6
    # eps = 0.1 on the true double integrator: the H-infinity family alone is infeasible
    assert erratum.smallest_gamma(di_prob, cl.Uncertainty.uniform(0.1), 10) > 1


def test_hinf_limit_is_where_smallest_gamma_crosses_one(di_prob):
    lim = erratum.feasibility_limit(di_prob, 6, family="Hinf", eps_hi=0.2, tol=2e-3)
    g = [erratum.smallest_gamma(di_prob, cl.Uncertainty.uniform(e), 6) for e in (lim - 3e-3, lim + 3e-3)]
    assert g[0] < 1 <= g[1]
    with pytest.raises(ValueError, match="family"):
        erratum.feasibility_limit(di_prob, 6, family="H2")


def test_share_of_tightening():
    num, den = np.array([0.0, 1.0, 2.0, -1.0, 1.0]), np.array([0.0, 2.0, 1.0, 1.0, 0.0])
    assert counterexample._share(num, den).tolist() == [0.0, 0.5, 2.0, 0.0, np.inf]
