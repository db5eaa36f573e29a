"""The safe learning loop (cl.safe_learning_loop, issue 8) on the double integrator and a
3-state plant: safety on the true system at every step of every episode (exact worst case),
budgets that never grow, a final controller better than the first, the defined behaviour for
infeasible designs and bad data; and its pieces: the bootstrap over a schedule of controllers,
the update rule, the exact worst case from a mid-trajectory state, the running cost, the trials,
the widget and the plots."""
import base64

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import cslqr_lib as cl  # noqa: E402
from cslqr_lib.analysis.closed_loop import true_cost  # noqa: E402
from cslqr_lib.learning import bootstrap as bs  # noqa: E402
from cslqr_lib.learning import coverage_check  # noqa: E402
from cslqr_lib.learning import safe_loop as loop_module  # noqa: E402
from cslqr_lib.learning.certainty_equivalence import (compare_certainty_equivalence,  # noqa: E402
                                                      worst_case_runs)
from cslqr_lib.learning.evaluation import running_cost, worst_case_from_state  # noqa: E402
from cslqr_lib.learning.history import KEPT, LOWERED  # noqa: E402
from cslqr_lib.learning.schedule import (Segment, bootstrap_schedule,  # noqa: E402
                                         schedule_excitation, simulate_schedule)
from cslqr_lib.theory.learning_trials import bootstrap_coverage, loop_trial, loop_trials, stack  # noqa: E402
from cslqr_lib.learning.update import choose_factor, update_uncertainty  # noqa: E402
from cslqr_lib.model import section6  # noqa: E402
from cslqr_lib.model.plants import box_problem  # noqa: E402
from cslqr_lib.notebook.loop_widget import SafeLearningWidget  # noqa: E402
from cslqr_lib.plotting import learning_loop as pl  # noqa: E402
from cslqr_lib.theory.estimation import simulate_batch, uniform_noise, worst_case_peaks  # noqa: E402

SEEDS = (0, 1, 2)


def di_setting():
    """Section 6's double integrator (sigma_w = 0.1), a coarse estimate (prior eps = 0.03)."""
    true = section6.true_system()
    prior = cl.Uncertainty.uniform(0.03)
    return true, section6.problem(cl.perturb(true, prior, rng=np.random.default_rng(0))), prior


def p3_setting(plant3):
    """The 3-state, 2-input plant, boxes 6 and 3, sigma_w = 0.02, prior eps = 0.02."""
    prior = cl.Uncertainty.uniform(0.02)
    est = cl.perturb(plant3, prior, rng=np.random.default_rng(0))
    return plant3, box_problem(est, 6.0, 3.0, 0.02), prior


DI_OPTIONS = dict(L=15, sigma_eta=0.2, episodes=4, T=[300, 600, 1200, 2400], n_boot=200)
P3_OPTIONS = dict(L=10, sigma_eta=0.3, episodes=3, T=[400, 800, 1600], n_boot=200)


@pytest.fixture(scope="module")
def loops(plant3):
    """Three loops (seeds) on each plant."""
    out = {}
    for name, (true, prob, prior), options in (("di", di_setting(), DI_OPTIONS),
                                                ("plant3", p3_setting(plant3), P3_OPTIONS)):
        out[name] = (true, prob, prior,
                     [cl.safe_learning_loop(true, prob, prior, rng=s, **options) for s in SEEDS])
    return out


# ---------------------------------------------------------------- the "done when"

@pytest.mark.parametrize("plant", ["di", "plant3"])
def test_no_constraint_violation_at_any_step(loops, plant):
    true, prob, prior, hists = loops[plant]
    for h in hists:
        stages = list(h.episodes) + [h.final_stage]
        for s in stages:
            ev = s.evaluation
            # exact worst case over every admissible w and eta from the episode's start
            assert ev.state_ratio <= 1.0 and ev.input_ratio <= 1.0, s.action
            assert ev.margin >= 0.0
            # ... and what the true system actually did, step by step
            x, u = s.trajectory.x, s.trajectory.u
            assert np.all(x @ prob.X.F.T <= prob.X.b + 1e-12)
            assert np.all(u @ prob.U.F.T <= prob.U.b + 1e-12)
            assert ev.observed_margin >= ev.margin - 1e-9      # realised <= worst case
        assert np.all(h.margins() >= 0)


