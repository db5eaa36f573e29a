"""Bounds of Sections 4-5 and Appendices A, C (cslqr_lib.theory.bounds), the true-cost helpers
(cslqr_lib.analysis.closed_loop) and the suboptimality experiment (cslqr_lib.theory.suboptimality)."""
import math

import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.theory import bounds as bd
from cslqr_lib.analysis import closed_loop as clp
from cslqr_lib.sls.doubly_robust import GapDetails

Q, R = np.eye(2), np.eye(1)


@pytest.fixture(scope="module")
def true_prob():
    true = cl.double_integrator()
    return cl.ConstrainedLQR(system=true, Q=Q, R=R, X=cl.Polytope.box(2, 8.0),
                             U=cl.Polytope.box(1, 4.0), x0=np.zeros(2), sigma_w=0.1)


@pytest.fixture(scope="module")
def star(true_prob):
    return cl.synthesize(true_prob, 30)


@pytest.fixture(scope="module")
def robust(true_prob):
    """A robust controller designed on an estimate at eps = 0.01, and that estimate."""
    unc = cl.Uncertainty.uniform(0.01)
    est = cl.perturb(true_prob.system, unc, rng=np.random.default_rng(0))
    return cl.synthesize(true_prob.replace(system=est), 15, uncertainty=unc), est, unc


# ----------------------------------------------------------------- true cost (closed_loop.py)
def test_true_cost_of_exact_fir_equals_its_h2_norm(true_prob, star):
    # A nominal FIR response (V = 0) is realised exactly on its own system.
    from cslqr_lib.sls.loop import FEAS_TOL, V_TOL
    assert clp.true_cost(star, true_prob.system, Q, R) == pytest.approx(star.cost, rel=1e-9)
    phi_x, phi_u = clp.responses(star, true_prob.system, 40)
    np.testing.assert_allclose(phi_x[:30], star.phi_x, atol=1e-10)
    np.testing.assert_allclose(phi_u[:30], star.phi_u, atol=1e-10)
    # V = A Phi_x(L) + B Phi_u(L) is zero to the engine's check (not to the solver's last digit);
    # beyond L the closed loop is Phi (I - z^-L V)^-1, i.e. Phi(L + t) = Phi(t) V for t <= L.
    assert np.abs(star.V).max() <= V_TOL + FEAS_TOL
    np.testing.assert_allclose(phi_x[30:], star.phi_x[:10] @ star.V, atol=1e-12)


def test_lyapunov_and_impulse_costs_agree(true_prob, robust):
    res, est, _ = robust
    a = clp.true_cost(res, true_prob.system, Q, R, method="lyapunov")
    b = clp.true_cost(res, true_prob.system, Q, R, method="impulse")
    assert a == pytest.approx(b, rel=1e-9)
    # (3.1): the synthesis bound J_hat / (1 - gamma) bounds the true cost.
    assert a <= res.bound * (1 + 1e-9)
    assert a > res.cost * 0.9


def test_static_lqr_gain_cost_equals_dare(true_prob):
    import control
    K, _, _ = control.dlqr(true_prob.system.A, true_prob.system.B, Q, R)
    J = clp.true_cost(-K, true_prob.system, Q, R)
    assert J == pytest.approx(clp.lqr_cost(true_prob.system, Q, R), rel=1e-9)
    assert J < cl.synthesize(true_prob, 30).cost      # FIR optimum is an upper bound on J*
    # the library's own gain (u = K x, from the DARE) is python-control's with the sign turned
    np.testing.assert_allclose(clp.lqr_gain(true_prob.system, Q, R), -K, atol=1e-9)


def test_unstable_closed_loop_costs_inf(true_prob):
    assert clp.true_cost(np.zeros((1, 2)), true_prob.system, Q, R) == math.inf
    with pytest.raises(ValueError, match="method"):
        clp.true_cost(np.zeros((1, 2)) - 0.5, true_prob.system, Q, R, method="nope")


