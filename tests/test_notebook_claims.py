"""The numbers the notebooks' prose states, checked by calling the same library functions the
notebooks call (fast mode; the few claims that need paper scale are marked ``slow`` and skip
under ``CSLQR_FAST=1``), and the shape of the notebooks themselves: thin (at most about 40 code
lines outside folded check cells), committed without outputs, check cells folded and tagged,
no reference to notes outside the repository."""
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis.closed_loop import responses
from cslqr_lib.analysis.tube import worst_case_tube
from cslqr_lib.config import FAST
from cslqr_lib.model import section6
from cslqr_lib.theory import erratum
from cslqr_lib.notebook import fir_reduction as fir_checks, estimation_report as lc, sample_complexity as sc
from cslqr_lib.theory.estimation import response_constants
from cslqr_lib.notebook import parametrisation as pz
from cslqr_lib.notebook import suboptimality_report as rep
from cslqr_lib.notebook import tightening as tc
from cslqr_lib.theory.suboptimality import Experiment

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"
THIN = ["01_sls_parametrisation", "02_robust_constraint_tightening", "03_fir_reduction",
        "04_suboptimality_bounds", "05_estimation_theorem", "07_additive_vs_system_response",
        "09_your_own_plant", "10_against_robust_mpc", "11_after_the_paper"]
MAX_CODE_LINES = 40


def cells(stem):
    return json.loads((NOTEBOOKS / f"{stem}.ipynb").read_text(encoding="utf-8"))["cells"]


def is_check(cell):
    m = cell.get("metadata", {})
    return "check" in m.get("tags", []) and m.get("jupyter", {}).get("source_hidden") is True


def visible_code_lines(stem):
    """Non-blank code lines outside folded check cells."""
    return sum(sum(1 for line in "".join(c["source"]).splitlines() if line.strip())
               for c in cells(stem) if c["cell_type"] == "code" and not is_check(c))


# ----------------------------------------------------------------------------- the notebooks
@pytest.mark.parametrize("stem", THIN)
def test_notebook_is_thin(stem):
    n = visible_code_lines(stem)
    assert n <= MAX_CODE_LINES, f"{stem}: {n} code lines outside folded check cells"
    assert any(is_check(c) for c in cells(stem)), f"{stem} has no folded check cell"


@pytest.mark.parametrize("path", sorted(NOTEBOOKS.glob("*.ipynb")), ids=lambda p: p.stem)
def test_notebook_committed_clean(path):
    for c in json.loads(path.read_text(encoding="utf-8"))["cells"]:
        assert "id" in c, f"{path.name}: a cell without an id (nbformat 4.5 requires one)"
        if c["cell_type"] == "code":
            assert c["outputs"] == [] and c["execution_count"] is None, f"{path.name} has outputs"
            tags = c.get("metadata", {}).get("tags", [])
            if "check" in tags:       # what the rendered book hides, Lab folds
                assert "hide-input" in tags and is_check(c)
        src = "".join(c["source"])
        assert "NOTES" not in src, f"{path.name} still refers to NOTES: use docs/errata.md"


def test_no_reference_outside_the_repository():
    tracked = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True,
                             check=True).stdout.split()
    needles = ["../" + "shared", "/work/" + "shared", "NOTES" + ".md"]
    offenders = []
    for name in tracked:
        path = REPO / name
        if not path.is_file() or path.stat().st_size > 2_000_000:
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        offenders += [f"{name}: {n}" for n in needles if n in text]
    assert offenders == []


# ----------------------------------------------------------------------------- 00 and 06
@pytest.fixture(scope="module")
def prob():
    return section6.problem()


def test_00_eps_01_infeasible_and_the_l1_limits(prob):
    unc = cl.Uncertainty.uniform(0.1)
    for s in (None, 0, 1):
        p = prob if s is None else prob.replace(system=section6.estimate(0.1, s))
        assert cl.smallest_tau(p, unc, 15) >= 1                      # sound bound: infeasible for all
    assert cl.smallest_tau(prob, unc, 15, paper_l1=True) >= 1         # true system, printed bound too
    lim_sound = erratum.feasibility_limit(prob, 15, paper_l1=False, tol=1e-4)
    lim_printed = erratum.feasibility_limit(prob, 15, paper_l1=True, tol=1e-4)
    assert lim_sound < lim_printed < 0.1
    assert 0.065 < lim_sound < 0.075                                  # "eps below about 0.07"


