"""Theorem 3.1 at scale, fast mode: the grid of benchmarks/safety.py shrunk to a few hundred true
systems, through the same sweep (joblib processes, checkpoints), asserting no unsafe system, every
sampled error in its budget and at least half on its boundary; and the check can fail: a nominal
controller whose constraint binds, and a robust one checked against ten times its budget, show
negative margins that the worst-case simulation confirms."""
import sys
from pathlib import Path

import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis import boundary, safety
from cslqr_lib.analysis.adversary import simulate_worst_case, worst_case_inputs
from cslqr_lib.model import section6
from cslqr_lib.theory.estimation import worst_case_peaks

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import safety_grid  # noqa: E402  (benchmarks/: the benchmark's grid of settings)
from safety_report import summarise  # noqa: E402


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("safety") / "checkpoints"
    settings = safety_grid.fast_settings()
    return settings, folder, safety.run(settings, checkpoint=folder)


def test_fast_grid_has_no_unsafe_true_system(fast_run):
    settings, _, results = fast_run
    s = summarise(results).total
    assert s.settings == len(settings) == 12
    assert s.checked + s.infeasible + s.failed == 12 and s.checked >= 8
    assert 200 <= s.systems == s.checked * safety_grid.FAST_SYSTEMS
    assert s.in_budget == s.systems                          # every sampled error in its budget
    assert 2 * s.on_boundary >= s.systems                    # at least half on the boundary
    assert 2 * s.full_A >= s.systems                         # every row and both norms of Delta_A
    assert s.unstable == 0 and s.unsafe == 0 and s.refuted == 0
    assert 0.0 < s.margin < 0.5                              # some constraint is nearly active
    assert s.gap < 1e-6                                      # the simulation attains the certificate
    plants = {r.setting.plant for r in results if r.status == "ok"}
    assert plants == set(safety_grid.FAST["names"])
    assert {r.setting.kind for r in results if r.status == "ok"} == {"robust", "learning"}


def test_a_second_run_restores_every_setting(fast_run):
    settings, folder, results = fast_run
    again = safety.run(settings, checkpoint=folder)
    for a, b in zip(results, again):
        assert a.status == b.status
        if a.check is not None:
            np.testing.assert_array_equal(a.check.margin, b.check.margin)
    here = safety.check_setting(settings[0])                 # in this process: the same numbers
    np.testing.assert_allclose(here.check.margin, results[0].check.margin, rtol=1e-9)


def test_rows_family_puts_every_row_at_the_bound():
    rng = np.random.default_rng(3)
    for shape in ((2, 2), (4, 4), (3, 2), (2, 1)):
        for _ in range(20):
            D = boundary.rows_error(shape, 0.01, 0.01, rng)
            rows = np.abs(D).sum(axis=1)
            assert np.ptp(rows) <= 1e-12 * rows.max()            # equal absolute row sums
            assert np.linalg.norm(D, 2) <= 0.01 * (1 + 1e-12)
            pos = boundary.matrix_position(D, 0.01, 0.01)
            assert pos["at_bound"]
            if shape[0] == shape[1]:
                assert pos["every_row"] and pos["both"]          # both norms, every row
    B = boundary.rows_error((2, 1), 0.01, 0.01, rng)            # one column: rows at eps/sqrt2
    assert np.allclose(np.abs(B), 0.01 / np.sqrt(2)) and np.isclose(np.linalg.norm(B, 2), 0.01)


def test_sampled_errors_are_in_the_budget_and_mostly_on_its_boundary():
    est = section6.estimate(0.01, 0)
    unc = cl.Uncertainty.uniform(0.01)
    errors = boundary.sample_errors(est, unc, 41, np.random.default_rng(0))
    families = [f for f, _, _ in errors]
    assert families.count("rows") == 21 and set(families) == set(boundary.FAMILIES)
    flags = [boundary.classify(a, b, unc) for _, a, b in errors]
    assert all(f["in_budget"] for f in flags)
    for fam, f in zip(families, flags):
        assert f["on_boundary"] == (fam != "interior")
        if fam == "rows":
            assert f["A_every_row"] and f["A_both"]
    with pytest.raises(ValueError, match="mix"):
        boundary.sample_errors(est, unc, 4, 0, mix={"edges": 1.0})
    with pytest.raises(TypeError, match="estimate"):
        boundary.sample_errors(est.A, unc, 4, 0)


