"""Per-coordinate boxes and interval boxes (``cl.Polytope.box`` with one radius per coordinate,
``cl.Polytope.interval``): the sets are the ones asked for, and a design with a different radius
per coordinate keeps each coordinate in its own radius, checked by the exact worst case on the
estimate and on true systems sampled from its uncertainty set."""
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis.batch import worst_case_peaks
from cslqr_lib.analysis.boundary import sample_errors
from cslqr_lib.analysis.model_errors import shifted


def test_one_radius_per_coordinate_is_the_interval_box():
    P = cl.Polytope.box(3, [1.0, 2.0, 0.3])
    assert np.array_equal(P.F, np.vstack([np.eye(3), -np.eye(3)]))
    assert np.array_equal(P.b, [1.0, 2.0, 0.3, 1.0, 2.0, 0.3])
    assert np.array_equal(cl.Polytope.box(2, [8.0, 8.0]).b, cl.Polytope.box(2, 8.0).b)
    assert P.contains([0.99, -1.99, 0.29]) and not P.contains([0.0, 0.0, 0.31])


def test_interval_box_need_not_be_symmetric():
    P = cl.Polytope.interval([-1.0, -0.5], [2.0, 0.5])
    assert P.contains([1.9, -0.4]) and not P.contains([-1.1, 0.0]) and not P.contains([2.1, 0.0])
    assert P.linf_radius() == pytest.approx(2.0, abs=1e-9)


@pytest.mark.parametrize("radius,fragment", [([1.0, 0.0], "radius[1]"), ([1.0, -2.0], "radius[1]"),
                                             ([1.0, 2.0, 3.0], "2 entries")])
def test_bad_radius_names_the_coordinate(radius, fragment):
    with pytest.raises(ValueError, match=fragment.replace("[", r"\[").replace("]", r"\]")):
        cl.Polytope.box(2, radius)


def test_empty_interval_names_the_coordinate():
    with pytest.raises(ValueError, match=r"lower\[1\]"):
        cl.Polytope.interval([-1.0, 1.0], [1.0, 1.0])


def _problem(est, X):
    return cl.ConstrainedLQR(system=est, Q=np.eye(2), R=np.eye(1), X=X, U=cl.Polytope.box(1, 4.0),
                             x0=np.array([-1.0, 0.2]), sigma_w=0.1)


def test_design_keeps_each_coordinate_in_its_own_radius():
    unc = cl.Uncertainty.uniform(0.01)
    est = cl.perturb(cl.double_integrator(), unc, rng=np.random.default_rng(3))
    X = cl.Polytope.box(2, [8.0, 3.5])              # the velocity has far less room
    prob = _problem(est, X)
    res = cl.synthesize(prob, 15, uncertainty=unc)
    rx, ru = worst_case_peaks(res, est, X, prob.U, prob.x0, prob.sigma_w, 0.0)
    assert rx <= 1.0 and ru <= 1.0
    # the largest state ratio is the velocity's, against its own radius 3.5, not the position's
    far = 1e6
    r_pos = worst_case_peaks(res, est, cl.Polytope.box(2, [8.0, far]), prob.U, prob.x0, 0.1, 0.0)[0]
    r_vel = worst_case_peaks(res, est, cl.Polytope.box(2, [far, 3.5]), prob.U, prob.x0, 0.1, 0.0)[0]
    assert r_vel == pytest.approx(rx, rel=1e-9) and r_pos < r_vel
    for family, dA, dB in sample_errors(est, unc, 12, 4):
        r = worst_case_peaks(res, shifted(est, dA, dB), X, prob.U, prob.x0, prob.sigma_w, 0.0)
        assert max(r) <= 1.0, (family, r)


def test_too_small_a_radius_is_proven_infeasible():
    """(3.6) tightens every row by the same tau/(1-tau) max(sigma_w, ||x0||_inf) (Lemma 3.2), so
    a coordinate with little room binds first: velocity 3.0 has no certificate at eps = 0.01."""
    unc = cl.Uncertainty.uniform(0.01)
    est = cl.perturb(cl.double_integrator(), unc, rng=np.random.default_rng(3))
    with pytest.raises(cl.InfeasibleError, match="G\\^tau") as info:
        cl.synthesize(_problem(est, cl.Polytope.box(2, [8.0, 3.0])), 15, uncertainty=unc)
    assert info.value.proof
