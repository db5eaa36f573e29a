"""Largest feasible excitation (Figure 2b): cslqr_lib.sls.excitation against cl.synthesize."""
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.sls import constraints as cons
from cslqr_lib.sls.excitation import largest_sigma_eta, supported_sigma_eta
from cslqr_lib.model import section6 as setting

L = 15


def _prob(eps, r_x=8.0, seed=0):
    return setting.problem(setting.estimate(eps, seed), r_x=r_x), setting.uncertainty(eps)


@pytest.fixture(scope="module")
def case():
    prob, unc = _prob(0.01)
    return prob, unc, largest_sigma_eta(prob, unc, L)


def test_synthesize_agrees_at_the_boundary(case):
    """Just below the returned value (3.6) is feasible at the returned tau; just above,
    no tau of a fine grid is."""
    prob, unc, r = case
    res = cl.synthesize(prob, L, uncertainty=unc, tau=r.tau * (1 + 1e-9), sigma_eta=r.sigma_eta * 0.999)
    assert res.gamma < 1 and res.l1 <= r.tau * (1 + 1e-6)
    taus = np.linspace(r.tau * 0.999, 0.95, 10)
    for tau in taus:
        with pytest.raises(cl.InfeasibleError):
            cl.synthesize(prob, L, uncertainty=unc, tau=float(tau), sigma_eta=r.sigma_eta * 1.01)


def test_certificate_in_numpy(case):
    """The responses meet every constraint family of (3.6) at the returned sigma_eta."""
    prob, unc, r = case
    beta = np.linalg.norm(prob.system.B, np.inf) + unc.eps_B_inf
    sig_eff = prob.sigma_w + beta * r.sigma_eta
    assert sig_eff == pytest.approx(r.sigma_w_eff)
    l1 = cons.l1_robustness(r.phi_x, r.phi_u, r.V, unc.eps_A_inf, unc.eps_B_inf)
    assert l1 <= r.tau + 1e-12
    c_tau = r.tau / (1 - r.tau) * sig_eff
    x0 = np.zeros(2)
    vx = cons.worst_case_values(prob.X.F, r.phi_x, x0, sig_eff, c_tau, start_k=1)
    vu = cons.worst_case_values(prob.U.F, r.phi_u, x0, sig_eff, c_tau, start_k=0)
    assert vx.max() <= prob.X.b.max() * (1 + 1e-9)
    assert vu.max() <= (prob.U.b - r.sigma_eta).max() * (1 + 1e-9)
    assert max(vx.max() / 8.0, vu.max() / (4.0 - r.sigma_eta)) == pytest.approx(1.0, abs=1e-6)  # tight
    G = np.concatenate([unc.eps_A_2 * r.phi_x, unc.eps_B_2 * r.phi_u], axis=1)
    assert np.sqrt(2) * cl.hinf_norm(G) + np.linalg.norm(r.V, 2) <= r.gamma * (1 + 1e-3) < 1
    again, _ = supported_sigma_eta(prob, unc, r.phi_x, r.phi_u, r.V)
    assert again == pytest.approx(r.sigma_eta, rel=1e-12)


def test_grows_with_state_box_and_shrinks_with_eps():
    vals = {}
    for eps in (0.001, 0.03):
        for r_x in (3.0, 8.0):
            prob, unc = _prob(eps, r_x)
            vals[eps, r_x] = largest_sigma_eta(prob, unc, L).sigma_eta
    assert vals[0.001, 3.0] < vals[0.001, 8.0] and vals[0.03, 3.0] < vals[0.03, 8.0]
    assert vals[0.03, 3.0] < vals[0.001, 3.0] and vals[0.03, 8.0] < vals[0.001, 8.0]
    assert vals[0.001, 8.0] == pytest.approx(0.5586, abs=2e-3)     # measured; Fig. 1a needs 0.5


def test_printed_bound_allows_more(case):
    prob, unc, r = case
    assert largest_sigma_eta(prob, unc, L, paper_l1=True).sigma_eta > r.sigma_eta


def test_fixed_tau_is_a_lower_bound(case):
    prob, unc, r = case
    from cslqr_lib.sls.loop import FEAS_TOL
    fixed = largest_sigma_eta(prob, unc, L, tau=0.5)
    assert fixed.sigma_eta <= r.sigma_eta + 1e-9
    assert fixed.tau <= 0.5 + FEAS_TOL              # the L1 term, to the engine's numpy re-check


def test_errors():
    prob, unc = _prob(0.01)
    with pytest.raises(ValueError, match="x0 = 0"):
        largest_sigma_eta(prob.replace(x0=np.array([0.1, 0.0])), unc, L)
    with pytest.raises(ValueError, match="zero"):
        largest_sigma_eta(prob, cl.Uncertainty.uniform(0.0), L)
    small, unc = _prob(0.01, r_x=1.0)
    with pytest.raises(cl.InfeasibleError) as err:
        largest_sigma_eta(small, unc, L)
    assert "polytope" in err.value.family
    with pytest.raises(cl.InfeasibleError) as err:
        largest_sigma_eta(*_prob(0.1), L)
    assert err.value.family == "L1 robustness (tau)"


def test_window_proven_empty_by_the_search_itself():
    """Large 2-norm budgets: no tau meets the H-infinity level, no probe is feasible and the
    relaxations of the excitation program prove every tau empty; that proof is (3.6)'s at
    sigma_eta = 0 (this program's feasible set contains it), reported without a second search."""
    prob, _ = _prob(0.01)
    unc = cl.Uncertainty(0.6, 0.6, 0.01, 0.01)
    with pytest.raises(cl.InfeasibleError) as err:
        largest_sigma_eta(prob, unc, L)
    assert "even with sigma_eta = 0" in str(err.value)
    assert "intervals covering" in err.value.proof
    # the family that cl.synthesize(prob, L, uncertainty=unc) names (measured: its own search)
    assert err.value.family == "state/input polytope G^tau: state and input rows"