def test_simulation_attains_the_exact_worst_case():
    setting = safety_grid.fast_settings(4)[0]                # double integrator, displaced x0
    prob, unc = setting.problem(), setting.uncertainty()
    res = cl.synthesize(prob, setting.L, uncertainty=unc, sigma_eta=0.1)
    _, dA, dB = boundary.sample_errors(prob.system, unc, 1, 5)[0]
    true = cl.LinearSystem(prob.system.A + dA, prob.system.B + dB)
    sx, su = worst_case_peaks(res, true, prob.X, prob.U, prob.x0, prob.sigma_w, 0.1)
    sim = simulate_worst_case(res, true, prob.X, prob.U, prob.x0, prob.sigma_w, 0.1)
    assert sim.ratio == pytest.approx(max(sx, su), rel=1e-9)
    assert sim.ratio == pytest.approx(sim.inputs.ratio, rel=1e-9) and sim.peak <= max(sx, su) + 1e-12
    assert set(np.unique(np.abs(sim.inputs.eta))) <= {0.0, 0.1}
    with pytest.raises(ValueError, match="unstable"):
        worst_case_inputs(np.zeros((1, 2)), section6.true_system(), prob.X, prob.U, prob.x0, 0.1)
    with pytest.raises(TypeError, match="X must be a Polytope"):
        worst_case_inputs(res, true, prob.X.F, prob.U, prob.x0, 0.1)


def test_nominal_controller_fails_the_check():
    """Proposition 2.1's controller with its state constraint active: on the estimate its margin
    is 0, on true systems of the budget the exact worst case leaves the box, and the simulated
    worst-case disturbance does leave it."""
    di = section6.true_system()
    setting = safety.SafetySetting("double integrator", di.A, di.B, 1.3, 2.0, (0.0, 0.0), 0.01,
                                   0.0, 20, 7)
    prob, unc = setting.problem(), setting.uncertainty()
    nominal = cl.synthesize(prob, setting.L)
    assert 1 - max(worst_case_peaks(nominal, prob.system, prob.X, prob.U, prob.x0, 0.1, 0.0)) < 1e-5
    check = safety.check_errors(nominal, prob, unc, boundary.sample_errors(prob.system, unc, 20, 1))
    assert check.unsafe.sum() >= 5 and check.margin.min() < -0.05
    assert np.all(check.stable) and not check.refuted.any()
    assert np.all(check.attained[check.unsafe] > 1.0)        # the simulation violates X too


def test_robust_controller_fails_ten_times_its_budget():
    setting = next(s for s in safety_grid.fast_settings(20)
                   if s.plant == "double integrator" and s.r_x == 2.0 and s.kind == "robust")
    prob, unc = setting.problem(), setting.uncertainty()
    res = cl.synthesize(prob, setting.L, uncertainty=unc)
    own = safety.check_errors(res, prob, unc, boundary.sample_errors(prob.system, unc, 20, 2))
    assert not own.unsafe.any() and own.margin.min() > 0.2
    big = cl.Uncertainty.uniform(10 * setting.eps)
    check = safety.check_errors(res, prob, big, boundary.sample_errors(prob.system, big, 40, 2))
    assert check.unsafe.sum() >= 1 and check.margin.min() < 0
    assert not check.refuted.any()


def test_unstable_true_system_counts_as_unsafe():
    di = section6.true_system()
    prob = section6.problem(di)
    check = safety.check_errors(np.zeros((1, 2)), prob, cl.Uncertainty.uniform(0.01),
                                [("rows", np.zeros((2, 2)), np.zeros((2, 1)))])
    assert not check.stable[0] and check.unsafe[0] and check.margin[0] == -np.inf
    assert np.isnan(check.attained[0]) and not check.refuted[0]


def test_bad_settings_name_the_argument():
    di = section6.true_system()
    with pytest.raises(ValueError, match="x0"):
        safety.SafetySetting("di", di.A, di.B, 8.0, 4.0, (0.0,), 0.01, 0.0, 10, 0)
    with pytest.raises(ValueError, match="eps"):
        safety.SafetySetting("di", di.A, di.B, 8.0, 4.0, (0.0, 0.0), -0.01, 0.0, 10, 0)
    with pytest.raises(TypeError, match="setting must be a SafetySetting"):
        safety.check_setting("di")
    with pytest.raises(ValueError, match="unknown plants"):
        safety_grid.settings(10, names=["pendulum"])
    with pytest.raises(ValueError, match="errors is empty"):
        safety.check_errors(np.zeros((1, 2)), section6.problem(), cl.Uncertainty.uniform(0.01), [])
