"""The nominal limit of (3.6) as eps -> 0, and J* as a certified bracket (issue 17).

The plant of the issue: A, B Gaussian from ``numpy.random.default_rng(544)`` (2 states, 1 input,
eigenvalues 0.92 and 0.65, weakly controllable), boxes 10 / 5, sigma_w = 0.1, x0 = 0. There the
exact FIR problem (V = 0) is infeasible at L = 15 and costs 10.9 at L = 30 and 2.93 at L = 60,
while (3.6) at eps -> 0 costs 3.80 / 3.04 / 2.80 and the optimum is 2.784 (the LQR cost: no
constraint binds for the infinite-horizon optimum).
"""
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis.closed_loop import lqr_cost, true_cost
from cslqr_lib.learning.evaluation import optimal_cost, worst_case_from_state
from cslqr_lib.model import section6
from cslqr_lib.model.plants import box_problem, random_plant
from cslqr_lib.sls.constraints import worst_case_values
from cslqr_lib.sls.optimum import constrained_optimum, lqr_tail

SEED = 544


def issue_plant():
    rng = np.random.default_rng(SEED)
    A, B = rng.normal(size=(2, 2)), rng.normal(size=(2, 1))
    return box_problem(cl.LinearSystem(A, B))


@pytest.fixture(scope="module")
def prob():
    return issue_plant()


@pytest.fixture(scope="module")
def star(prob):
    return constrained_optimum(prob, L=15)


def certified_on_model(res, prob):
    """True cost and exact worst-case ratios of a design on its own (exact) model."""
    sx, su = worst_case_from_state(res, prob.system, prob.X, prob.U, prob.x0, prob.sigma_w, 0.0)
    return true_cost(res, prob.system, prob.Q, prob.R), max(sx, su)


def test_exact_fir_is_infeasible_where_the_limit_is_not(prob):
    with pytest.raises(cl.InfeasibleError):
        cl.synthesize(prob, 15)                         # uncertainty=None: the exact FIR, V = 0
    fir30 = cl.synthesize(prob, 30)
    assert np.abs(fir30.V).max() <= 1e-9 and fir30.cost == pytest.approx(10.9195, rel=1e-3)
    lim30 = cl.synthesize(prob, 30, uncertainty=cl.Uncertainty.uniform(0))
    assert lim30.bound < 0.3 * fir30.cost and np.abs(lim30.V).max() > 1e-3


def test_eps_zero_is_the_limit_of_eps_to_zero(prob):
    """(3.6) at eps = 0 is the limit of (3.6) as eps -> 0: the values converge to it (within
    1e-6 relative at eps = 1e-9, 1e-4 at 1e-6), from above, and its design is certified."""
    vals = {eps: cl.synthesize(prob, 15, uncertainty=cl.Uncertainty.uniform(eps))
            for eps in (0.0, 1e-9, 1e-6)}
    v0 = vals[0.0].bound
    assert v0 == pytest.approx(3.8004, rel=1e-3)
    assert abs(vals[1e-9].bound - v0) <= 1e-6 * v0
    assert abs(vals[1e-6].bound - v0) <= 1e-4 * v0
    assert vals[1e-6].bound >= v0 * (1 - 1e-6)        # a larger budget costs no less
    J, ratio = certified_on_model(vals[0.0], prob)
    assert J <= vals[0.0].bound * (1 + 1e-9)             # (3.1) with Delta_hat = z^-L V
    assert ratio <= 1 + 1e-9                             # the exact worst case on the model


def test_bracket_holds_and_closes(prob, star):
    assert star.lower <= star.upper <= star.lower * (1 + 1e-3)
    assert star.lower >= lqr_cost(prob.system, prob.Q, prob.R) * (1 - 1e-7)
    assert star.lower == pytest.approx(2.78405, rel=1e-4)
    # the old J* (exact FIR at L_star = 60) overstates it by 5 %
    old = optimal_cost(prob, prob.system, prob.x0, 60, exact_fir=True)
    assert old == pytest.approx(2.9319, rel=1e-3) and old > 1.05 * star.lower
    assert optimal_cost(prob, prob.system, prob.x0, 60) == pytest.approx(star.lower, rel=1e-4)


