"""The finite-horizon robust warm start (Figure 1a) and its hand-over."""
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.sls import constraints as cons
from cslqr_lib.sls import warmstart as ws
from cslqr_lib.model import section6 as setting

EPS, SIGMA_ETA, L, H = 0.008, 0.5, 15, 20


@pytest.fixture(scope="module")
def est():
    return setting.estimate(EPS, 0)


@pytest.fixture(scope="module")
def r_T(est):
    return ws.handover_radius(setting.problem(est), setting.uncertainty(EPS), SIGMA_ETA)


@pytest.fixture(scope="module")
def design(est, r_T):
    return ws.warm_start(setting.problem(est, (-6.0, 0.0)), setting.uncertainty(EPS), H, terminal_radius=r_T)


def test_certificate(design, r_T):
    assert ws.certify(design) == ""
    assert design.x_bound[-1] <= r_T
    assert design.x_bound[0] == pytest.approx(6.0)
    assert np.all(design.x_bound[1:] <= 8.0) and np.all(design.u_bound <= 4.0)
    assert np.all(design.beta[1:] >= setting.SIGMA_W)
    assert design.phi_x.shape == (H + 1, H + 1, 2, 2) and design.phi_u.shape == (H, H + 1, 1, 2)
    assert np.allclose(design.phi_u[np.triu_indices(H, 1, H + 1)], 0)     # causal


def test_tube_is_a_fixed_point(design):
    """beta_t = sigma_w + eps (X_{t-1} + U_{t-1}) with the bounds computed from beta itself."""
    beta = design.beta[1:]
    X, U = design.x_bound, design.u_bound
    assert np.allclose(beta, (setting.SIGMA_W + EPS * (X[:H] + U)) * (1 + 1e-9), rtol=1e-12)
    again = ws.tightest_tube(design.phi_x, design.phi_u, design.problem.x0, setting.SIGMA_W, EPS, EPS)
    assert np.allclose(again, beta, rtol=1e-12)


def _extreme_system(est, rng):
    """A true system with ||Delta||_inf = EPS exactly and signs at random."""
    dA = rng.choice([-1.0, 1.0], size=(2, 2)) * EPS / 2
    dB = rng.choice([-1.0, 1.0], size=(2, 1)) * EPS
    return cl.LinearSystem(est.A + dA, est.B + dB)


def test_robust_on_sampled_true_systems(est, design, r_T):
    """Every true system in the error budget, every disturbance |w|_inf <= sigma_w: the
    states and inputs stay inside their certified bounds and x_H in the hand-over box."""
    rng = np.random.default_rng(0)
    K = design.controller()
    unc = setting.uncertainty(EPS)
    for trial in range(60):
        true = (_extreme_system(est, rng) if trial % 2 else
                cl.sample_in_uncertainty(est, unc, rng=rng))
        assert np.linalg.norm(true.A - est.A, np.inf) <= EPS + 1e-12
        w = rng.choice([-1.0, 1.0], size=(H, 2)) * setting.SIGMA_W       # vertices of the box
        traj = cl.simulate(true, K, design.problem.x0, w)
        assert np.all(np.abs(traj.x).max(axis=1) <= design.x_bound + 1e-9)
        assert np.all(np.abs(traj.u).max(axis=1) <= design.u_bound + 1e-9)
        assert np.abs(traj.x[-1]).max() <= r_T


def test_handover_argument(est, r_T):
    """The learning controller designed at x0 = 0 meets the x0-specific constraints of
    (3.6) from every start with ||x0||_inf <= r_T (checked on the box vertices and at random)."""
    prob, unc = setting.problem(est), setting.uncertainty(EPS)
    res = cl.synthesize(prob, L, uncertainty=unc, sigma_eta=SIGMA_ETA)
    assert r_T == pytest.approx(res.sigma_w_eff)
    c_tau = res.tau / (1 - res.tau) * res.sigma_w_eff          # max(sigma_eff, ||x0||) = sigma_eff
    rng = np.random.default_rng(1)
    starts = [np.array(v) * r_T for v in ((1, 1), (1, -1), (-1, 1), (-1, -1))]
    starts += list(rng.uniform(-r_T, r_T, size=(20, 2)))
    for x0 in starts:
        vx = cons.worst_case_values(prob.X.F, res.phi_x, x0, res.sigma_w_eff, c_tau, start_k=1)
        vu = cons.worst_case_values(prob.U.F, res.phi_u, x0, res.sigma_w_eff, c_tau, start_k=0)
        assert vx.max() <= 8.0 * (1 + 1e-7)
        assert vu.max() <= (4.0 - SIGMA_ETA) * (1 + 1e-7)
    # and a start outside the box is not covered in general: the argument is tight
    x0 = np.array([1.0, 1.0]) * 3 * r_T
    vx = cons.worst_case_values(prob.X.F, res.phi_x, x0, res.sigma_w_eff,
                                res.tau / (1 - res.tau) * 3 * r_T, start_k=1)
    assert vx.max() > 8.0


def test_switched_controller(est, design):
    sls = cl.SLSController(np.eye(2)[None].repeat(3, 0), np.zeros((3, 1, 2)))
    sw = ws.SwitchedController(design.controller(), sls)
    warm = design.controller()
    x = np.array([-6.0, 0.0])
    for t in range(H):
        assert np.allclose(sw.step(x), warm.step(x))
        x = x * 0.9
    assert np.allclose(sw.step(x), 0.0)          # the SLS controller with Phi_u = 0
    with pytest.raises(RuntimeError, match="horizon"):
        warm.step(x)


def test_errors(est):
    prob, unc = setting.problem(est, (-6.0, 0.0)), setting.uncertainty(EPS)
    with pytest.raises(ValueError, match="terminal_radius"):
        ws.warm_start(prob, unc, H, terminal_radius=0.0)
    with pytest.raises(cl.InfeasibleError) as err:     # x_H carries w_hat_H: r_T < sigma_w is hopeless
        ws.warm_start(prob, unc, H, terminal_radius=0.05)
    assert "warm start" in err.value.family
    with pytest.raises(TypeError):
        ws.warm_start(prob, 0.1, H, terminal_radius=1.0)
