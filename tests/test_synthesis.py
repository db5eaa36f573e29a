import control
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.sls.constraints import max_violation
from cslqr_lib.sls.loop import FEAS_TOL


def _big_box_problem(system):
    n, d = system.n, system.d
    return cl.ConstrainedLQR(system=system, Q=np.eye(n), R=np.eye(d), X=cl.Polytope.box(n, 1e4),
                             U=cl.Polytope.box(d, 1e4), x0=np.zeros(n), sigma_w=0.1)


def test_unconstrained_limit_matches_dlqr(di):
    """cost**2 -> trace(P) of the Riccati solution as L grows; phi_x[k] -> (A+BK)^k."""
    prob = _big_box_problem(di)
    K, P, _ = control.dlqr(di.A, di.B, np.eye(2), np.eye(1))
    K = -np.asarray(K)
    errs = []
    for L in (15, 30, 60):
        res = cl.synthesize(prob, L=L)
        errs.append(res.cost ** 2 / np.trace(P) - 1)
    assert errs[0] > errs[1] > errs[2] >= -1e-7          # FIR is a restriction: from above
    assert errs[2] < 1e-3
    Acl = di.A + di.B @ K
    for k in range(5):
        assert np.allclose(res.phi_x[k], np.linalg.matrix_power(Acl, k), atol=1e-4)
        assert np.allclose(res.phi_u[k], K @ np.linalg.matrix_power(Acl, k), atol=1e-4)


def test_realisation_reproduces_responses(di_prob):
    unc = cl.Uncertainty.uniform(0.02)
    res = cl.synthesize(di_prob, L=12, uncertainty=unc, gamma=0.5, tau=0.5)
    ctrl = res.controller()
    A, B = di_prob.system.A, di_prob.system.B
    # Impulse from x0 = e_i with w = 0 gives column i of Phi_x(k+1), Phi_u(k+1) (first L taps exact).
    for i in range(2):
        traj = cl.simulate(di_prob.system, ctrl, np.eye(2)[i], np.zeros((12, 2)))
        assert np.allclose(traj.x[:12], res.phi_x[:, :, i], atol=1e-9)
        assert np.allclose(traj.u[:12], res.phi_u[:, :, i], atol=1e-9)
    # The state-space realisation gives the same closed loop as step().
    A_K, B_K, C_K, D_K = ctrl.matrices()
    ss = ctrl.to_statespace()
    assert ss.nstates == 11 * 2 and ss.isdtime()
    xi, x = np.zeros(A_K.shape[0]), np.array([1.0, -0.5])
    ctrl.reset()
    for _ in range(20):
        u_ss = C_K @ xi + D_K @ x
        assert np.allclose(u_ss, ctrl.step(x))
        xi = A_K @ xi + B_K @ x
        x = A @ x + B @ u_ss


def test_simulate_obeys_dynamics(di):
    rng = np.random.default_rng(0)
    K = np.array([[-1.0, -1.5]])
    w, eta = rng.uniform(-0.1, 0.1, (30, 2)), rng.uniform(-0.5, 0.5, (30, 1))
    tr = cl.simulate(di, K, np.array([1.0, 0.0]), w, eta)
    assert np.allclose(tr.x[1:], tr.x[:-1] @ di.A.T + tr.u @ di.B.T + w)
    assert np.allclose(tr.u, tr.x[:-1] @ K.T + eta)
    A_hat, B_hat = cl.least_squares(tr.x, tr.u)
    assert np.linalg.norm(A_hat - di.A) < 0.2 and np.linalg.norm(B_hat - di.B) < 0.3


def test_optimised_no_worse_than_grid(di_prob):
    unc = cl.Uncertainty.uniform(0.02)
    prob = di_prob.replace(x0=np.array([-0.5, 0.25]))
    best = cl.synthesize(prob, L=15, uncertainty=unc)
    grid = []
    for g in (0.35, 0.45, 0.6, 0.8):
        for t in (0.3, 0.4, 0.5, 0.7):
            try:
                grid.append(cl.synthesize(prob, L=15, uncertainty=unc, gamma=g, tau=t).bound)
            except cl.InfeasibleError:
                pass
    assert len(grid) >= 8
    assert best.bound <= min(grid) * 1.001
    assert 0 <= best.gamma < 1 and 0 < best.tau < 1
    assert best.bound == pytest.approx(best.cost / (1 - best.gamma))


