"""Data-driven error bounds (cslqr_lib.learning): least squares (5.2) and its checks, the
residual bootstrap of its errors, and its coverage over many trials on two plants, checked by
cslqr_lib.learning.coverage_check (the number of trials and why: the comment above the
coverage tests)."""
import numpy as np
import pytest
from scipy import stats

import cslqr_lib as cl
from cslqr_lib.errors import DataError
from cslqr_lib.learning import bootstrap as bs
from cslqr_lib.learning import coverage_check, inputs
from cslqr_lib.learning.least_squares import (check_data, excitation, least_squares,
                                              least_squares_batch)
from cslqr_lib.model import section6
from cslqr_lib.theory.estimation import simulate_batch, uniform_noise

SIGMA_W, SIGMA_ETA = 0.1, 0.2


def _lqr_gain(system):
    from scipy.linalg import solve_discrete_are
    A, B = system.A, system.B
    P = solve_discrete_are(A, B, np.eye(system.n), np.eye(system.d))
    return -np.linalg.solve(np.eye(system.d) + B.T @ P @ B, B.T @ P @ A)


@pytest.fixture(scope="module")
def di_learning():
    """The double integrator of Section 6 and a learning controller (5.1) synthesised by (3.6)
    on a perturbed estimate (eps = 0.01, sigma_eta = 0.2)."""
    eps = 0.01
    res = cl.synthesize(section6.problem(section6.estimate(eps, 0)), section6.L,
                        uncertainty=section6.uncertainty(eps), sigma_eta=SIGMA_ETA)
    return section6.true_system(), res.controller()


@pytest.fixture(scope="module")
def plant3_static(plant3):
    return plant3, _lqr_gain(plant3)


def _trajectories(system, K, T, N, seed, sigma_eta=SIGMA_ETA, x0=None):
    rng = np.random.default_rng(seed)
    w = uniform_noise(rng, (N, T, system.n), SIGMA_W)
    eta = uniform_noise(rng, (N, T, system.d), sigma_eta)
    x0 = np.zeros(system.n) if x0 is None else x0
    return simulate_batch(system, K, x0, w, eta)


def _one(system, K, T, seed=0, sigma_eta=SIGMA_ETA):
    x, u = _trajectories(system, K, T, 1, seed, sigma_eta)
    return x[0], u[0]


# ---------------------------------------------------------------- least squares and the checks

def test_least_squares_moved_and_exported(di_learning):
    true, K = di_learning
    assert cl.least_squares is least_squares
    x, u = _one(true, K, 80)
    A, B = cl.least_squares(x, u)
    theta, *_ = np.linalg.lstsq(np.hstack([x[:-1], u]), x[1:], rcond=None)
    np.testing.assert_allclose(A, theta[:2].T, atol=1e-12)
    np.testing.assert_allclose(B, theta[2:].T, atol=1e-12)
    xb, ub = _trajectories(true, K, 80, 3, seed=1)
    Ab, Bb = least_squares_batch(xb, ub)
    for i in range(3):
        Ai, Bi = cl.least_squares(xb[i], ub[i])
        np.testing.assert_allclose(Ab[i], Ai, atol=1e-10)
        np.testing.assert_allclose(Bb[i], Bi, atol=1e-10)
    assert 0 < excitation(x, u) <= 1


def test_excitation_is_unit_free(di_learning):
    true, K = di_learning
    x, u = _one(true, K, 100)
    assert excitation(1e3 * x, 1e-3 * u) == pytest.approx(excitation(x, u), rel=1e-9)
    static = np.array([[-1.0, -1.5]])
    xs, us = _one(true, static, 100, sigma_eta=0.0)
    assert excitation(xs, us) < 1e-20                  # u = K x exactly: rank deficient


