"""The worst-case tube of Proposition 2.1 / (3.2) (cslqr_lib.analysis.tube)."""
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis import bruteforce, closed_loop, tube
from cslqr_lib.sls.constraints import tightening, worst_case_values
from cslqr_lib.sls.loop import FEAS_TOL, V_TOL


@pytest.fixture(scope="module")
def nominal(di_prob):
    prob = di_prob.replace(x0=np.array([1.0, -0.5]))
    return cl.synthesize(prob, L=10)


def test_tube_matches_constraint_functions(nominal):
    """Upper edge = G(Phi; k) of Proposition 2.1 and G^tau of (3.2) for k = 1..L."""
    prob = nominal.problem
    for c_tau in (0.0, 0.37):
        tb = tube.worst_case_tube(nominal.phi_x, prob.x0, prob.sigma_w, F=prob.X.F, c_tau=c_tau,
                                  horizon=nominal.L)
        ref = worst_case_values(prob.X.F, nominal.phi_x, prob.x0, prob.sigma_w, c_tau, start_k=1)
        assert np.allclose(tb.upper[1:], ref, atol=1e-12)


def test_tube_is_symmetric_about_the_x0_response(nominal):
    prob = nominal.problem
    tb = tube.worst_case_tube(nominal.phi_x, prob.x0, prob.sigma_w, c_tau=0.2)
    centre = np.vstack([nominal.phi_x @ prob.x0, np.zeros((tb.k.size - nominal.L, 2))])
    assert np.allclose((tb.upper + tb.lower) / 2, centre, atol=1e-12)
    assert np.all(tb.upper >= tb.lower)


def test_tube_constant_after_L_and_exact_at_k0(nominal):
    prob = nominal.problem
    L = nominal.L
    tb = tube.worst_case_tube(nominal.phi_x, prob.x0, prob.sigma_w, c_tau=0.3, horizon=3 * L,
                              tighten_k0=False)
    assert np.allclose(tb.upper[L:], tb.upper[L], atol=1e-14)     # (3.5): one pair for k >= L
    assert np.allclose(tb.upper[0], prob.x0) and np.allclose(tb.lower[0], prob.x0)
    tb_in = tube.worst_case_tube(nominal.phi_x, prob.x0, prob.sigma_w, c_tau=0.3, tighten_k0=True)
    assert np.allclose(tb_in.upper[0] - tb_in.lower[0], 2 * 0.3 * 1.0)   # ||e_i||_1 = 1


def test_tube_equals_vertex_enumeration(nominal):
    """Brute force over all +-sigma_w disturbance sequences (k <= 5) gives the same extremes."""
    prob = nominal.problem
    K = nominal.controller()
    H = 5
    vx = bruteforce.vertex_worst_case(prob.system, K, prob.x0, prob.sigma_w, prob.X.F, H)
    tx = tube.worst_case_tube(nominal.phi_x, prob.x0, prob.sigma_w, F=prob.X.F, horizon=H)
    assert np.allclose(vx.upper, tx.upper, atol=1e-10) and np.allclose(vx.lower, tx.lower, atol=1e-10)
    vu = bruteforce.vertex_worst_case(prob.system, K, prob.x0, prob.sigma_w, prob.U.F, H, signal="u")
    tu = tube.worst_case_tube(nominal.phi_u, prob.x0, prob.sigma_w, F=prob.U.F, horizon=H)
    assert np.allclose(vu.upper, tu.upper, atol=1e-10)


def test_worst_case_disturbance_attains_the_bound(nominal):
    prob = nominal.problem
    K = nominal.controller()
    F = prob.X.F
    tb = tube.worst_case_tube(nominal.phi_x, prob.x0, prob.sigma_w, F=F, horizon=12)
    # V = 0 to the engine's check (V_TOL), not to the solver's last digit: beyond L the closed loop
    # is Phi (I - z^-L V)^-1, Phi(L + t) = Phi(t) V, so at k >= L the simulation may differ from
    # the tube by what those taps add (dev, of the size of V).
    L = nominal.L
    assert np.abs(nominal.V).max() <= V_TOL + FEAS_TOL
    px, _ = closed_loop.responses(K, prob.system, 13)
    np.testing.assert_allclose(px[L:], nominal.phi_x[:13 - L] @ nominal.V, atol=1e-12)
    Ft = np.einsum("jn,tnm->tjm", F, px[L:])
    dev = prob.sigma_w * np.abs(Ft).sum(axis=(0, 2)).max() + np.abs(Ft @ prob.x0).max()
    for j, k in ((0, 7), (3, 12), (1, 3)):
        tol = 1e-10 + (dev if k >= L else 0.0)
        w = tube.worst_case_disturbance(nominal.phi_x, F[j], k, prob.sigma_w)
        traj = cl.simulate(prob.system, K, prob.x0, w)
        assert F[j] @ traj.x[k] == pytest.approx(tb.upper[k, j], abs=tol)
        assert np.all(np.abs(w) <= prob.sigma_w)
        w_min = tube.worst_case_disturbance(nominal.phi_x, F[j], k, prob.sigma_w, maximise=False)
        traj = cl.simulate(prob.system, K, prob.x0, w_min)
        assert F[j] @ traj.x[k] == pytest.approx(tb.lower[k, j], abs=tol)


def test_tightening_factor_is_the_papers():
    assert tightening(0.5, 0.1, np.array([0.3, -0.05])) == pytest.approx(0.3)
    assert tightening(0.5, 0.1, np.zeros(2)) == pytest.approx(0.1)


def test_box_rows():
    rows = tube.box_rows(cl.Polytope.box(3, 1.0).F)
    assert rows == [(0, 3), (1, 4), (2, 5)]
    assert tube.box_rows(np.array([[1.0, 1.0]])) == [(None, None), (None, None)]


def test_bad_inputs_raise():
    taps = np.zeros((3, 2, 2))
    with pytest.raises(ValueError, match="x0"):
        tube.worst_case_tube(taps, np.zeros(3), 0.1)
    with pytest.raises(ValueError, match="sigma_w"):
        tube.worst_case_tube(taps, np.zeros(2), -1.0)
    with pytest.raises(ValueError, match="F"):
        tube.worst_case_tube(taps, np.zeros(2), 0.1, F=np.ones((2, 3)))
    with pytest.raises(ValueError, match="horizon"):
        tube.worst_case_tube(taps, np.zeros(2), 0.1, horizon=-1)