@pytest.mark.parametrize("plant", ["di", "plant3"])
def test_budgets_never_grow_and_do_shrink(loops, plant):
    true, prob, prior, hists = loops[plant]
    budgets = np.array([h.budgets() for h in hists])            # (trials, E+1, 4)
    assert np.all(np.diff(budgets, axis=1) <= 1e-15)             # every trial, every budget
    median = np.median(budgets, axis=0)
    assert np.all(np.diff(median, axis=0) <= 1e-15)              # so the median too
    # learning happened: eps_B_inf of the final design is well below the prior in the median
    assert median[-1, 3] < 0.8 * prior.eps_B_inf
    inside = np.array([h.summary().inside for h in hists])
    assert np.all(inside[:, 0])                                  # the prior holds by construction
    # A sanity check, not a coverage test (the rows are dependent: a budget persists across
    # designs); the coverage of the bounds is checked in test_bootstrap.py and
    # test_schedule_bootstrap_covers.
    assert inside.mean() >= 0.75


@pytest.mark.parametrize("plant", ["di", "plant3"])
def test_final_controller_beats_the_first(loops, plant):
    true, prob, prior, hists = loops[plant]
    for h in hists:
        sub = h.suboptimality()
        assert np.all(np.isfinite(sub))
        assert sub[-1] < sub[0]
        assert sub[-1] < 0.5 * sub[0]                            # no excitation, smaller budget
        assert h.final.sigma_eta == 0.0 and h.final.uncertainty is not None
        assert h.final.bound <= h.episodes[0].bound + 1e-9       # the certificate did not worsen
        # the certified bound holds on the true system (3.1): J <= J_hat / (1 - gamma)
        assert np.all(h.true_costs() <= h.bounds())


@pytest.mark.parametrize("plant", ["di", "plant3"])
def test_no_controller_beats_j_star(loops, plant):
    """J* is the certified lower end of the bracket of the constrained optimum
    (cslqr_lib.sls.optimum): every controller the loop ran meets the constraints on the true
    system (test above), so none may cost less, with or without its excitation."""
    true, prob, prior, hists = loops[plant]
    for h in hists:
        assert np.all(np.isfinite(h.optimal_costs()))
        assert np.all(h.true_costs() >= h.optimal_costs() * (1 - 1e-9))
        assert np.all(h.running_costs() >= h.true_costs() * (1 - 1e-12))


def test_history_interface(loops):
    true, prob, prior, hists = loops["di"]
    h = hists[0]
    assert isinstance(h, cl.LearningHistory) and isinstance(h.final, cl.SynthesisResult)
    assert len(h.episodes) == 4 and list(h.samples()) == [0, 300, 900, 2100, 4500]
    for i, e in enumerate(h.episodes):
        T = DI_OPTIONS["T"][i]
        assert isinstance(e.uncertainty, cl.Uncertainty)
        assert isinstance(e.estimate, cl.LinearSystem)
        assert e.result.sigma_eta > 0 and e.result.uncertainty == e.uncertainty
        np.testing.assert_allclose(e.result.problem.system.A, e.estimate.A)
        assert e.trajectory.x.shape == (T + 1, 2) and e.trajectory.u.shape == (T, 1)
        np.testing.assert_allclose(e.trajectory.x[0], e.start)
        if i:
            np.testing.assert_array_equal(e.start, h.episodes[i - 1].trajectory.x[-1])
        assert np.all(np.abs(e.excitation) <= e.sigma_eta)
        assert e.controller_episode <= i
    np.testing.assert_array_equal(h.final_stage.start, h.episodes[-1].trajectory.x[-1])
    # the inputs include the excitation: u - K x is exactly the applied eta
    segs = [Segment(*p) for p in _segments(h)]
    x, u = h.data()
    np.testing.assert_allclose(schedule_excitation(x, u, segs),
                               np.vstack([e.excitation for e in h.episodes]), atol=1e-10)
    assert "final" in h.table() and h.summary().budgets.shape == (5, 4)