def test_06_printed_bound_on_the_seed0_estimate(prob):
    """Notebook 06's text: with the printed bound the smallest tau on our estimate is about 0.95
    and the learning synthesis fails on the tightening, not on the L1 family."""
    unc = cl.Uncertainty.uniform(0.1)
    p = prob.replace(system=section6.estimate(0.1, 0))
    tau_printed = cl.smallest_tau(p, unc, 15, paper_l1=True)
    assert 0.94 < tau_printed < 0.96
    assert cl.smallest_tau(p, unc, 15) >= 1
    with pytest.raises(cl.InfeasibleError) as exc:
        cl.synthesize(p, 15, uncertainty=unc, sigma_eta=0.5, paper_l1=True)
    assert exc.value.family.startswith("state/input polytope")


# ----------------------------------------------------------------------------- 01
def test_01_parametrisation(prob):
    lqr = pz.static_gain_responses(prob)
    assert lqr.power_error < 1e-12 and lqr.recursion_error < 1e-12
    demo = pz.nonconvexity_demo(prob)
    v = demo.values
    assert v["K1"] == pytest.approx(0.6) and v["K2"] == pytest.approx(0.4)
    assert v["midpoint_gain"] == pytest.approx(4.4)                    # k1 (2 + k2) + noise at (2, 0)
    assert v["averaged_responses"] <= (v["K1"] + v["K2"]) / 2 + 1e-12
    assert demo.static_fit_residual > 0.1 and demo.recursion_error < 1e-12
    i, j = 60, 30                                                      # the grid is G of the gain there
    K = np.array([[demo.k1[i, j], demo.k2[i, j]]])
    G = worst_case_tube(responses(K, prob.system, 3)[0], np.array([1.0, 0.0]), 0.1, F=[[0.0, 1.0]],
                        horizon=2).upper[2, 0]
    assert demo.G[i, j] == pytest.approx(G, abs=1e-12)
    bf = pz.brute_force_check(prob)
    assert bf.n_sequences == 4096 and bf.max_difference < 1e-9 and bf.attained_gap < 1e-10
    idx = pz.index_erratum(prob.replace(x0=np.array([1.0, 0.0])), T=20, rng=0)   # erratum 8
    assert idx.corrected < 1e-12 and idx.printed > 0.05 and idx.scale > 0.5
    with pytest.raises(ValueError, match="T"):
        pz.index_erratum(prob, T=0)
    cost = pz.cost_three_ways(bf.result, prob, T=20_000)
    assert abs(cost.lyapunov - cost.taps) < 1e-8 * cost.taps
    assert abs(cost.simulated - cost.taps) < 0.05 * cost.taps
    assert cost.lqr <= cost.taps


# ----------------------------------------------------------------------------- 02
@pytest.fixture(scope="module")
def robust_design(prob):
    unc = cl.Uncertainty.uniform(0.03)
    p_hat = prob.replace(system=erratum.design_at(prob, 0.03, seed=0))
    return cl.synthesize(p_hat, L=15, uncertainty=unc)


def test_02_theorem_3_1_on_sampled_systems(robust_design):
    res = robust_design
    errors = tc.model_errors(res, n_random=8, rng=7)
    assert tc.error_system_difference(res, *errors[11]) < 1e-10
    corrected, printed = tc.sign_erratum(res, *errors[11], T=60)         # erratum 9
    assert corrected < 1e-10 and printed > 1e-2
    sg = tc.small_gain_check(res, errors)
    assert np.all(sg.hinf <= sg.gamma * (1 + 1e-6)) and sg.gamma < 1
    assert np.all(sg.spectral_radius < 1)
    tube = tc.tube_check(res, errors, n_original=5)
    assert np.all(tube.utilisation <= 1 + 1e-9) and np.all(tube.tightening_used <= 1 + 1e-9)
    assert tube.tightening_used.max() > 0.05                          # the check is not vacuous
    cmp = erratum.compare_l1(res.phi_x, res.phi_u, res.V, res.uncertainty)
    assert cmp.printed < cmp.realised <= cmp.sound                    # erratum 1 on this response


# Notebook 02's feasibility limits ("past eps of about 0.08", the sound L1 family failing before
# the printed one, eps = 0.1 and the widget's 0.09 infeasible) are asserted by the notebook's own
# check cell a9b289e8 on the limits its cell 5541c4e5 computes (same tolerance in fast mode,
# run by nbmake in make test; 9 CPU-s here computed them a second time), and the printed limit
# against the prose by tests/test_book_claims.py (claim 5541c4e5).