def test_cutting_planes_match_exact_lmi(di_prob):
    from cslqr_lib.analysis.lmi import synthesize_lmi
    unc = cl.Uncertainty.uniform(0.02)
    for g, t in ((0.5, 0.5), (0.35, 0.6)):
        exact, *_ = synthesize_lmi(di_prob, 10, unc, g, t)
        ours = cl.synthesize(di_prob, L=10, uncertainty=unc, gamma=g, tau=t)
        assert ours.cost >= exact * (1 - 1e-6)             # never better than the exact optimum
        assert ours.cost <= exact * (1 + 1e-3)
        G = np.concatenate([0.02 * ours.phi_x, 0.02 * ours.phi_u], axis=1)
        lower, upper, _ = cl.hinf_bounds(G, rtol=1e-6)       # the true norm lies in between
        assert np.sqrt(2) * lower + np.linalg.norm(ours.V, 2) <= g * (1 + 1e-9)


def test_paper_l1_switch_is_looser(di_prob):
    unc = cl.Uncertainty.uniform(0.02)
    sound = cl.smallest_tau(di_prob, unc, 15)
    printed = cl.smallest_tau(di_prob, unc, 15, paper_l1=True)
    assert printed < sound <= 2 * printed
    assert printed == pytest.approx(12 * 0.02, rel=0.02)          # docs/errata.md: 12 eps printed
    assert 13.5 * 0.02 < sound < 15 * 0.02                          # docs/errata.md: about 14 eps sound


def test_paper_eps_is_infeasible_and_says_why(di_prob):
    with pytest.raises(cl.InfeasibleError) as info:
        cl.synthesize(di_prob, L=15, uncertainty=cl.Uncertainty.uniform(0.1))
    assert info.value.family == "L1 robustness (tau)"
    assert "smallest achievable" in str(info.value)


def test_learning_controller_substitution(di_prob):
    unc = cl.Uncertainty.uniform(0.01)
    res = cl.synthesize(di_prob, L=12, uncertainty=unc, sigma_eta=0.3)
    expected = 0.1 + 0.3 * (np.linalg.norm(di_prob.system.B, np.inf) + 0.01)
    assert res.sigma_w_eff == pytest.approx(expected)
    c_tau = res.tau / (1 - res.tau) * max(expected, 0.0)
    b_u = di_prob.U.b - 0.3 * np.abs(di_prob.U.F).sum(axis=1)
    assert max_violation(di_prob.U.F, b_u, res.phi_u, di_prob.x0, expected, c_tau, 0) <= 1e-6
    with pytest.raises(cl.InfeasibleError, match="sigma_eta"):
        cl.synthesize(di_prob, L=12, uncertainty=unc, sigma_eta=4.0)


def _true_closed_loop(system, ctrl, horizon):
    """Responses of the controller's realisation in feedback with ``system`` (exact, long horizon)."""
    A_K, B_K, C_K, D_K = ctrl.matrices()
    n, N = system.n, A_K.shape[0]
    Acl = np.block([[system.A + system.B @ D_K, system.B @ C_K], [B_K, A_K]])
    Bcl = np.vstack([np.eye(n), np.zeros((N, n))])
    Cx = np.hstack([np.eye(n), np.zeros((n, N))])
    Cu = np.hstack([D_K, C_K])
    M, px, pu = Bcl.copy(), [], []
    for _ in range(horizon):                 # Phi(t) = C Acl^(t-1) Bcl, t = 1..horizon
        px.append(Cx @ M)
        pu.append(Cu @ M)
        M = Acl @ M
    return np.array(px), np.array(pu), max(abs(np.linalg.eigvals(Acl)))


