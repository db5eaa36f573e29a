"""Scaled coordinates (cl.Scaling, issue 17 "what helps, soundly"): the budget map is sound and
attained, the scaled problem is the user's problem (same constraint sets, same costs), and a
controller certified in scaled coordinates is safe in the user's: its exact worst case on true
systems sampled on the boundary of the user's budget, in the user's units and noise, stays
inside every constraint."""
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis.batch import worst_case_peaks
from cslqr_lib.analysis.boundary import sample_errors
from cslqr_lib.analysis.model_errors import shifted
from cslqr_lib.model import plants

L = 8
SCALING = cl.Scaling(s=[8.0, 4.0], t=[4.0])        # not the boxes' radii: kappa(S) = 2
EPS = 0.002                                        # the user's uniform budget


@pytest.fixture(scope="module")
def di():
    return plants.double_integrator_plant().problem()


def test_budget_map_is_sound_and_attained():
    rng = np.random.default_rng(0)
    s, t = np.array([3.0, 0.5, 1.0]), np.array([2.0, 0.1])
    sc = cl.Scaling(s, t)
    z = sc.uncertainty(cl.Uncertainty.uniform(1.0))
    assert (z.eps_A_2, z.eps_A_inf) == pytest.approx((6.0, 6.0))
    assert (z.eps_B_2, z.eps_B_inf) == pytest.approx((4.0, 4.0))
    Si, S, T = np.diag(1 / s), np.diag(s), np.diag(t)
    for _ in range(200):                            # sound: never above the map
        DA, DB = rng.standard_normal((3, 3)), rng.standard_normal((3, 2))
        for p, bound_A, bound_B in ((2, z.eps_A_2, z.eps_B_2), (np.inf, z.eps_A_inf, z.eps_B_inf)):
            DA1, DB1 = DA / np.linalg.norm(DA, p), DB / np.linalg.norm(DB, p)
            assert np.linalg.norm(Si @ DA1 @ S, p) <= bound_A * (1 + 1e-12)
            assert np.linalg.norm(Si @ DB1 @ T, p) <= bound_B * (1 + 1e-12)
    EA, EB = np.zeros((3, 3)), np.zeros((3, 2))
    EA[1, 0], EB[1, 0] = 1.0, 1.0                    # attained: one entry at the largest ratio
    assert np.linalg.norm(Si @ EA @ S, 2) == pytest.approx(z.eps_A_2)
    assert np.linalg.norm(Si @ EB @ T, np.inf) == pytest.approx(z.eps_B_inf)
    assert sc.uncertainty(cl.Uncertainty.uniform(0.3), stated_in="scaled") == \
        cl.Uncertainty.uniform(0.3)


def test_scaled_problem_is_the_same_problem(di):
    z = SCALING.problem(di)
    S, T = np.diag(SCALING.s), np.diag(SCALING.t)
    A, B = di.system.A, di.system.B
    assert np.allclose(S @ z.system.A, A @ S) and np.allclose(S @ z.system.B, B @ T)
    rng = np.random.default_rng(1)
    for _ in range(50):                             # same sets and the same stage cost
        zz, vv = rng.uniform(-1.5, 1.5, 2), rng.uniform(-1.5, 1.5, 1)
        assert z.X.contains(zz) == di.X.contains(S @ zz)
        assert z.U.contains(vv) == di.U.contains(T @ vv)
        assert zz @ z.Q @ zz + vv @ z.R @ vv == pytest.approx(
            (S @ zz) @ di.Q @ (S @ zz) + (T @ vv) @ di.R @ (T @ vv))
    assert np.allclose(S @ z.x0, di.x0)
    assert z.sigma_w == pytest.approx(di.sigma_w / 4.0)   # the cube around the box sigma_w / s


def test_identity_scaling_changes_nothing(di):
    unc = cl.Uncertainty.uniform(EPS)
    sc = cl.Scaling(np.ones(2), np.ones(1))
    a = cl.synthesize(di, L, uncertainty=unc)
    b = cl.synthesize(sc.problem(di), L, uncertainty=sc.uncertainty(unc))
    assert b.bound == pytest.approx(a.bound, rel=1e-5)


def test_certificate_in_scaled_coordinates_is_one_in_the_users(di):
    unc = cl.Uncertainty.uniform(EPS)
    res = cl.synthesize(SCALING.problem(di), L, uncertainty=SCALING.uncertainty(unc))
    phi_x, phi_u = SCALING.to_user(res.phi_x, res.phi_u)
    A, B = di.system.A, di.system.B                 # achievability (3.4) in the user's model
    assert np.allclose(phi_x[0], np.eye(2))
    assert np.allclose(phi_x[1:], A @ phi_x[:-1] + B @ phi_u[:-1], atol=1e-10)
    controller = cl.SLSController(phi_x, phi_u)
    worst = 0.0
    for _, dA, dB in sample_errors(di.system, unc, 40, rng=2):
        true = shifted(di.system, dA, dB)
        ratios = worst_case_peaks(controller, true, di.X, di.U, di.x0, di.sigma_w, 0.0)
        worst = max(worst, *ratios)
    assert worst <= 1.0                             # every constraint, exact worst case
    assert worst > 0.2                              # and the check is not vacuous


def test_certifiable_eps_in_units_of_a_budget(di, monkeypatch):
    # budget = uniform(2): every probe designs for budget.times(eps), and the L1 edge halves
    import cslqr_lib.sls.certifiable as certifiable
    seen, real = [], certifiable.feasible_design            # the probes
    monkeypatch.setattr(certifiable, "feasible_design",
                        lambda prob, L, uncertainty, **kw: seen.append(uncertainty) or real(
                            prob, L, uncertainty=uncertainty, **kw))
    r = cl.largest_certifiable_eps(di, 6, max_probes=2, budget=cl.Uncertainty.uniform(2.0))
    assert r.budget == cl.Uncertainty.uniform(2.0) and len(seen) == len(r.probes) == 2
    assert [u.eps_A_inf for u in seen] == pytest.approx([2 * p[0] for p in r.probes])
    assert 2 * r.eps_l1 == pytest.approx(certifiable.l1_edge(di, 6)[0], rel=2e-3)


@pytest.mark.parametrize("args, match", [
    (dict(s=[1.0, 0.0], t=[1.0]), r"s\[1\] = 0.0 must be finite and > 0"),
    (dict(s=[1.0, np.inf], t=[1.0]), r"s contains 1 NaN or inf entries \(the first at index 1\)"),
    (dict(s=[1.0, 1.0], t=[-2.0]), r"t\[0\] = -2.0"),
])
def test_bad_scales_name_the_coordinate(args, match):
    with pytest.raises(ValueError, match=match):
        cl.Scaling(**args)


def test_wrong_sizes_and_unbounded_sets_are_refused(di):
    with pytest.raises(ValueError, match="3 state and 1 input scales, the problem has n = 2"):
        cl.Scaling(np.ones(3), np.ones(1)).problem(di)
    half = cl.Polytope(np.array([[1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]), np.ones(3))
    with pytest.raises(ValueError, match="X is unbounded in coordinate 0"):
        cl.Scaling.from_boxes(di.replace(X=half, x0=np.zeros(2)))
    with pytest.raises(ValueError, match="budget.eps_A_inf must be > 0"):
        cl.largest_certifiable_eps(di, 6, budget=cl.Uncertainty(0.1, 0.1, 0.0, 0.1))
    with pytest.raises(ValueError, match="stated_in must be one of"):
        SCALING.uncertainty(cl.Uncertainty.uniform(0.1), stated_in="physical")