def _bad_cases(di, K):
    x, u = _one(di, K, 60)
    nan_x = x.copy()
    nan_x[7, 1] = np.nan
    inf_u = u.copy()
    inf_u[3, 0] = np.inf
    static = np.array([[-1.0, -1.5]])
    xs, us = _one(di, static, 60, sigma_eta=0.0)
    xq = np.empty((61, 2))                              # noise-free: w = 0, eta != 0
    xq[0] = 0.0
    uq = np.random.default_rng(0).uniform(-1, 1, (60, 1))
    for k in range(60):
        xq[k + 1] = di.A @ xq[k] + di.B @ uq[k]
    return [
        ("x-rows", x[:-1], u, "shape", "one more row"),
        ("x-1d", x[:, 0], u, "shape", "2-D"),
        ("u-3d", x, u[None], "shape", "2-D"),
        ("empty", np.zeros((1, 2)), np.zeros((0, 1)), "shape", "non-empty"),
        ("nan", nan_x, u, "non-finite", "NaN or inf.*row 7"),
        ("inf", x, inf_u, "non-finite", "NaN or inf"),
        ("short", x[:11], u[:10], "too short", "T = 10 .* at least 23.*longer trajectory"),
        ("not-exciting", xs, us, "not exciting", "raise sigma_eta or collect a longer"),
        ("noise-free", xq, uq, "noise-free", "noise-free"),
    ]


@pytest.mark.parametrize("case", range(9))
def test_bad_data_raises_typed_errors(di_learning, case):
    di, K = di_learning
    name, x, u, reason, match = _bad_cases(di, K)[case]
    for method, ctrl in (("closed-loop", K), ("input-model", None), ("fixed-design", None)):
        with pytest.raises(DataError, match=match) as info:
            cl.bootstrap_uncertainty(x, u, controller=ctrl, method=method, rng=0)
        assert info.value.reason == reason, name
        assert isinstance(info.value, ValueError)


def test_bad_types_and_arguments(di_learning):
    di, K = di_learning
    x, u = _one(di, K, 60)
    with pytest.raises(TypeError, match="x must be a numeric array"):
        cl.bootstrap_uncertainty("x", u)
    with pytest.raises(TypeError, match="u must be a numeric array"):
        cl.bootstrap_uncertainty(x, None)
    with pytest.raises(TypeError, match="u must be a numeric array"):
        cl.bootstrap_uncertainty(x, [["a"]] * 60)
    with pytest.raises(ValueError, match="confidence must lie strictly between 0 and 1"):
        cl.bootstrap_uncertainty(x, u, confidence=1.0)
    with pytest.raises(TypeError, match="confidence"):
        cl.bootstrap_uncertainty(x, u, confidence="95%")
    with pytest.raises(ValueError, match="n_boot >= 200"):
        cl.bootstrap_uncertainty(x, u, confidence=0.99, n_boot=100)
    with pytest.raises(TypeError, match="n_boot"):
        cl.bootstrap_uncertainty(x, u, n_boot=200.0)
    with pytest.raises(ValueError, match="method must be one of"):
        cl.bootstrap_uncertainty(x, u, method="wild")
    with pytest.raises(ValueError, match="needs the controller"):
        cl.bootstrap_uncertainty(x, u, method="closed-loop")
    with pytest.raises(ValueError, match="controller"):
        cl.bootstrap_uncertainty(x, u, controller=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="min_excitation"):
        cl.bootstrap_uncertainty(x, u, min_excitation=-1)
    with pytest.raises(DataError, match="input_lags = 20") as info:
        cl.bootstrap_uncertainty(x, u, input_lags=20)
    assert info.value.reason == "too short"
    # check_data on its own: the loop's pre-flight check, with the controller's dimensions.
    with pytest.raises(DataError, match="3 columns"):
        check_data(x, u, n=3)


