"""The additive-disturbance alternative of Appendix B (cslqr_lib.sls.additive)."""
import math

import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.sls import additive as ad
from cslqr_lib.theory import estimation as es
from cslqr_lib.sls.norms import stack_taps

U = cl.Polytope.box(1, 4.0)


@pytest.fixture(scope="module")
def est_unc():
    unc = cl.Uncertainty.uniform(0.02)
    return cl.perturb(cl.double_integrator(), unc, rng=np.random.default_rng(0)), unc


def _prob(est, r_x, x0):
    return cl.ConstrainedLQR(system=est, Q=np.eye(2), R=np.eye(1), X=cl.Polytope.box(2, r_x),
                             U=U, x0=np.asarray(x0, dtype=float), sigma_w=0.1)


def test_additive_sigma_w(est_unc):
    est, unc = est_unc
    assert ad.additive_sigma_w(_prob(est, 8.0, [0, 0]), unc) == pytest.approx(0.1 + 0.02 * 8 + 0.02 * 4)


def test_synthesis_is_b1(est_unc):
    from cslqr_lib.sls.loop import FEAS_TOL, V_TOL
    est, unc = est_unc
    p = _prob(est, 8.0, [2.0, 0.0])
    res = ad.synthesize_additive(p, 15, unc)
    s = res.info["additive"]["sigma_w_tilde"]
    assert s == pytest.approx(0.34) and res.sigma_w_eff == pytest.approx(s)
    assert np.abs(res.V).max() <= V_TOL + FEAS_TOL and res.tau == 0.0   # V = 0, as the engine checks it
    # Proposition 2.1's polytopes with sigma_w~ hold (G^eps of (B.1)) ...
    gx = cl.worst_case_values(p.X.F, res.phi_x, p.x0, s, start_k=1)
    gu = cl.worst_case_values(p.U.F, res.phi_u, p.x0, s, start_k=0)
    assert np.all(gx <= p.X.b + 1e-6) and np.all(gu <= p.U.b + 1e-6)
    # ... and the H-infinity constraint (gamma is a certified upper bound: above the norm's lower bound).
    lower = cl.hinf_bounds(stack_taps(res.phi_x, res.phi_u, 0.02, 0.02))[0]
    assert np.sqrt(2) * lower <= res.gamma <= np.sqrt(2) * lower * (1 + 1e-3)
    # Fixed gamma is honoured too.
    assert ad.synthesize_additive(p, 15, unc, gamma=0.5).gamma == pytest.approx(0.5)


def test_theorem_b1_no_violation_on_true_systems(est_unc):
    est, unc = est_unc
    p = _prob(est, 8.0, [2.0, 0.0])
    res = ad.synthesize_additive(p, 15, unc)
    rng = np.random.default_rng(7)
    for i in range(8):
        true = cl.sample_in_uncertainty(est, unc, rng=rng)
        w = 0.1 * rng.choice([-1.0, 1.0], size=(20, 200, 2))
        x, u = es.simulate_batch(true, res, p.x0, w)
        assert np.abs(x).max() <= 8.0 and np.abs(u).max() <= 4.0
        sx, su = es.worst_case_peaks(res, true, p.X, p.U, p.x0, 0.1, 0.0)
        assert sx <= 1.0 and su <= 1.0


def test_infeasible_additive_names_the_family(est_unc):
    est, unc = est_unc
    with pytest.raises(cl.InfeasibleError) as info:
        ad.synthesize_additive(_prob(est, 2.0, [0, 0]), 15, unc)
    assert info.value.family == "additive polytope G^eps" and "sigma_w" in str(info.value)


def test_switch_condition_arithmetic(est_unc):
    est, unc = est_unc
    sw = ad.switch_condition(0.5, _prob(est, 8.0, [2.0, 0.0]), unc)
    assert sw.sls_term == pytest.approx(2.0) and sw.additive_term == pytest.approx(0.24)
    assert sw.additive_preferred
    sw0 = ad.switch_condition(0.5, _prob(est, 8.0, [0.0, 0.0]), unc)
    assert sw0.sls_term == pytest.approx(0.1) and not sw0.additive_preferred
    assert ad.switch_condition(1.0, _prob(est, 8.0, [0, 0]), unc).sls_term == math.inf


def test_compare_reductions_each_wins_somewhere(est_unc):
    est, unc = est_unc
    small = ad.compare_reductions(_prob(est, 2.0, [0.0, 0.0]), 15, unc)       # small set, x0 = 0
    assert small.winner == "sls" and not small.switch.additive_preferred
    assert small.tau_source == "tau_hat"
    offset = ad.compare_reductions(_prob(est, 8.0, [2.0, 0.0]), 15, unc)      # large x0
    assert offset.winner == "additive" and offset.switch.additive_preferred
    assert offset.tau_source == "tau_min" and math.isinf(offset.sls_bound)


def test_reduction_map_shape(est_unc):
    est, unc = est_unc
    g = ad.reduction_map(_prob(est, 8.0, [0, 0]), 15, unc, [2.0, 8.0], [0.0, 4.0])
    assert len(g) == 2 and len(g[0]) == 2 and g[1][0] is None
    with pytest.raises(ValueError, match="x0_direction"):
        ad.reduction_map(_prob(est, 8.0, [0, 0]), 15, unc, [8.0], [0.0], x0_direction=[2.0, 0.0])