def test_02_printed_bound_controller(prob):
    found = tc.printed_bound_search(prob, 15, eps=0.075, gamma=0.99, tau=0.77, n_random=4,
                                    n_starts=1, maxfev=20)
    c = found.l1
    assert c.printed <= 0.77 + 1e-6 and c.sound > 1 and c.realised > 1
    assert 0.74 < found.smallest_tau["printed"] < 0.77                 # "the printed tau_min of about 0.75"
    assert 0.9 < found.smallest_tau["sound"] < 1                       # "the sound smallest L1 term is close to 1"
    assert not found.report.violation_found and not found.report.tube_exit_found


@pytest.mark.slow
@pytest.mark.skipif(FAST, reason="paper scale: runs without CSLQR_FAST=1")
def test_02_counterexample_search_at_paper_scale(prob):
    found = tc.printed_bound_search(prob, 15, eps=0.075, gamma=0.99, tau=0.77, n_random=400,
                                    n_starts=4, maxfev=600)
    assert not found.report.violation_found and not found.report.tube_exit_found


# ----------------------------------------------------------------------------- 03
def test_03_fir_reduction(prob):
    unc = cl.Uncertainty.uniform(0.02)
    p_hat = prob.replace(system=erratum.design_at(prob, 0.02, seed=0))
    tail = fir_checks.tail_demo(p_hat, unc, Ls=(6, 15))
    assert max(tail.optimised_tails.values()) < 1e-6
    assert np.linalg.norm(tail.fixed.V, 2) > 1e-3 and tail.realised_difference < 1e-10
    cost = fir_checks.cost_against_L(prob, p_hat, unc, Ls=(2, 4, 8, 16, 32, 64), Ls_robust=(15, 20))
    gap = cost.gap
    assert np.all(np.diff(cost.J_nominal) < 0) and -1e-7 <= gap[-1] < 1e-4
    assert np.all(gap[1:] <= gap[:-1] / 4)
    assert abs(cost.objective[-1] - cost.objective[-2]) < 0.01 * cost.objective[-1]
    sdp = fir_checks.hinf_sdp(cost.robust[0], unc)
    assert sdp.lower * (1 - 1e-6) <= sdp.sdp <= sdp.upper * (1 + 1e-6)
    assert sdp.grid_max <= sdp.lower + 1e-12
    cmp = fir_checks.lmi_vs_cuts(p_hat, 10, unc)
    assert cmp.cuts.info.get("hinf_method") == "cuts"
    assert abs(cmp.cost_cuts - cmp.cost_lmi) <= 1e-3 * cmp.cost_lmi


# ----------------------------------------------------------------------------- 04
@pytest.fixture(scope="module")
def experiment(prob):
    return Experiment(prob, L_gap=30)


def test_04_costs_and_cut_offs(experiment):
    star = rep.star_costs(experiment)
    assert abs(star.lyapunov - star.impulse) <= 1e-9 * star.lyapunov
    assert star.lqr <= star.taps <= 1.005 * star.lqr                   # J_star within 0.5 %
    assert 0.05 <= star.short / star.lqr - 1 <= 0.07                   # L = 15 costs about 6 %
    table = rep.gap_table(experiment, [0.005, 0.03])
    lo, hi = table.erratum5_window
    assert abs(table.eps_max_41 - 0.0119) < 5e-4 and abs(lo - 0.008) < 5e-4 and abs(hi - 0.016) < 5e-4
    small, large = table.rows
    assert small.details.M < 1e-6 and large.details.M == np.inf       # slack, then (4.2) infeasible
    assert small.thm41.applies and not large.thm41.applies


def test_04_theorem_4_1_and_truncation(experiment):
    tiny30 = experiment.evaluate(0.00025, 30, 1, rng=0)
    tiny15 = experiment.evaluate(0.00025, 15, 1, rng=100)
    assert abs(tiny30.thm41.value - 0.042) < 0.002                    # the bound is about 4 % ...
    assert tiny15.subopt().min() > tiny30.thm41.value                  # ... L = 15 exceeds it ...
    assert tiny30.subopt().max() < tiny30.thm41_zeta.value             # ... L = 30 stays below
    ratios = rep.bound_ratios([tiny30, experiment.evaluate(0.005, 30, 1, rng=1)])
    assert ratios.below and ratios.feasible_where_applies and ratios.ratios.min() >= 5
    a5 = rep.theorem_a5_table({30: [tiny30], 15: [tiny15]})
    for r in a5.rows:
        assert 60 < r.sound.terms["L_min"] < 150 and not r.sound.applies and not r.printed.applies
    assert (30, 0.00025) in a5.direct_applies and a5.below_where_direct_applies