def test_wrong_controller_is_caught_as_divergence(di_learning):
    di, K = di_learning
    x, u = _one(di, K, 200)
    wrong = np.array([[5.0, 5.0]])                      # destabilises the double integrator
    with pytest.raises(DataError, match="diverges.*controller that generated the data") as info:
        cl.bootstrap_uncertainty(x, u, controller=wrong, rng=0)
    assert info.value.reason == "diverges"


# ---------------------------------------------------------------- the pieces of the bootstrap

def test_excitation_recovered_exactly(di_learning):
    di, K = di_learning
    rng = np.random.default_rng(5)
    w, eta = uniform_noise(rng, (1, 70, 2), SIGMA_W), uniform_noise(rng, (1, 70, 1), SIGMA_ETA)
    x, u = simulate_batch(di, K, np.array([0.3, -0.1]), w, eta)
    np.testing.assert_allclose(inputs.recover_excitation(x[0], u[0], K), eta[0], atol=1e-10)
    tr = cl.simulate(di, K, np.array([0.3, -0.1]), w[0], eta[0])   # the same with simulate
    np.testing.assert_allclose(inputs.recover_excitation(tr.x, tr.u, K), eta[0], atol=1e-10)


def test_input_model_realisation(plant3_static):
    plant, K = plant3_static
    x, u = _one(plant, K, 400)
    model = inputs.fit_input_model(x, u, 1)
    np.testing.assert_allclose(model.F[0], K, atol=0.1)           # a static gain is recovered
    np.testing.assert_allclose(inputs.recover_excitation(x, u, model), u - x[:-1] @ model.F[0].T,
                               atol=1e-12)
    F = np.random.default_rng(0).normal(size=(3, 2, 3)) * 0.1    # three lags: shift register
    e = inputs.recover_excitation(x, u, inputs.WindowController(F))
    xp = np.vstack([np.zeros((2, 3)), x[:-1]])
    direct = u - sum(xp[2 - j:2 - j + 400] @ F[j].T for j in range(3))
    np.testing.assert_allclose(e, direct, atol=1e-12)


def test_joint_quantile_is_joint(di_learning):
    di, K = di_learning
    x, u = _one(di, K, 100)
    r = bs.bootstrap_estimate(x, u, confidence=0.9, n_boot=400, rng=1, controller=K)
    eps = np.array([getattr(r.uncertainty, f) for f in bs.FIELDS])
    np.testing.assert_allclose(eps, r.ratio_quantile * r.medians, rtol=1e-12)
    inside = np.all(r.errors <= eps * (1 + 1e-12), axis=1).mean()
    assert 0.9 <= inside <= 0.9 + 2 / 400                         # the order statistic
    assert r.ratio_quantile > 1                                   # above every median
    for j in range(4):                                            # each budget alone covers more
        assert np.mean(r.errors[:, j] <= eps[j]) >= inside
    assert r.method == "closed-loop" and r.eta.shape == (100, 1)
    np.testing.assert_allclose(r.estimate.A, cl.least_squares(x, u)[0], atol=1e-12)


def test_bound_shrinks_with_more_data(di_learning):
    di, K = di_learning
    x, u = _one(di, K, 1600, seed=4)
    sizes = {}
    for T in (50, 200, 800, 1600):
        unc = cl.bootstrap_uncertainty(x[:T + 1], u[:T], controller=K, rng=0)
        sizes[T] = np.array([unc.eps_A_2, unc.eps_B_2, unc.eps_A_inf, unc.eps_B_inf])
    for a, b in ((50, 200), (200, 800), (800, 1600)):
        assert np.all(sizes[b] < sizes[a])
    # Theorem 5.1's rate T^-1/2: 32 times the data, about 1/sqrt(32) = 0.18 of the bound.
    ratio = sizes[1600] / sizes[50]
    assert np.all((ratio > 0.08) & (ratio < 0.35)), ratio


def test_deterministic_given_rng(di_learning):
    di, K = di_learning
    x, u = _one(di, K, 60)
    a = cl.bootstrap_uncertainty(x, u, controller=K, rng=3)
    b = cl.bootstrap_uncertainty(x, u, controller=K, rng=np.random.default_rng(3))
    assert a == b