def explicit_tail(opt, prob, steps=3000):
    """The upper bound's response written out: its L taps, then the LQR tail for ``steps``."""
    K, _ = lqr_tail(prob.system.A, prob.system.B, prob.Q, prob.R)
    A_K = prob.system.A + prob.system.B @ K
    xs, x = [], opt.V
    for _ in range(steps):
        xs.append(x)
        x = A_K @ x
    xs = np.array(xs)
    return (np.concatenate([opt.phi_x, xs]),
            np.concatenate([opt.phi_u, np.einsum("dn,tnm->tdm", K, xs)]))


def test_upper_bound_is_a_safe_response_when_constraints_bind():
    """Double integrator, x0 = (-6, 2), |u| <= 1: the constraints bind (J* above the LQR cost),
    the bracket is open at L = 15 and closes at L = 30; the upper end's response, written out
    with its tail, meets every constraint at every time and costs what it says."""
    prob = section6.problem(section6.true_system(), x0=(-6.0, 2.0), r_u=1.0)
    opt = constrained_optimum(prob, L=15, rtol=1e-4)
    (L0, lo0, hi0), (L1, lo1, hi1) = opt.history[:2]
    assert (L0, L1) == (15, 30) and hi0 > lo0 * 1.01 and lo1 >= lo0 * (1 - 1e-8)
    assert opt.gap <= 1e-4 and opt.lower > 1.002 * lqr_cost(prob.system, prob.Q, prob.R)
    phi_x, phi_u = explicit_tail(opt, prob)
    assert np.sqrt(np.sum(phi_x ** 2) + np.sum(phi_u ** 2)) == pytest.approx(opt.upper, rel=1e-9)
    for P, taps, k0 in ((prob.X, phi_x, 1), (prob.U, phi_u, 0)):
        assert np.max(worst_case_values(P.F, taps, prob.x0, prob.sigma_w, 0.0, k0) / P.b) <= 1
    # the FIR designs of this problem (certified by the engine) cost at least J*, and approach it
    for res in (cl.synthesize(prob, 30), cl.synthesize(prob, 30, uncertainty=cl.Uncertainty.uniform(0))):
        J = true_cost(res, prob.system, prob.Q, prob.R)
        assert opt.lower <= J <= opt.lower * 1.005


@pytest.mark.parametrize("name", ["issue", "di", "plant3", "random_plant"])
def test_no_controller_beats_j_star(name, plant3):
    """On the plants of the notebooks and tests, no design certified to meet the constraints on
    the true system (Proposition 2.1 on it, or Theorem 3.1 from a perturbed estimate) has a true
    cost below J*: the eps -> 0 limit, the exact FIR design, and a robust design."""
    true_prob = {"issue": issue_plant(), "di": section6.problem(section6.true_system()),
                 "plant3": box_problem(plant3, 6.0, 3.0, 0.02),
                 "random_plant": box_problem(random_plant(2, 1, 0))}[name]
    J_star = optimal_cost(true_prob, true_prob.system, true_prob.x0, 30)
    unc = cl.Uncertainty.uniform(0.005)
    est = cl.perturb(true_prob.system, unc, rng=np.random.default_rng(0))
    designs = [lambda: cl.synthesize(true_prob, 20, uncertainty=cl.Uncertainty.uniform(0)),
               lambda: cl.synthesize(true_prob, 20),
               lambda: cl.synthesize(true_prob.replace(system=est), 20, uncertainty=unc)]
    costs = []
    for make in designs:
        try:
            costs.append(true_cost(make(), true_prob.system, true_prob.Q, true_prob.R))
        except cl.InfeasibleError:
            continue
    assert len(costs) >= 2 and min(costs) >= J_star * (1 - 1e-9)