def test_controller_norms(star):
    K = np.array([[0.3, -0.4]])
    hinf, l1 = clp.controller_norms(K, 2, 1)
    assert hinf == pytest.approx(0.5) and l1 == pytest.approx(0.7)
    hinf, l1 = clp.controller_norms(star, 2, 1)
    A_K, B_K, C_K, D_K = star.controller().matrices()
    w = np.linspace(0, np.pi, 2001)
    G = [C_K @ np.linalg.solve(np.exp(1j * x) * np.eye(A_K.shape[0]) - A_K, B_K) + D_K for x in w]
    grid = max(np.linalg.norm(g, 2) for g in G)
    assert grid <= hinf <= grid * (1 + 1e-3)      # certified upper bound, tight
    assert l1 >= hinf / np.sqrt(2) - 1e-9         # ||K||_Hinf <= sqrt(n) ||K||_L1


# ----------------------------------------------------------------- Theorem 4.1
def _details(z2, zi, M):
    return GapDetails(J_star=1.0, J_c=1.0 + M, zeta_2=z2, zeta_inf=zi, M=M, phi_star=None)


def test_theorem_4_1_forms_and_hypotheses():
    unc = cl.Uncertainty.uniform(0.01)
    b = bd.theorem_4_1(_details(0.1, 0.3, 0.2), unc, form="zeta")
    assert b.applies and b.value == pytest.approx(4 * np.sqrt(2) * 1.2 * 0.1 + 0.2)
    exact = bd.theorem_4_1(_details(0.1, 0.3, 0.2), unc, form="exact").value
    assert exact == pytest.approx(1.2 / (1 - 2 * np.sqrt(2) * 0.1) - 1)
    assert exact <= b.value                             # x/(1-x) <= 2x for x <= 1/2
    p = bd.theorem_4_1(_details(0.1, 0.3, 0.2), unc, K_star_hinf=1.0, phi_x_star_hinf=15.0)
    assert p.value == pytest.approx(4 * np.sqrt(2) * 1.2 * 0.02 * 15 + 0.2)
    for z2, zi, M, why in ((0.2, 0.3, 0.0, "zeta_2"), (0.1, 0.6, 0.0, "zeta_inf"),
                           (0.1, 0.3, math.inf, "infeasible")):
        b = bd.theorem_4_1(_details(z2, zi, M), unc, form="zeta")
        assert not b.applies and b.value == math.inf and why in b.reason
        assert math.isfinite(b.terms["formula"])


def test_theorem_4_1_printed_form_dominates_zeta_form(true_prob, star):
    for eps in (0.001, 0.01):
        unc = cl.Uncertainty.uniform(eps)
        d = cl.robustness_gap_details(true_prob, unc, phi_star=star)
        nrm = bd.star_norms(d)
        p = bd.theorem_4_1(d, unc, nrm["K_hinf"], nrm["phi_x_hinf"])
        z = bd.theorem_4_1(d, unc, form="zeta")
        assert p.applies and z.applies
        assert z.value <= p.value * (1 + 1e-9)


# ----------------------------------------------------------------- Appendix A
def test_erratum_5_inequality():
    s = np.sqrt(2)
    for z in np.linspace(1e-4, 1 / (6 * s), 50):       # sound: 1/(1 - 3 s z) <= 1 + 6 s z
        assert 1 / (1 - 3 * s * z) <= 1 + 6 * s * z + 1e-12
    z = 0.2                                             # allowed by the printed 1/(3 sqrt2)
    assert z < 1 / (3 * s) and 1 / (1 - 3 * s * z) > 1 + 6 * s * z
    assert 1 / (1 - 3 * s * 0.01) > 6 * s * 0.01       # the printed "<= 6 sqrt2 zeta_2" is false