# ---------------------------------------------------------------- coverage over many trials
#
# How many trials, and why (cslqr_lib.learning.coverage_check). Each trial is an independent
# trajectory with its own bootstrap, so the number covered is Binomial(n, p), p the bound's true
# coverage. The check passes only when an exact one-sided binomial test rejects "p <= c - m" at
# alpha = 1e-3 (margin m = 0.05): a bound that covers 0.85 or less at a stated 0.9 (0.90 or less
# at 0.95) passes with probability at most 1e-3, i.e. fails with probability >= 0.999. n is the
# smallest for which a bound at its stated level passes with probability >= 0.99
# (coverage_check.trials_needed): 1287 trials at c = 0.9 (a pass needs >= 1133 covered, 88.0 %),
# 807 at c = 0.95 (>= 752, 93.2 %). The former check (200 trials, fail only when a binomial test
# puts the coverage below c at 1e-3) passed a true coverage of 0.85 at c = 0.9 with probability
# 0.81. One bootstrap costs about 5 ms here, so the five checks take about 30 s.

MARGIN, ALPHA, POWER = 0.05, 1e-3, 0.99


def _trials(confidence):
    """The number of trials of a check at ``confidence`` (the reasoning above)."""
    n = coverage_check.trials_needed(confidence, MARGIN, ALPHA, POWER)
    assert n == {0.9: 1287, 0.95: 807}[confidence]                 # the numbers quoted above
    return n


_RUNS = {}


def _coverage_runs(system, K, T, confidence, method, seed=0):
    """One bootstrap per independent trajectory: the true errors (N, 4), the bootstrap budgets
    (N, 4), the bootstrap medians (N, 4) and ratio quantiles (N,), for N = _trials(confidence)
    trials (cached: the shrunk-bound test reuses them)."""
    key = (id(system), T, confidence, method, seed)
    if key not in _RUNS:
        trials = _trials(confidence)
        x, u = _trajectories(system, K, T, trials, seed)
        rng = np.random.default_rng(seed + 1)
        out = np.empty((trials, 3, 4))
        q = np.empty(trials)
        for i in range(trials):
            r = bs.bootstrap_estimate(x[i], u[i], confidence, 200, rng, method=method,
                                      controller=K if method == "closed-loop" else None)
            out[i, 0] = bs.error_norms(r.A_hat - system.A, r.B_hat - system.B)
            out[i, 1] = [getattr(r.uncertainty, f) for f in bs.FIELDS]
            out[i, 2] = r.medians
            q[i] = r.ratio_quantile
        _RUNS[key] = (out[:, 0], out[:, 1], out[:, 2], q)
    return _RUNS[key]


def _check(runs, confidence, label, scale=1.0):
    """The coverage check of the bound ``scale * budgets`` and the bound / oracle ratio (the
    median bootstrap ratio quantile over the quantile, over trials, of max_j error_j /
    median_j: the ratio that would cover exactly ``confidence``)."""
    err, eps, med, q = runs
    result = coverage_check.coverage_check(np.all(err <= scale * eps, axis=1), None, confidence,
                                           MARGIN, ALPHA)
    inflation = np.median(q) / np.quantile(np.max(err / med, axis=1), confidence)
    print(f"{label}: {result.summary()}; bound / oracle {inflation:.2f}")
    return result, inflation


def _assert_covers(runs, confidence, label):
    result, inflation = _check(runs, confidence, label)
    # Not more than the margin below the stated confidence (the check above) ...
    assert result.passed, f"{label}: {result.summary()}"
    assert result.power >= POWER
    # ... and not vacuous: the bound is within 30 % of the one that covers exactly.
    assert 0.8 < inflation < 1.3, f"{label}: bound / oracle = {inflation:.2f}"


