"""The plant library (cslqr_lib.model.plants, issue 17): each discretisation against an
independent computation (python-control's c2d, and for the cart-pole the Jacobian of the
nonlinear equations of motion), stabilisable, the reference x0 inside the boxes."""
import control as ct
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib.model import plant, plants

NAMES = sorted(plants.PLANTS)


@pytest.mark.parametrize("name", NAMES)
def test_plant_is_a_problem(name):
    p = plants.plant(name)
    assert p.system.is_stabilizable()
    assert p.X.contains(p.x0) and p.X.contains(np.zeros(p.n)) and p.U.contains(np.zeros(p.d))
    assert np.all(p.X.b > 0) and np.all(p.U.b > 0)
    assert p.sigma_w > 0 and p.source
    assert len(p.states) == p.n and len(p.inputs) == p.d
    prob = p.problem()
    assert isinstance(prob, cl.ConstrainedLQR)
    np.testing.assert_array_equal(prob.x0, p.x0)
    assert p.problem(x0=np.zeros(p.n), sigma_w=1e-6).sigma_w == 1e-6
    assert len(repr(p)) < 100


@pytest.mark.parametrize("name", [n for n in NAMES if plants.plant(n).A_c is not None])
def test_zoh_against_python_control(name):
    p = plants.plant(name)
    n, d = p.n, p.d
    sysd = ct.c2d(ct.ss(p.A_c, p.B_c, np.eye(n), np.zeros((n, d))), p.dt, method="zoh")
    np.testing.assert_allclose(p.system.A, sysd.A, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(p.system.B, sysd.B, rtol=1e-10, atol=1e-12)


def test_zoh_of_the_double_integrator_by_hand():
    # xddot = u: A = [[1, h], [0, 1]], B = [h^2/2, h], exactly
    h = 0.3
    s = plant.zoh(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), h)
    np.testing.assert_allclose(s.A, [[1, h], [0, 1]], atol=1e-14)
    np.testing.assert_allclose(s.B, [[h * h / 2], [h]], atol=1e-14)


def _cart_pole_rhs(s, F, M=1.0, m=0.1, l=0.5, g=9.8):
    """The nonlinear cart-pole of Florian (2007), the equations of the common implementation
    (theta from the upright)."""
    x, xd, th, thd = s
    temp = (F + m * l * thd ** 2 * np.sin(th)) / (M + m)
    thacc = (g * np.sin(th) - np.cos(th) * temp) / (l * (4 / 3 - m * np.cos(th) ** 2 / (M + m)))
    xacc = temp - m * l * thacc * np.cos(th) / (M + m)
    return np.array([xd, xacc, thd, thacc])


def test_cart_pole_is_the_linearisation_of_the_nonlinear_model():
    p = plants.cart_pole()
    h = 1e-6
    J = np.column_stack([(_cart_pole_rhs(h * e, 0.0) - _cart_pole_rhs(-h * e, 0.0)) / (2 * h)
                         for e in np.eye(4)])
    Jb = (_cart_pole_rhs(np.zeros(4), h) - _cart_pole_rhs(np.zeros(4), -h)) / (2 * h)
    np.testing.assert_allclose(p.A_c, J, atol=1e-7)
    np.testing.assert_allclose(p.B_c[:, 0], Jb, atol=1e-7)
    assert np.max(np.linalg.eigvals(p.A_c).real) > 3       # the upright is unstable


def test_quadrotor_hover_structure():
    p = plants.quadrotor()
    assert (p.n, p.d) == (12, 4)
    # a step of thrust dT accelerates z at dT / m; a roll torque tips vy negative (vy' = -g phi)
    B = p.B_c
    assert B[8, 0] == pytest.approx(1 / 0.468)
    assert p.A_c[7, 3] == pytest.approx(-9.81) and p.A_c[6, 4] == pytest.approx(9.81)
    assert np.allclose(np.linalg.eigvals(p.A_c), 0)        # a chain of integrators at hover


def test_cessna_has_the_books_altitude_rate_rows():
    p = plants.cessna_citation()
    # 30 m/s of altitude rate: theta - alpha = 30 / 128.2 is on the boundary
    x = np.array([0.0, 30 / 128.2 - 1e-9, 0.0, 0.0])
    assert p.X.contains(x) and not p.X.contains(x * 1.01)


def test_thermal_network_is_a_stable_rc_network():
    p = plants.thermal_network()
    assert p.n >= 6
    A_c = p.A_c
    assert np.allclose(A_c, A_c.T) and np.max(np.linalg.eigvalsh(A_c)) < 0
    # heat flows from warm to cold: off-diagonals >= 0, rows sum to minus the loss to outside
    assert np.all(A_c - np.diag(np.diag(A_c)) >= 0)
    with pytest.raises(ValueError, match="rooms"):
        plants.thermal_network(rooms=1)


def test_unknown_plant_names_the_library():
    with pytest.raises(ValueError, match="cart_pole"):
        plants.plant("segway")
