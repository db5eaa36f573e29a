"""Bad input raises a typed error that names the problem (issue: 'Failures speak')."""
import numpy as np
import pytest

import cslqr_lib as cl


def _prob(**kw):
    base = dict(system=cl.double_integrator(), Q=np.eye(2), R=np.eye(1), X=cl.Polytope.box(2, 8.0),
                U=cl.Polytope.box(1, 4.0), x0=np.zeros(2), sigma_w=0.1)
    base.update(kw)
    return cl.ConstrainedLQR(**base)


@pytest.mark.parametrize("A,B,match", [
    (np.ones((2, 3)), np.ones((2, 1)), "square"),
    (np.array([[1.0, np.nan], [0, 1]]), np.ones((2, 1)), "NaN"),
    (np.eye(2), np.ones((3, 1)), "shape"),
    ("A", np.ones((2, 1)), "numeric"),
])
def test_bad_systems(A, B, match):
    with pytest.raises((ValueError, TypeError), match=match):
        cl.LinearSystem(A, B)


@pytest.mark.parametrize("kw,match", [
    (dict(Q=np.array([[1.0, 2.0], [0.0, 1.0]])), "symmetric"),
    (dict(Q=-np.eye(2)), "semidefinite"),
    (dict(R=np.zeros((1, 1))), "positive definite"),
    (dict(x0=np.zeros(3)), "3"),
    (dict(x0=np.array([9.0, 0.0])), "outside"),
    (dict(sigma_w=-0.1), "sigma_w"),
    (dict(X=cl.Polytope.box(3, 1.0)), "R\\^3"),
    (dict(system=cl.LinearSystem(np.diag([1.2, 0.5]), np.array([[0.0], [1.0]]))), "stabilizable"),
])
def test_bad_problems(kw, match):
    with pytest.raises((ValueError, TypeError), match=match):
        _prob(**kw)


def test_bad_polytopes_and_uncertainty():
    with pytest.raises(ValueError, match="one entry per row"):
        cl.Polytope(np.eye(2), np.ones(3))
    with pytest.raises(ValueError, match="radius"):
        cl.Polytope.box(2, -1.0)
    with pytest.raises(ValueError, match="eps_A_inf"):
        cl.Uncertainty(0.1, 0.1, -0.1, 0.1)


@pytest.mark.parametrize("kw,err,match", [
    (dict(L=0), ValueError, "positive integer"),
    (dict(L=2.5), TypeError, "positive integer"),
    (dict(L=5, uncertainty=cl.Uncertainty.uniform(0.01), gamma=1.0), ValueError, "gamma"),
    (dict(L=5, uncertainty=cl.Uncertainty.uniform(0.01), gamma=0.5, tau=-0.1), ValueError, "tau"),
    (dict(L=5, gamma=0.5), ValueError, "uncertainty"),
    (dict(L=5, sigma_eta=-1.0), ValueError, "sigma_eta"),
])
def test_bad_synthesis_arguments(kw, err, match):
    with pytest.raises(err, match=match):
        cl.synthesize(_prob(), **kw)


def test_constraints_too_tight_and_eps_too_large():
    tight = _prob(X=cl.Polytope.box(2, 0.05))
    with pytest.raises(cl.InfeasibleError) as info:
        cl.synthesize(tight, L=10)
    assert "polytope" in info.value.family
    with pytest.raises(cl.InfeasibleError, match="smallest achievable"):
        cl.synthesize(_prob(), L=10, uncertainty=cl.Uncertainty.uniform(0.2))
    with pytest.raises(cl.InfeasibleError, match="tau = 0.1 is below"):
        cl.synthesize(_prob(), L=10, uncertainty=cl.Uncertainty.uniform(0.02), gamma=0.5, tau=0.1)


def test_bad_simulation_and_least_squares():
    K = np.zeros((1, 2))
    with pytest.raises(ValueError, match="shape"):
        cl.simulate(cl.double_integrator(), K, np.zeros(2), np.zeros((10, 3)))
    with pytest.raises(ValueError, match="eta"):
        cl.simulate(cl.double_integrator(), K, np.zeros(2), np.zeros((10, 2)), eta=np.zeros((9, 1)))
    with pytest.raises(ValueError, match="at least"):
        cl.least_squares(np.zeros((3, 2)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match="rank deficient"):
        cl.least_squares(np.zeros((11, 2)), np.zeros((10, 1)))
