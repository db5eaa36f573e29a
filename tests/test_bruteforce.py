"""Independent checks (cslqr_lib.analysis.bruteforce): vertex enumeration and exact worst cases."""
import control
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis import bruteforce, closed_loop, tube
from cslqr_lib.sls.loop import FEAS_TOL, V_TOL


@pytest.fixture(scope="module")
def lqr_gain(di):
    K, _, _ = control.dlqr(di.A, di.B, np.eye(2), np.eye(1))
    return -np.asarray(K)


def test_static_gain_vertex_enumeration_matches_powers(di, lqr_gain):
    """For u = K x the responses are (A+BK)^(t-1); the brute-force extremes match the tube."""
    x0, sigma_w, F = np.array([2.0, 1.0]), 0.2, cl.Polytope.box(2, 1.0).F
    Acl = di.A + di.B @ lqr_gain
    taps = np.array([np.linalg.matrix_power(Acl, t) for t in range(7)])   # Phi(1..7)
    v = bruteforce.vertex_worst_case(di, lqr_gain, x0, sigma_w, F, 6)
    tb = tube.worst_case_tube(taps, x0, sigma_w, F=F, horizon=6)
    assert v.n_sequences == 2 ** 12
    assert np.allclose(v.upper, tb.upper, atol=1e-12) and np.allclose(v.lower, tb.lower, atol=1e-12)


def test_exact_worst_case_on_the_design_model_is_the_tube(di_prob):
    """Exact FIR (V = 0): on its own model the closed loop *is* Phi, so the exact worst
    case equals Proposition 2.1's values, constant after L."""
    prob = di_prob.replace(x0=np.array([-1.0, 0.5]))
    res = cl.synthesize(prob, L=12)
    ex = bruteforce.exact_worst_case(prob.system, res.controller(), prob.x0, prob.sigma_w,
                                     prob.X.F, T=40)
    tb = tube.worst_case_tube(res.phi_x, prob.x0, prob.sigma_w, F=prob.X.F, horizon=40)
    # "V = 0" holds to the engine's check (V_TOL), not to the solver's last digit: beyond L the
    # closed loop is Phi (I - z^-L V)^-1, so Phi(L + t) = Phi(t) V, and the exact worst case may
    # exceed the tube by at most what those taps add (dev, of the size of V).
    assert np.abs(res.V).max() <= V_TOL + FEAS_TOL
    px, _ = closed_loop.responses(res.controller(), prob.system, 41)
    np.testing.assert_allclose(px[:12], res.phi_x, atol=1e-12)
    np.testing.assert_allclose(px[12:24], res.phi_x @ res.V, atol=1e-12)
    Ft = np.einsum("jn,tnm->tjm", prob.X.F, px[12:])
    dev = prob.sigma_w * np.abs(Ft).sum(axis=(0, 2)).max() + np.abs(Ft @ prob.x0).max()
    assert np.allclose(ex.upper, tb.upper, atol=1e-9 + dev)
    assert np.allclose(ex.lower, tb.lower, atol=1e-9 + dev)
    assert np.all(ex.sup >= tb.upper.max(axis=0) - 1e-12)
    assert np.all(ex.sup <= tb.upper.max(axis=0) + 1e-6 + dev)   # tail bound is small
    assert ex.stable


def test_exact_sup_is_a_certified_bound(di, lqr_gain):
    """sup from a short horizon bounds the values seen over a much longer one."""
    F, x0 = cl.Polytope.box(2, 1.0).F, np.array([3.0, -2.0])
    short = bruteforce.exact_worst_case(di, lqr_gain, x0, 0.1, F, T=30)
    long_ = bruteforce.exact_worst_case(di, lqr_gain, x0, 0.1, F, T=2000)
    assert np.all(short.sup >= long_.upper.max(axis=0) - 1e-12)
    assert np.all(short.inf <= long_.lower.min(axis=0) + 1e-12)
    assert np.isfinite(short.tail) and short.tail > long_.tail


def test_unstable_loop_has_infinite_worst_case(di):
    ex = bruteforce.exact_worst_case(di, np.zeros((1, 2)), np.zeros(2), 0.1, np.eye(2), T=20)
    assert not ex.stable and np.all(np.isinf(ex.sup))


def test_inputs_and_realisation_agree_with_simulation(di_prob):
    """The batch simulation behind vertex_worst_case agrees with cl.simulate on one sequence."""
    res = cl.synthesize(di_prob, L=8)
    K = res.controller()
    w = 0.1 * np.sign(np.random.default_rng(3).standard_normal((4, 2)))
    traj = cl.simulate(di_prob.system, K, di_prob.x0, w)
    px, pu = closed_loop.responses(K, di_prob.system, 5)
    x4 = sum(px[t - 1] @ w[4 - t] for t in range(1, 5))
    u3 = sum(pu[t - 1] @ w[3 - t] for t in range(1, 4))
    assert np.allclose(traj.x[4], x4) and np.allclose(traj.u[3], u3)


def test_vertex_horizon_is_capped(di, lqr_gain):
    with pytest.raises(ValueError, match="horizon"):
        bruteforce.vertex_worst_case(di, lqr_gain, np.zeros(2), 0.1, np.eye(2), 9)
    with pytest.raises(ValueError, match="signal"):
        bruteforce.vertex_worst_case(di, lqr_gain, np.zeros(2), 0.1, np.eye(2), 2, signal="y")


def test_worst_case_trajectory_reaches_the_exact_value(di, lqr_gain):
    true = cl.LinearSystem(di.A + 0.02, di.B - 0.01)
    F, x0 = cl.Polytope.box(2, 1.0).F, np.array([0.5, 0.0])
    ex = bruteforce.exact_worst_case(true, lqr_gain, x0, 0.1, F, T=60)
    for j, k in ((0, 30), (3, 8)):
        traj = bruteforce.worst_case_trajectory(true, lqr_gain, x0, 0.1, F[j], k, T=40)
        assert F[j] @ traj.x[k] == pytest.approx(ex.upper[k, j], abs=1e-10)
    uF = np.array([[1.0], [-1.0]])
    exu = bruteforce.exact_worst_case(true, lqr_gain, x0, 0.1, uF, T=60, signal="u")
    traj = bruteforce.worst_case_trajectory(true, lqr_gain, x0, 0.1, uF[1], 12, signal="u")
    assert uF[1] @ traj.u[12] == pytest.approx(exu.upper[12, 1], abs=1e-10)