def test_safe_event_confidence_counts_every_bound_offered(loops):
    """The union bound is over every bootstrap bound offered (one per episode, kept or not),
    not only over those used: which one is used depends on the data. Some loop here kept the
    prior after a bootstrap (the first bounds, on 300 transitions, are larger than the prior),
    so the former count of the bounds used gives a larger, invalid number there."""
    hists = loops["di"][3] + loops["plant3"][3]
    for h in hists:
        E = len(h.episodes)
        assert h.bootstraps_offered == E and h.settings["prior_confidence"] == 1.0
        assert h.safe_event_confidence == pytest.approx(1 - E * 0.05)
        assert h.joint_confidence == h.safe_event_confidence      # the former name still works
    fewer = [h for h in hists if h.bootstraps_used < h.bootstraps_offered]
    assert fewer
    for h in fewer:                                               # the former definition fails
        assert h.joint_confidence < 1 - h.bootstraps_used * 0.05 - 0.01


def test_safe_event_confidence_counts_a_statistical_prior():
    true, prob, prior = di_setting()
    h = cl.safe_learning_loop(true, prob, prior, episodes=2, T=100, rng=0, evaluate=False,
                              confidence=0.9, prior_confidence=0.99)
    assert h.safe_event_confidence == pytest.approx(1 - 0.01 - 2 * 0.1)
    h.settings["confidence"] = 0.5                # read from the bounds themselves, not settings
    assert h.safe_event_confidence == pytest.approx(0.79)
    assert h.episodes[0].bootstrap.confidence == 0.9


def _segments(h):
    """(controller, steps, reset) of each episode, one controller object per design."""
    ctrls, out = {}, []
    for e in h.episodes:
        c = ctrls.setdefault(e.controller_episode, e.result.controller())
        out.append((c, e.steps, e.controller_episode == e.index))
    return out


def test_the_truth_never_reaches_a_design(monkeypatch):
    true, prob, prior = di_setting()
    seen = []
    real = loop_module.synthesize

    def spy(p, L, **kw):
        seen.append(p.system)
        return real(p, L, **kw)
    monkeypatch.setattr(loop_module, "synthesize", spy)
    h = cl.safe_learning_loop(true, prob, prior, episodes=2, T=200, rng=3, evaluate=False)
    assert seen and all(not np.array_equal(s.A, true.A) for s in seen)
    assert h.episodes[0].evaluation is None
    with pytest.raises(ValueError, match="evaluate=False"):
        h.margins()
    h2 = cl.safe_learning_loop(true, prob, prior, episodes=2, T=200, rng=3)
    np.testing.assert_array_equal(h.bounds(), h2.bounds())     # evaluation changes nothing
    np.testing.assert_array_equal(h.data()[0], h2.data()[0])


# ---------------------------------------------------------------- defined behaviour

def test_infeasible_excitation_is_lowered():
    true, prob, prior = di_setting()
    h = cl.safe_learning_loop(true, prob, prior, sigma_eta=0.5, episodes=1, T=100, rng=0)
    e = h.episodes[0]
    assert e.action == LOWERED and 0 < e.sigma_eta < 0.5
    assert e.attempts[0][0] == 0.5 and "infeasible" in e.attempts[0][1]
    assert e.evaluation.margin >= 0