def test_04_tail_resolution(experiment):
    tail = rep.tail_resolution(experiment, eps=0.001, L=30, L_fine=60)
    assert tail.holds_coarse and not tail.holds_fine
    assert 60 < tail.L_min_fine < 150


@pytest.mark.slow
@pytest.mark.skipif(FAST, reason="paper scale: runs without CSLQR_FAST=1")
def test_04_bounds_loose_by_5_to_100_at_paper_scale(experiment):
    eps = [0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.0075, 0.01, 0.0125]
    ratios = rep.bound_ratios(experiment.sweep(eps, 30, 5, seed=0))
    assert ratios.below and ratios.feasible_where_applies
    assert len(ratios.ratios) >= 3 and 5 <= ratios.ratios.min() and ratios.ratios.max() <= 200


# ----------------------------------------------------------------------------- 05
@pytest.fixture(scope="module")
def learning():
    from cslqr_lib.notebook.learning_widget import default_setting
    true, prob0, unc0 = default_setting()
    K = cl.synthesize(prob0, 15, uncertainty=unc0, sigma_eta=0.1)
    return true, prob0, unc0, K


def test_05_rate_and_ratio(learning):
    true, prob0, unc0, K = learning
    Ts = np.unique(np.logspace(2, np.log10(5000), 9).astype(int))
    rate = lc.rate_check(true, K, Ts, 0.1, 0.1, n_trials=40, rng=0)
    assert -0.6 <= rate.result.slope() <= -0.4                         # the T^-1/2 rate
    assert rate.ratio.max() / rate.ratio.min() <= 2 and rate.ratio.max() < 1
    assert lc.homogeneity(true, K, [300], [(0.1, 0.05), (0.4, 0.2)], n_trials=5) < 1e-7
    scaling = lc.ratio_scaling(true, {"static": lc.lqr_gain(true, prob0.Q, prob0.R), "sls": K},
                               [1, 2, 4, 8, 16], 0.1, n_trials=40, T=1000, rng=7)
    assert 0.8 <= scaling.slopes["static"] <= 1.2 and scaling.slopes["sls"] < 0.7


def test_05_learning_is_safe(learning):
    true, prob0, unc0, _ = learning
    fails = lc.infeasible_families(prob0, 15, [(unc0, 0.4), (unc0, 0.5)])
    assert fails[0] is None and fails[1] is not None                   # the edge lies in (0.4, 0.5)
    edge = cl.synthesize(prob0, 15, uncertainty=unc0, sigma_eta=0.4)
    safe = lc.safety_check(edge, true, prob0, unc0, 0.4, n_systems=8, n_simulated=2, n_traj=5, T=200)
    assert np.all(safe.peaks <= 1.0) and 0.25 < safe.peaks.max() < 0.4  # about a third of the box
    assert safe.simulated_peaks[0] <= 8.0 and safe.simulated_peaks[1] <= 4.0


def test_05_small_ball_and_corollary(learning):
    true, prob0, _, K = learning
    c1 = sc.small_ball_c1(n_samples=20000)
    for bound, mc, exact in c1.panels.values():
        assert exact.min() >= bound and mc.min() >= bound and exact.min() >= 0.45
        assert np.max(np.abs(mc - exact)) < 0.02
    c2 = sc.small_ball_c2(n_draws=20, n_samples=20000)
    assert c2.probabilities.min() >= c2.bound_48 > c2.bound_192 and c2.probabilities.min() >= 0.4
    c = response_constants(K, true)
    cor = sc.corollary_5_2(prob0.replace(system=true), c, 0.1, Ts=(1e5, 1e6))
    assert 1e5 < cor.T_needed < 1e6
    assert cor.rows[1e5][2] == np.inf and cor.rows[1e6][2] < 0.25


@pytest.mark.slow
@pytest.mark.skipif(FAST, reason="paper scale: runs without CSLQR_FAST=1")
def test_05_rate_at_paper_scale(learning):
    true, _, _, K = learning
    Ts = np.unique(np.logspace(2, 4, 9).astype(int))
    rate = lc.rate_check(true, K, Ts, 0.1, 0.1, n_trials=400, rng=0)
    assert -0.6 <= rate.result.slope() <= -0.4 and rate.ratio.max() < 1


