"""The engine on plants larger than the double integrator: every optimised result is certified
(H-infinity upper bound, polytopes, L1) and no worse than a coarse grid solved by the
engine-independent Gram-LMI formulation (cslqr_lib.analysis.lmi). Speed is measured in
benchmarks/scaling.py, not here."""
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis.lmi import synthesize_lmi
from cslqr_lib.model.plants import box_problem, random_plant
from cslqr_lib.sls.constraints import max_violation, tightening
from cslqr_lib.sls.loop import FEAS_TOL

L = 8
# A certified but possibly suboptimal result warns (RuntimeWarning): on these plants it must not.
pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


def _problem(n, d, seed):
    """A displaced start (the tightening binds, so tau matters) on a random plant."""
    true = random_plant(n, d, seed)
    unc = cl.Uncertainty.uniform(0.01)
    direction = np.random.default_rng(100 + seed).uniform(-1, 1, n)
    prob = box_problem(cl.perturb(true, unc, rng=seed), x0=5.0 * direction / np.abs(direction).max())
    return prob, unc


@pytest.fixture(scope="module", params=[(3, 2, 0), (4, 2, 1)], ids=["3x2", "4x2"])
def case(request):
    n, d, seed = request.param
    prob, unc = _problem(n, d, seed)
    return prob, unc, cl.synthesize(prob, L, uncertainty=unc)


def test_optimised_result_is_certified(case):
    prob, unc, res = case
    G = np.concatenate([unc.eps_A_2 * res.phi_x, unc.eps_B_2 * res.phi_u], axis=1)
    _, upper, _ = cl.hinf_bounds(G, rtol=1e-6)
    assert np.sqrt(2) * upper + np.linalg.norm(res.V, 2) <= res.gamma * (1 + 1e-6) < 1
    c_tau = tightening(res.tau, res.sigma_w_eff, prob.x0)
    assert max_violation(prob.X.F, prob.X.b, res.phi_x, prob.x0, res.sigma_w_eff, c_tau, 1) <= FEAS_TOL
    assert max_violation(prob.U.F, prob.U.b, res.phi_u, prob.x0, res.sigma_w_eff, c_tau, 0) <= FEAS_TOL
    assert res.l1 <= res.tau + FEAS_TOL          # the engine's numpy re-check (sls/loop.py)
    A, B = prob.system.A, prob.system.B
    assert np.allclose(res.phi_x[1:], A @ res.phi_x[:-1] + B @ res.phi_u[:-1], atol=1e-12)
    assert res.bound == pytest.approx(res.cost / (1 - res.gamma))
    assert 0 <= res.info["relative_gap"] < 1e-3 or abs(res.info["relative_gap"]) < 1e-5


def test_no_worse_than_a_coarse_lmi_grid(case):
    """At each tau of a coarse grid the homogenised Gram LMI gives min over gamma of
    J/(1-gamma) exactly; the optimised synthesis must not be worse than any of them (to 0.1%)."""
    prob, unc, res = case
    tau_min = cl.smallest_tau(prob, unc, L)
    values = []
    for frac in (0.02, 0.05, 0.1, 0.2, 0.4):
        tau = tau_min + frac * (1 - tau_min)
        try:
            cost, px, pu, V = synthesize_lmi(prob, L, unc, None, tau)
        except cl.InfeasibleError:
            continue
        G = np.concatenate([unc.eps_A_2 * px, unc.eps_B_2 * pu], axis=1)
        gamma = np.sqrt(2) * cl.hinf_norm(G) + np.linalg.norm(V, 2)
        values.append(cost / (1 - gamma))
    assert len(values) >= 2, "the coarse grid should be mostly feasible"
    assert res.bound <= min(values) * (1 + 1e-3)