def test_infeasible_redesign_keeps_the_running_controller(monkeypatch):
    """After the first design every synthesis fails: the first controller keeps running, its
    internal state carried on (no reset), safely; the final stage keeps it with eta = 0."""
    true, prob, prior = di_setting()
    real, calls = loop_module.synthesize, []

    def first_only(p, L, **kw):
        calls.append(1)
        if len(calls) > 1:
            raise cl.InfeasibleError("forced", family="state/input polytope G^tau", proof="test double")
        return real(p, L, **kw)
    monkeypatch.setattr(loop_module, "synthesize", first_only)
    # evaluate=False: J* would call the patched synthesize too
    h = cl.safe_learning_loop(true, prob, cl.Uncertainty.uniform(0.03), episodes=3, T=150,
                              rng=1, evaluate=False, redesign_unchanged=True)
    assert [e.controller_episode for e in h.episodes] == [0, 0, 0]
    assert all(e.action.startswith(KEPT) for e in h.episodes[1:])
    assert h.final_stage.action.startswith(KEPT) and h.final_stage.controller_episode == 0
    assert h.final is h.episodes[0].result
    # one continuous closed loop: the whole run equals one simulation of K from x0
    x, u = h.data()
    w = x[1:] - x[:-1] @ true.A.T - u @ true.B.T
    eta = np.vstack([e.excitation for e in h.episodes])
    ref = cl.simulate(true, h.episodes[0].result.controller(), prob.x0, w, eta)
    np.testing.assert_allclose(ref.x, x, atol=1e-9)
    # the final stage runs it on with eta = 0
    xf, uf = h.final_stage.trajectory.x, h.final_stage.trajectory.u
    wf = xf[1:] - xf[:-1] @ true.A.T - uf @ true.B.T
    ref = cl.simulate(true, h.episodes[0].result.controller(), prob.x0, np.vstack([w, wf]),
                      np.vstack([eta, np.zeros_like(uf)]))
    np.testing.assert_allclose(ref.x[-len(xf):], xf, atol=1e-9)
    # its worst case from the carried-on state is still safe
    monkeypatch.setattr(loop_module, "synthesize", real)
    K, s = h.episodes[0].result, h.episodes[2]
    n_int = K.controller().matrices()[0].shape[0]
    _, _, xi = simulate_schedule(true, [Segment(K.controller(), len(u) - s.steps)], prob.x0,
                                 w[None, :-s.steps], eta[None, :-s.steps])
    ratios = worst_case_from_state(K, true, prob.X, prob.U, np.concatenate([s.start, xi[0]]),
                                   prob.sigma_w, s.sigma_eta)
    assert max(ratios) <= 1 and xi.shape == (1, n_int)


def test_optimal_cost_from_the_episode_start_for_a_kept_controller(monkeypatch):
    """Suboptimality compares like with like: J* is computed from the state where each episode
    (and the final stage) starts, also when the controller running was designed earlier and kept
    (before, a kept controller carried the J* of its own design state). J* is replaced by a
    function of the state, so every value says which state it was computed at."""
    true, prob, prior = di_setting()
    real, calls, asked = loop_module.synthesize, [], []

    def first_only(p, L, **kw):
        calls.append(1)
        if len(calls) > 1:
            raise cl.InfeasibleError("forced", family="state/input polytope G^tau", proof="test double")
        return real(p, L, **kw)

    def j_star(p, true_system, x0, L_star):
        asked.append(np.array(x0))
        return 1.0 + 10.0 * float(np.abs(x0).sum())
    monkeypatch.setattr(loop_module, "synthesize", first_only)
    monkeypatch.setattr(loop_module, "optimal_cost", j_star)
    h = cl.safe_learning_loop(true, prob, prior, episodes=3, T=100, rng=1,
                              redesign_unchanged=True)
    assert [e.controller_episode for e in h.episodes] == [0, 0, 0]
    assert h.final_stage.action.startswith(KEPT)
    stages = list(h.episodes) + [h.final_stage]
    starts = [s.start for s in stages]
    assert len({tuple(x) for x in starts}) == 4                    # four different states
    for s in stages:
        assert s.evaluation.optimal_cost == pytest.approx(j_star(prob, true, s.start, 0))
    np.testing.assert_allclose(h.optimal_costs(), [1 + 10 * np.abs(x).sum() for x in starts])
    np.testing.assert_allclose(h.suboptimality(), h.running_costs() / h.optimal_costs() - 1)


def test_first_design_infeasible_raises_before_anything_runs(monkeypatch):
    true, prob, _ = di_setting()
    ran = []
    monkeypatch.setattr(loop_module, "simulate_schedule", lambda *a, **k: ran.append(1))
    with pytest.raises(cl.InfeasibleError, match="first design.*smaller prior") as info:
        cl.safe_learning_loop(true, prob, cl.Uncertainty.uniform(0.2), episodes=2, T=100, rng=0)
    assert info.value.family.startswith("infeasible") and not ran


def test_short_episodes_raise_before_anything_runs(monkeypatch):
    true, prob, prior = di_setting()
    monkeypatch.setattr(loop_module, "design_at", lambda *a, **k: pytest.fail("designed"))
    with pytest.raises(cl.DataError, match="T = 10 steps.*at least 23") as info:
        cl.safe_learning_loop(true, prob, prior, T=10)
    assert info.value.reason == "too short"