# ----------------------------------------------------------------------------- 07
def test_07_each_reduction_wins_somewhere():
    """Notebook 07: at x0 = (2, 0) in the box 8 only the additive reduction (B.1) is feasible
    (sigma_w~ = 0.1 + 0.02 * 8 + 0.02 * 4 = 0.34), Proposition B.2 says so at the smallest tau,
    and its controller is safe on sampled true systems (Theorem B.1); in the box 2 from the
    origin only (3.6) is feasible and B.2 says that too."""
    from cslqr_lib.notebook import additive_report as report
    off = report.setting(8.0, [2.0, 0.0])
    displaced = report.duel(off, 15)
    assert displaced.sls is None and displaced.sls_error.proof
    assert displaced.additive.sigma_w_eff == pytest.approx(0.34, abs=1e-12)
    assert displaced.switch.additive_preferred
    b1 = report.theorem_b1_check(off, displaced.additive, n_systems=6, n_simulated=2, runs=5)
    assert (b1.peaks <= 1.0).all() and b1.largest_state <= 8.0 and b1.largest_input <= 4.0
    small = report.duel(report.setting(2.0, [0.0, 0.0]), 15)
    assert small.additive is None and small.additive_error.proof
    assert small.sls is not None and not small.switch.additive_preferred


# ----------------------------------------------------------------------------- 09
def test_09_cart_pole_l1_edge_is_far_below_identification():
    """Notebook 09: the cart-pole's L1 edge (only (A, B) and L enter it) is below 3e-3 and grows
    with L; at eps = 0.01, L = 15 the smallest L1 term is above 4 (it must be below 1). The
    table's claims (certified below, proven above) are tests/test_certifiable.py's."""
    from cslqr_lib.model import plants
    from cslqr_lib.notebook import own_plant
    edges = own_plant.l1_edges("cart_pole", (8, 10))
    assert all(e < 3e-3 for _, e in edges) and edges[0][1] < edges[1][1]
    prob = plants.cart_pole().problem()
    assert cl.smallest_tau(prob, cl.Uncertainty.uniform(edges[1][1]), 10) >= 1
    assert cl.smallest_tau(prob, cl.Uncertainty.uniform(0.01), 15) > 4
    # no box, noise level or x0 moves the edge: a looser problem has the same one
    loose = plants.cart_pole().problem(x0=np.zeros(4), sigma_w=1e-6)
    from cslqr_lib.sls.certifiable import l1_edge
    assert l1_edge(loose, 10)[0] == pytest.approx(edges[1][1], rel=1e-6)


# ----------------------------------------------------------------------------- 10 against robust MPC
def test_10_reference_numbers_as_the_prose_states():
    from cslqr_lib.mpc import reference as ref
    from cslqr_lib.sls.diagnose import smallest_tau
    r = ref.REPORTED
    assert min(r["SLS-MPC"]) >= 0.93 and max(r["SLS-MPC"]) == 1.0 and min(r["Tube-A"]) == 0.46
    assert min(r["Offline-Tightening"]) == 0.07
    assert all(v == 0 for e, v in zip(ref.EPS_A, r["Lumped-Disturbance"]) if e >= 0.2)
    taus = [smallest_tau(ref.reference_problem(), cl.Uncertainty(e, ref.EPS_B, e, ref.EPS_B), 15)
            for e in (0.05, 0.1, 0.15)]
    assert np.round(taus, 2).tolist() == [0.59, 0.97, 1.33]        # >= 1 from 0.15 on: proven


def test_10_folded_disturbance_bound_of_the_tube_note():
    from cslqr_lib.model.plants import plant
    p, eps = plant("double_integrator"), 0.01
    folded = p.sigma_w + eps * np.abs(p.X.b).max() + eps * np.abs(p.U.b).max()
    assert folded == pytest.approx(0.22) and folded > 2 * p.sigma_w


def test_10_the_folded_tube_exhausts_the_reference_example_from_eps_a_0_1():
    from cslqr_lib.mpc import reference as ref
    from cslqr_lib.mpc.tube_mpc import TubeMPC
    unc = cl.Uncertainty(0.1, ref.EPS_B, 0.1, ref.EPS_B)
    with pytest.raises(cl.InfeasibleError, match="tightening"):
        TubeMPC(ref.reference_problem(), ref.HORIZON, unc)