@pytest.mark.parametrize("plant_name", ["di", "plant3"])
def test_theorem_3_1_on_sampled_true_systems(plant_name, request):
    """Theorem 3.1 / Prop A.3: robust controllers stabilise and keep every true system in the
    uncertainty set within the constraints, for every admissible disturbance (exact worst case)."""
    plant = request.getfixturevalue(plant_name)
    n, d = plant.n, plant.d
    eps = 0.02 if plant_name == "di" else 0.01
    unc = cl.Uncertainty.uniform(eps)
    rng = np.random.default_rng(7)
    est = cl.perturb(plant, unc, rng=rng)
    x0 = np.full(n, 0.5) * (1 if plant_name == "di" else 0.6)
    prob = cl.ConstrainedLQR(system=est, Q=np.eye(n), R=np.eye(d), X=cl.Polytope.box(n, 6.0),
                             U=cl.Polytope.box(d, 3.0), x0=x0, sigma_w=0.1)
    res = cl.synthesize(prob, L=15 if plant_name == "di" else 10, uncertainty=unc)
    ctrl = res.controller()
    worst_margin = -np.inf
    for _ in range(12 if plant_name == "di" else 8):
        true = cl.sample_in_uncertainty(est, unc, rng=rng)
        px, pu, rho = _true_closed_loop(true, ctrl, 400)
        assert rho < 1
        vx = max_violation(prob.X.F, prob.X.b, px, x0, prob.sigma_w, 0.0, 0)
        vu = max_violation(prob.U.F, prob.U.b, pu, x0, prob.sigma_w, 0.0, 0)
        worst_margin = max(worst_margin, vx, vu)
    assert worst_margin <= 0.0


def test_cuts_with_unequal_eps_match_lmi(di_prob):
    """Cut rows are mapped onto Y_u and s through the dynamics; unequal eps exercise it."""
    from cslqr_lib.analysis.lmi import synthesize_lmi
    unc = cl.Uncertainty(eps_A_2=0.03, eps_B_2=0.01, eps_A_inf=0.02, eps_B_inf=0.01)
    prob = di_prob.replace(x0=np.array([-0.5, 0.25]))
    exact, *_ = synthesize_lmi(prob, 10, unc, 0.5, 0.5)
    ours = cl.synthesize(prob, L=10, uncertainty=unc, gamma=0.5, tau=0.5)
    assert exact * (1 - 1e-6) <= ours.cost <= exact * (1 + 1e-3)
    J, px, pu, V = synthesize_lmi(prob, 10, unc, None, 0.5)          # homogenised LMI, gamma free
    g = np.sqrt(2) * cl.hinf_norm(np.concatenate([0.03 * px, 0.01 * pu], axis=1)) + np.linalg.norm(V, 2)
    free = cl.synthesize(prob, L=10, uncertainty=unc, tau=0.5)
    assert free.bound == pytest.approx(J / (1 - g), rel=1e-3)


def test_narrow_tau_window_near_tau_min_is_found():
    """Regression (figures engineer): the feasible tau window can sit inside the first grid step."""
    unc = cl.Uncertainty.uniform(0.0082)
    est = cl.perturb(cl.double_integrator(), unc, rng=np.random.default_rng(0))
    prob = cl.ConstrainedLQR(system=est, Q=np.eye(2), R=np.eye(1), X=cl.Polytope.box(2, 8.0),
                             U=cl.Polytope.box(1, 4.0), x0=np.zeros(2), sigma_w=0.1)
    res = cl.synthesize(prob, 15, uncertainty=unc, sigma_eta=0.5)
    tau_min = cl.smallest_tau(prob, unc, 15)
    assert tau_min < res.tau < tau_min + 0.002
    assert res.l1 <= res.tau + FEAS_TOL          # the engine's numpy re-check (sls/loop.py)


def test_stalled_cutting_planes_warn(di_prob, monkeypatch):
    """Failures speak: a certified but possibly suboptimal result says so."""
    import cslqr_lib.sls.synthesis as syn
    monkeypatch.setattr(syn, "GAP_WARN", -1.0)          # every gap counts as too large
    with pytest.warns(RuntimeWarning, match="cuts stopped"):
        res = cl.synthesize(di_prob, L=8, uncertainty=cl.Uncertainty.uniform(0.02))
    assert np.isfinite(res.bound) and res.info["relative_gap"] >= 0