def test_bad_data_mid_run_stops_before_a_design(monkeypatch):
    true, prob, prior = di_setting()
    real_boot, real_design, designs = loop_module.bootstrap_schedule, loop_module.design_at, []

    def failing_boot(x, u, segments, *a, **k):
        if len(segments) == 2:
            raise cl.DataError("not exciting (injected)", reason="not exciting")
        return real_boot(x, u, segments, *a, **k)

    def counting(*a, **k):
        designs.append(1)
        return real_design(*a, **k)
    monkeypatch.setattr(loop_module, "bootstrap_schedule", failing_boot)
    monkeypatch.setattr(loop_module, "design_at", counting)
    with pytest.raises(cl.DataError, match="injected") as info:
        cl.safe_learning_loop(true, prob, prior, episodes=3, T=100, rng=0,
                              redesign_unchanged=True)
    assert len(info.value.history.episodes) == 1 and len(designs) == 2


@pytest.mark.parametrize("kwargs,error,match", [
    (dict(true_system="A"), TypeError, "true_system must be a LinearSystem"),
    (dict(prob=None), TypeError, "prob must be a ConstrainedLQR"),
    (dict(prior=0.03), TypeError, "prior must be an Uncertainty"),
    (dict(true_system=cl.LinearSystem(np.eye(3), np.ones((3, 1)))), ValueError, "n = 3"),
    (dict(T=[100, 100]), ValueError, "T has 2 entries but episodes = 3"),
    (dict(T="100"), TypeError, "T must be a positive int"),
    (dict(T=[100, 0, 100]), ValueError, "T\\[1\\]"),
    (dict(confidence=1.5), ValueError, "confidence must lie strictly between 0 and 1"),
    (dict(confidence=0.99, n_boot=50), ValueError, "n_boot >= 200"),
    (dict(sigma_eta=-0.1), ValueError, "sigma_eta"),
    (dict(backoff=(1.0, 2.0)), ValueError, "backoff"),
    (dict(episodes=0), ValueError, "episodes"),
    (dict(final_T=2.5), ValueError, "final_T must be an int"),
    (dict(prior_confidence=0.0), ValueError, "prior_confidence must lie in \\(0, 1\\]"),
    (dict(prior_confidence=1.5), ValueError, "prior_confidence must lie in"),
    (dict(prior_confidence="high"), TypeError, "prior_confidence"),
])
def test_bad_arguments(kwargs, error, match):
    true, prob, prior = di_setting()
    args = dict(true_system=true, prob=prob, prior=prior, episodes=3, T=100)
    args.update(kwargs)
    with pytest.raises(error, match=match):
        cl.safe_learning_loop(**args)


# ---------------------------------------------------------------- the bootstrap over a schedule

@pytest.fixture(scope="module")
def two_controllers():
    true, prob, prior = di_setting()
    K1 = cl.synthesize(prob, 15, uncertainty=prior, sigma_eta=0.2).controller()
    K2 = cl.synthesize(prob.replace(x0=np.array([0.3, -0.2])), 15,
                       uncertainty=cl.Uncertainty.uniform(0.01), sigma_eta=0.1).controller()
    return true, K1, K2