def test_theorem_a_5_sound_versus_printed():
    c = bd.DecayConstants(1.0, 1.0, 0.5, 10.0, 0.75, tail_2=0.0, tail_inf=0.0)
    unc = cl.Uncertainty.uniform(0.01)
    d = _details(0.15, 0.2, 0.0)                        # 1/(6 sqrt2) < 0.15 < 1/(3 sqrt2)
    sound = bd.theorem_a_5(d, unc, 200, c, form="zeta")
    printed = bd.theorem_a_5(d, unc, 200, c, form="zeta", printed=True)
    exact = bd.theorem_a_5(d, unc, 200, c, form="exact")
    assert not sound.applies and "erratum 5" in sound.reason
    assert printed.applies and printed.value == pytest.approx(6 * np.sqrt(2) * 0.15)
    assert exact.applies and exact.value == pytest.approx(1 / (1 - 3 * np.sqrt(2) * 0.15) - 1)
    assert exact.value > printed.value                  # the printed simplification understates
    short = bd.theorem_a_5(_details(0.05, 0.1, 0.0), unc, 5, c, form="zeta")
    assert not short.applies and "L_min" in short.reason
    assert bd.fir_length_condition(c, 0.05, 0.1) > 5


def test_fir_gap_details_factor_3(true_prob, star):
    unc = cl.Uncertainty.uniform(0.005)
    d2 = cl.robustness_gap_details(true_prob, unc, phi_star=star)
    d3 = bd.fir_gap_details(true_prob, unc, phi_star=star)
    assert d3.zeta_2 == d2.zeta_2 and d3.zeta_inf == d2.zeta_inf
    assert math.isfinite(d3.M) and d3.M >= d2.M - 1e-6 and d3.M < 1e-4
    big = bd.fir_gap_details(true_prob, cl.Uncertainty.uniform(0.025), phi_star=star)
    assert big.zeta_inf >= 1 / 3 and big.M == math.inf and "1/3" in big.reason


def test_lemma_a4_constants_bound_the_response(true_prob, star):
    unc = cl.Uncertainty.uniform(0.005)
    f = bd.fir_gap_details(true_prob, unc, phi_star=star)
    est = cl.perturb(true_prob.system, unc, rng=np.random.default_rng(2))
    c = bd.lemma_a4_constants(f.phi_c, true_prob.system, est, 15, f.zeta_2, f.zeta_inf)
    assert 0 < c.rho < 1 and math.isfinite(c.C)
    # Lemma A.4: the response of K_c on the estimate obeys ||Phi~(k)||_p <= C rho^k.
    phi, _ = clp.responses(f.phi_c.controller(), est, 300)
    k = np.arange(1, 301)
    norms = np.maximum(np.linalg.norm(phi, 2, axis=(1, 2)), np.abs(phi).sum(axis=2).max(axis=1))
    assert np.all(norms <= c.C * c.rho ** k)
    assert c.tail_2 == pytest.approx(np.linalg.norm(phi[15], 2))
    assert bd.fir_length_condition(c, f.zeta_2, f.zeta_inf) > 30


# ----------------------------------------------------------------- Section 5
def test_theorem_5_1_bound_scaling():
    kw = dict(n=2, d=1, C_x=2.0, C_u=1.5, rho=0.9, B_norm=1.0, x0_norm=0.0)
    b = bd.theorem_5_1_bound(np.array([100, 400]), 0.1, 0.05, **kw)
    assert b[1] == pytest.approx(b[0] / 2)                # T^-1/2 at x0 = 0
    one = bd.theorem_5_1_bound(100, 0.1, 0.05, **kw)
    assert bd.theorem_5_1_bound(100, 0.1, 0.05, constant=3.0, **kw) == pytest.approx(3 * one)
    assert bd.theorem_5_1_bound(100, 0.2, 0.1, **kw) == pytest.approx(one)   # ratio only
    assert bd.theorem_5_1_bound(100, 0.1, 0.025, **kw) > 2 * one             # >= linear in ratio
    assert bd.theorem_5_1_T0(0.1, 0.05, T=100, **kw) > 0
    with pytest.raises(ValueError, match="sigma_eta"):
        bd.theorem_5_1_bound(100, 0.1, 0.0, **kw)