@pytest.mark.parametrize("method", ["closed-loop", "input-model"])
def test_coverage_double_integrator(di_learning, method):
    di, K = di_learning
    _assert_covers(_coverage_runs(di, K, 50, 0.9, method), 0.9,
                   f"double integrator, SLS controller, {method}, T = 50")


@pytest.mark.parametrize("method,T", [("closed-loop", 60), ("input-model", 60),
                                      ("fixed-design", 300)])
def test_coverage_plant3(plant3_static, method, T):
    plant, K = plant3_static
    _assert_covers(_coverage_runs(plant, K, T, 0.95, method), 0.95,
                   f"3-state plant, static gain, {method}, T = {T}")


def test_coverage_check_fails_on_a_shrunk_bound(di_learning):
    """The check can fail: the same trials as the closed-loop check of the double integrator,
    with every bootstrap budget halved, fail it (and so would any bound that covers 0.85 or
    less, with probability >= 0.999); a slightly shrunk bound that still covers above 0.85 with
    room to spare passes."""
    di, K = di_learning
    runs = _coverage_runs(di, K, 50, 0.9, "closed-loop")
    half, _ = _check(runs, 0.9, "double integrator, budgets x 0.5", scale=0.5)
    assert not half.passed and half.coverage < 0.85
    # the shrink at which it starts to fail: coverage drops through the critical count
    scales = np.linspace(0.5, 1.0, 51)
    passed = [_check(runs, 0.9, f"x {s:.2f}", scale=s)[0].passed for s in scales]
    assert passed[-1] and not passed[0] and passed == sorted(passed)   # monotone in the scale


def test_coverage_check_operating_characteristics():
    """The decision's two error rates, exactly: a coverage of c - m passes with probability at
    most alpha at any number of trials; at the stated level it passes with probability >= 0.99
    at the trials used above; and the former check's numbers."""
    for c in (0.9, 0.95):
        n = _trials(c)
        for trials in (30, 200, n, 5000):
            assert coverage_check.pass_probability(trials, c - MARGIN, c, MARGIN, ALPHA) <= ALPHA
        assert coverage_check.pass_probability(n, c, c, MARGIN, ALPHA) >= POWER
        assert coverage_check.pass_probability(n - 20, c, c, MARGIN, ALPHA) < POWER
        k = coverage_check.critical_count(n, c - MARGIN, ALPHA)
        assert coverage_check.coverage_check(k, n, c).passed
        assert not coverage_check.coverage_check(k - 1, n, c).passed
        assert not coverage_check.coverage_check(30, 30, c).passed  # 30 trials cannot show it
    # the former check passed an observed 0.80 at n = 30 and 0.895 at n = 200 for c = 0.95
    assert stats.binomtest(24, 30, 0.95, alternative="less").pvalue > 1e-3
    assert stats.binomtest(179, 200, 0.95, alternative="less").pvalue > 1e-3
    assert not coverage_check.coverage_check(179, 200, 0.95).passed
    flags = np.r_[np.ones(1200, bool), np.zeros(87, bool)]
    assert coverage_check.coverage_check(flags, None, 0.9).covered == 1200
    for kwargs, error, match in ((dict(covered=5, trials=4), ValueError, "covered must lie"),
                                 (dict(covered=2.5, trials=4), TypeError, "covered must be"),
                                 (dict(covered=np.ones(3), trials=None), TypeError, "bool"),
                                 (dict(covered=flags, trials=10), ValueError, "trials = 10"),
                                 (dict(covered=3, trials=4, confidence=1.2), ValueError,
                                  "confidence"),
                                 (dict(covered=3, trials=4, margin=0.95), ValueError, "margin"),
                                 (dict(covered=3, trials=4, alpha=0), ValueError, "alpha")):
        args = dict(confidence=0.9)
        args.update(kwargs)
        with pytest.raises(error, match=match):
            coverage_check.coverage_check(**args)