def test_schedule_of_one_equals_the_closed_loop_bootstrap(two_controllers):
    true, K1, _ = two_controllers
    x, u = simulate_batch(true, K1, np.zeros(2), uniform_noise(0, (1, 120, 2), 0.1),
                          uniform_noise(1, (1, 120, 1), 0.2))
    a = bs.bootstrap_estimate(x[0], u[0], 0.9, 200, 7, controller=K1)
    b = bootstrap_schedule(x[0], u[0], [Segment(K1, 120)], 0.9, 200, 7)
    np.testing.assert_allclose(b.errors, a.errors, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(b.A_hat, a.A_hat, atol=1e-12)


def test_schedule_bootstrap_covers(two_controllers):
    """Two controllers, the second started at rest mid-trajectory with its own excitation: the
    joint coverage of the 0.9 bound is not more than 0.05 below 0.9. The check
    (cslqr_lib.learning.coverage_check) passes only when an exact one-sided binomial test
    rejects "coverage <= 0.85" at alpha = 1e-3, so a bound covering 0.85 or less fails with
    probability >= 0.999; 1287 independent trials (coverage_check.trials_needed) make a bound
    at its stated 0.9 pass with probability >= 0.99 (it needs >= 1133 covered). The former 120
    trials, failing only when a binomial test put the coverage below 0.9 at 1e-3, passed an
    observed 0.81."""
    true, K1, K2 = two_controllers
    rng = np.random.default_rng(11)
    trials = coverage_check.trials_needed(0.9, 0.05, 1e-3, 0.99)
    assert trials == 1287
    segs = [Segment(K1, 40), Segment(K2, 40)]
    w = uniform_noise(rng, (trials, 80, 2), 0.1)
    eta = np.concatenate([uniform_noise(rng, (trials, 40, 1), 0.2),
                          uniform_noise(rng, (trials, 40, 1), 0.1)], axis=1)
    x, u, _ = simulate_schedule(true, segs, np.zeros(2), w, eta)
    covered = np.empty(trials, dtype=bool)
    for i in range(trials):
        r = bootstrap_schedule(x[i], u[i], segs, 0.9, 200, rng)
        if i < 20:
            np.testing.assert_allclose(r.eta, eta[i], atol=1e-10)
        err = bs.error_norms(r.A_hat - true.A, r.B_hat - true.B)
        covered[i] = np.all(err <= np.array([getattr(r.uncertainty, f) for f in bs.FIELDS]))
    check = coverage_check.coverage_check(covered, None, 0.9, 0.05, 1e-3)
    print(check.summary())
    assert check.passed, check.summary()
    assert check.coverage < 1                                       # not vacuous either


def test_schedule_bad_data(two_controllers):
    true, K1, K2 = two_controllers
    x, u, _ = simulate_schedule(true, [Segment(K1, 60)], np.zeros(2),
                                uniform_noise(0, (1, 60, 2), 0.1), uniform_noise(1, (1, 60, 1), 0.2))
    x, u = x[0], u[0]
    nan = x.copy()
    nan[5, 0] = np.nan
    static = np.array([[-1.0, -1.5]])
    xs, us, _ = simulate_schedule(true, [Segment(static, 60)], np.zeros(2),
                                  uniform_noise(2, (1, 60, 2), 0.1), np.zeros((1, 60, 1)))
    for args, reason in (((x[:-1], u, [Segment(K1, 60)]), "shape"),
                         ((nan, u, [Segment(K1, 60)]), "non-finite"),
                         ((x[:11], u[:10], [Segment(K1, 10)]), "too short"),
                         ((xs[0], us[0], [Segment(static, 60)]), "not exciting")):
        with pytest.raises(cl.DataError) as info:
            bootstrap_schedule(*args, rng=0)
        assert info.value.reason == reason
    with pytest.raises(ValueError, match="add up"):
        bootstrap_schedule(x, u, [Segment(K1, 30)], rng=0)
    with pytest.raises(ValueError, match="carries on"):
        bootstrap_schedule(x, u, [Segment(K1, 30), Segment(K2, 30, reset=False)], rng=0)
    with pytest.raises(ValueError, match="controller must have shape"):
        bootstrap_schedule(x, u, [Segment(np.zeros((2, 2)), 60)], rng=0)
    with pytest.raises(TypeError, match="Segment"):
        bootstrap_schedule(x, u, [(K1, 60)], rng=0)


# ---------------------------------------------------------------- the update rule

def test_update_keeps_the_smaller_matrix_by_matrix():
    M = np.zeros((2, 2))
    assert choose_factor(M, (0.03, 0.03), M + 0.001, (0.01, 0.01))[2] == "bootstrap"
    assert choose_factor(M, (0.03, 0.03), M + 0.001, (0.05, 0.05))[2] == "kept"
    # a tight bootstrap inf-ball moved to the current centre tightens that budget only
    c, e, src = choose_factor(M, (0.03, 0.03), M + 0.001, (0.05, 0.01))
    assert src == "kept, tightened by the bootstrap" and e == (0.03, 0.012)
    c, e, src = choose_factor(M, (0.03, 0.03), M + 0.001, (0.005, 0.05))
    assert src == "kept, tightened by the bootstrap" and e[0] < 0.03 and e[1] == 0.03
    rng = np.random.default_rng(0)
    for _ in range(200):                       # sound and monotone on random cases
        truth = rng.normal(size=(2, 2)) * 0.01
        Mc, Mn = truth + rng.normal(size=(2, 2)) * 0.01, truth + rng.normal(size=(2, 2)) * 0.01
        ec = (np.linalg.norm(truth - Mc, 2) * rng.uniform(1, 2),
              np.linalg.norm(truth - Mc, np.inf) * rng.uniform(1, 2))
        en = (np.linalg.norm(truth - Mn, 2) * rng.uniform(1, 2),
              np.linalg.norm(truth - Mn, np.inf) * rng.uniform(1, 2))
        C, (e2, einf), _ = choose_factor(Mc, ec, Mn, en)
        assert e2 <= ec[0] and einf <= ec[1]
        assert np.linalg.norm(truth - C, 2) <= e2 * (1 + 1e-12)
        assert np.linalg.norm(truth - C, np.inf) <= einf * (1 + 1e-12)
    est = cl.LinearSystem(np.eye(2), np.ones((2, 1)))
    d = update_uncertainty(est, cl.Uncertainty.uniform(0.03),
                           cl.LinearSystem(np.eye(2) + 1e-3, np.ones((2, 1)) + 0.01),
                           cl.Uncertainty(0.01, 0.05, 0.01, 0.05))
    assert (d.source_A, d.source_B) == ("bootstrap", "kept") and d.used_bootstrap and d.kept
    np.testing.assert_array_equal(d.estimate.B, est.B)
    with pytest.raises(TypeError, match="proposed must be"):
        update_uncertainty(est, cl.Uncertainty.uniform(0.03), est, 0.01)


# ---------------------------------------------------------------- evaluation pieces

def test_worst_case_from_state(two_controllers):
    true, K1, _ = two_controllers
    _, prob, _ = di_setting()
    x0 = np.array([0.4, -0.3])
    a = worst_case_from_state(K1, true, prob.X, prob.U, x0, 0.1, 0.2, tol=1e-10)
    b = worst_case_peaks(K1, true, prob.X, prob.U, x0, 0.1, 0.2)
    np.testing.assert_allclose(a, b, rtol=1e-9)
    # from a carried-on internal state: the free response is the simulated one
    _, _, xi = simulate_schedule(true, [Segment(K1, 30)], x0, uniform_noise(0, (1, 30, 2), 0.1),
                                 uniform_noise(1, (1, 30, 1), 0.2))
    s0 = np.concatenate([x0, xi[0]])
    free, _, _ = simulate_schedule(true, [Segment(K1, 50, reset=False)], x0,
                                   np.zeros((1, 50, 2)), np.zeros((1, 50, 1)), xi0=xi[0])
    ratios = worst_case_from_state(K1, true, prob.X, prob.U, s0, 0.1, 0.2)
    noise_free = worst_case_from_state(K1, true, prob.X, prob.U, s0, 0.0, 0.0)
    assert noise_free[0] == pytest.approx(np.max(free[0] @ prob.X.F.T / prob.X.b), rel=1e-6)
    assert ratios[0] > noise_free[0] and ratios[1] > noise_free[1]
    with pytest.raises(ValueError, match="s0 must have"):
        worst_case_from_state(K1, true, prob.X, prob.U, np.zeros(5), 0.1, 0.2)


def test_running_cost_is_the_average_cost(two_controllers):
    true, K1, _ = two_controllers
    Q, R = np.eye(2), np.eye(1)
    rng = np.random.default_rng(0)
    x, u = simulate_batch(true, K1, np.zeros(2), uniform_noise(rng, (40, 3000, 2), 0.1),
                          uniform_noise(rng, (40, 3000, 1), 0.2))
    avg = (np.sum(x[:, 500:-1] ** 2, axis=2) + np.sum(u[:, 500:] ** 2, axis=2)).mean()
    J = running_cost(K1, true, Q, R, 0.1, 0.2)
    assert avg / (0.1 ** 2 / 3) == pytest.approx(J ** 2, rel=0.03)
    assert running_cost(K1, true, Q, R, 0.1, 0.0) == pytest.approx(
        true_cost(K1, true, Q, R))


def test_certainty_equivalence_violates_where_robust_does_not():
    true = section6.true_system()
    unc = cl.Uncertainty.uniform(0.003)
    prob = section6.problem(cl.perturb(true, unc, rng=np.random.default_rng(0)), x0=(2.0, 0.0),
                            r_u=1.0)
    c = compare_certainty_equivalence(prob, unc, 15, 12, rng=0)
    n_ce, n_rob = c.violations
    assert n_ce >= 3 and n_rob == 0
    runs = worst_case_runs(c)
    ce, rob = runs["certainty equivalent"], runs["robust"]
    # the simulated worst-case disturbance reaches the exact worst case, above the bound for CE
    assert ce.value > ce.bound and rob.value < rob.bound
    assert ce.trajectory.u[ce.k] @ prob.U.F[ce.row] == pytest.approx(ce.value, rel=1e-9)


# ---------------------------------------------------------------- trials, widget, plots

def test_trials_are_seeded_per_task():
    true, prob, prior = di_setting()
    opts = dict(episodes=2, T=100, L=15)
    out = loop_trials(true, prob, prior, 2, seed=5, n_jobs=1, **opts)
    again = loop_trial(true, prob, prior, 5, 1, opts)
    np.testing.assert_array_equal(out[1].budgets, again.budgets)
    (hist,) = loop_trials(true, prob, prior, 1, seed=5, n_jobs=1, histories=True, **opts)
    assert isinstance(hist, cl.LearningHistory)
    np.testing.assert_array_equal(hist.summary().budgets, out[0].budgets)
    st = stack(out)
    np.testing.assert_array_equal(stack([hist])["bounds"][0], st["bounds"][0])
    assert st["budgets"].shape == (2, 3, 4) and st["margins"].shape == (2, 3)
    assert np.all(st["margins"] >= 0) and np.all(np.isfinite(st["suboptimality"]))
    with pytest.raises(ValueError, match="empty"):
        stack([])


def test_bootstrap_coverage_experiment(two_controllers):
    true, K1, _ = two_controllers
    cov = bootstrap_coverage(true, K1, [60, 240], 0.1, 0.2, 6, confidence=0.9, n_boot=100,
                             chunk=3, n_jobs=1)
    assert cov.bounds.shape == (6, 2, 4) == cov.errors.shape
    assert np.all((cov.coverage >= 0) & (cov.coverage <= 1))
    assert cov.theorem[1] < cov.theorem[0]
    assert np.median(cov.spectral(), axis=0)[1] < np.median(cov.spectral(), axis=0)[0]


def test_widget_follows_the_conventions():
    before = plt.get_fignums()
    w = SafeLearningWidget(episodes=2, T=200)
    w.show()
    assert w.message == ""
    (out,) = w.output.outputs
    first = base64.b64decode(out["data"]["image/png"])
    assert first[:8] == b"\x89PNG\r\n\x1a\n"
    for name, s in w.sliders.items():
        assert s.continuous_update is False and s.description == name
    assert {"sigma_eta", "T", "confidence"} == set(w.sliders)
    assert w.update(sigma_eta=0.15) == ""
    (out,) = w.output.outputs
    assert base64.b64decode(out["data"]["image/png"]) != first
    bad = SafeLearningWidget(prior=cl.Uncertainty.uniform(0.2), episodes=1, T=100)
    bad.show()
    assert bad.message.startswith("Infeasible") and "\n" not in bad.message.strip()
    assert bad.output.outputs[0]["output_type"] == "stream"
    assert plt.get_fignums() == before


def test_plots(loops):
    true, prob, prior, hists = loops["di"]
    st = stack([h.summary() for h in hists])
    for fig, _ in (pl.plot_loop_budgets(st), pl.plot_loop_costs(st),
                   pl.plot_loop_margins(hists[0], stacked=st)):
        assert fig.axes and fig.axes[0].get_xlabel()
        plt.close(fig)