def test_corollary_5_2(true_prob, star):
    eps = bd.corollary_5_2_eps(1000, 0.1, 0.1, 2.0, 2, 1, delta=0.05)
    assert eps == pytest.approx(2.0 * np.sqrt(3 / 1000) * np.sqrt(np.log(1 / 0.05)))
    unc = bd.corollary_5_2_uncertainty(0.01, 2, 1)
    d = cl.robustness_gap_details(true_prob, unc, paper_l1=True, phi_star=star)
    stack_l1 = cl.l1_norm(np.concatenate([star.phi_x, star.phi_u], axis=1))
    assert d.zeta_inf == pytest.approx(0.01 * np.sqrt(3) * stack_l1, rel=1e-9)
    assert bd.corollary_5_2_bound(1000, 0.1, 0.1, 2.0, 2, 1, math.inf, 1.0, 15.0) == math.inf
    T = bd.corollary_5_2_T(10.0, 0.1, 0.1, 2.0, 2, 1, 1.5, 12.0, 1.0, 15.0)
    assert T == pytest.approx(10.0 * 4.0 * max(3 * 2.5 ** 2 * 144, 4 * 225))


# ----------------------------------------------------------------- Appendix C
def test_paley_zygmund_for_uniform_noise():
    C = bd.fourth_moment_ratio("uniform")
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, 200000)
    assert np.mean(X ** 4) / np.mean(X ** 2) ** 2 == pytest.approx(C, rel=0.02)
    a = np.linspace(-3, 3, 61)
    for theta in (0.1, 0.5, 0.9):
        bound = bd.paley_zygmund_bound(C, theta)
        t = np.sqrt(theta / 3)
        exact = bd.uniform_small_ball_exact(a, 1.0, t)
        assert np.all(exact >= bound)
        mc = bd.small_ball_probability_mc(a, X, theta, second_moment=1 / 3)
        np.testing.assert_allclose(mc, exact, atol=5e-3)
    with pytest.raises(ValueError):
        bd.paley_zygmund_bound(0.5, 0.5)


def test_small_ball_vector_version():
    rng = np.random.default_rng(1)
    Cw = bd.fourth_moment_ratio("uniform")
    assert bd.small_ball_bound(Cw) < bd.small_ball_bound(Cw, constant=48) < 1
    for _ in range(5):
        M = rng.normal(size=(2, 2))
        mu = rng.normal(size=2)
        v = rng.normal(size=2)
        v /= np.linalg.norm(v)
        w = rng.uniform(-1, 1, size=(50000, 2))
        thr = bd.small_ball_threshold(M, np.eye(2) / 3, v)
        p = np.mean(np.abs((mu + w @ M.T) @ v) >= thr)
        assert p >= bd.small_ball_bound(Cw, constant=48)


# ----------------------------------------------------------------- the experiment of notebook 04
def test_experiment_outcome(true_prob):
    from cslqr_lib.theory.suboptimality import Experiment
    ex = Experiment(true_prob)
    ev = ex.evaluate(0.005, 15, 1, rng=0)
    o = ev.outcomes[0]
    assert o.feasible and 0 < o.subopt < o.subopt_lqr < 0.2
    assert o.J <= o.bound * (1 + 1e-9)
    assert set(o.thm_a5) == {"sound", "sound_direct", "printed"}
    assert not o.thm_a5["sound"].applies            # L = 15 is far below Lemma A.4's L_min
    bad = ex.evaluate(0.08, 15, 1, rng=0).outcomes[0]
    assert not bad.feasible and "L1" in bad.reason


# ----------------------------------------------------------------- documentation
@pytest.mark.parametrize("module", ["theory.suboptimality_bounds", "theory.estimation_bounds", "analysis.closed_loop", "theory.suboptimality",
                                    "plotting.bounds", "sls.additive", "theory.estimation"])
def test_public_functions_document_parameters(module):
    import importlib
    import inspect
    mod = importlib.import_module(f"cslqr_lib.{module}")
    for name, obj in vars(mod).items():
        if name.startswith("_") or not callable(obj) or getattr(obj, "__module__", None) != mod.__name__:
            continue
        doc = inspect.getdoc(obj) or ""
        assert doc, f"{module}.{name} has no docstring"
        target = obj.__init__ if inspect.isclass(obj) and "__init__" in vars(obj) else obj
        params = inspect.signature(target).parameters
        missing = [p for p in params if p not in ("self", "cls") and not p.startswith("_")
                   and p not in doc + (inspect.getdoc(target) or "")]
        assert not missing, f"{module}.{name}: parameters not documented: {missing}"
