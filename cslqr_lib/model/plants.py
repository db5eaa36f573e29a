"""Plants beyond the paper's double integrator, for tests, benchmarks and readers who want to
try the library on something larger: random well-conditioned plants of any size and boxes
around them, and a library of plants the way the field writes them (:data:`PLANTS`: the
double integrator, a cart-pole, the graph Laplacian of Dean et al., a quadrotor, the Cessna
Citation of Maciejowski's book and a thermal network of rooms), each with physical boxes,
noise, weights and its source.
"""
import numpy as np

from ..validation import as_positive_int, as_rng
from .plant import Plant, zoh
from .polytope import Polytope
from .problem import ConstrainedLQR
from .systems import LinearSystem


def random_plant(n, d, rng=None, radius=(0.85, 1.02), angle=(0.05, 0.6), gain=(0.5, 1.0)):
    """A random, well-conditioned, stabilizable plant ``x+ = A x + B u``.

    ``A = Q M Q^T`` with ``Q`` a random rotation and ``M`` block diagonal: 2x2 rotation blocks
    ``r [[cos a, -sin a], [sin a, cos a]]`` (lightly damped oscillatory modes) and, for odd
    ``n``, one real eigenvalue ``r``; the moduli ``r`` are uniform in ``radius`` (slightly
    unstable modes included by default), the angles ``a`` uniform in ``angle``. ``B`` has
    orthonormal columns scaled by singular values uniform in ``gain``.

    Parameters
    ----------
    n : int
        States.
    d : int
        Inputs, ``1 <= d <= n``.
    rng : numpy.random.Generator, int or None
        Randomness.
    radius : tuple of 2 floats
        Range of the eigenvalue moduli.
    angle : tuple of 2 floats
        Range of the eigenvalue angles (radians) of the oscillatory modes.
    gain : tuple of 2 floats
        Range of the singular values of ``B``.

    Returns
    -------
    LinearSystem
    """
    n, d = as_positive_int(n, "n"), as_positive_int(d, "d")
    if d > n:
        raise ValueError(f"d = {d} inputs for n = {n} states: use d <= n")
    rng = as_rng(rng)
    M = np.zeros((n, n))
    for i in range(0, n - 1, 2):
        r, a = rng.uniform(*radius), rng.uniform(*angle)
        M[i:i + 2, i:i + 2] = r * np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    if n % 2:
        M[-1, -1] = rng.uniform(*radius)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    U, _, Vt = np.linalg.svd(rng.normal(size=(n, d)), full_matrices=False)
    return LinearSystem(Q @ M @ Q.T, U @ np.diag(rng.uniform(*gain, size=d)) @ Vt)


def box_problem(system, r_x=10.0, r_u=5.0, sigma_w=0.1, x0=None):
    """The constrained LQR (2.1) with box constraints ``|x|_inf <= r_x``, ``|u|_inf <= r_u``,
    ``Q = I``, ``R = I``.

    Parameters
    ----------
    system : LinearSystem
        Design model.
    r_x, r_u : float
        Box radii.
    sigma_w : float
        Disturbance bound.
    x0 : array_like, shape (n,), or None
        Initial condition (default the origin).

    Returns
    -------
    ConstrainedLQR
    """
    n, d = system.n, system.d
    return ConstrainedLQR(system=system, Q=np.eye(n), R=np.eye(d), X=Polytope.box(n, r_x),
                          U=Polytope.box(d, r_u), x0=np.zeros(n) if x0 is None else x0,
                          sigma_w=sigma_w)


# --------------------------------------------------------------------------------------------
# The plant library: plants the way the field writes them (issue 17)
# --------------------------------------------------------------------------------------------

G = 9.81    # m/s^2 (the cart-pole uses 9.8, the value of its source)


def _continuous(name, A_c, B_c, dt, radii_x, radii_u, sigma_w, Q, R, x0, states, inputs,
                source, X=None):
    A_c, B_c = np.asarray(A_c, dtype=float), np.asarray(B_c, dtype=float)
    return Plant(name=name, system=zoh(A_c, B_c, dt), dt=float(dt), A_c=A_c, B_c=B_c,
                 X=Polytope.box(A_c.shape[0], radii_x) if X is None else X,
                 U=Polytope.box(B_c.shape[1], radii_u), sigma_w=float(sigma_w),
                 Q=np.asarray(Q, dtype=float), R=np.asarray(R, dtype=float),
                 x0=np.asarray(x0, dtype=float), states=tuple(states), inputs=tuple(inputs),
                 source=source)


def double_integrator_plant():
    """The double integrator of Section 6 (:mod:`cslqr_lib.model.section6`) as a library plant.

    ``x+ = [[1, 0.1], [0, 1]] x + [0; 1] u + w``, ``|x|_inf <= 8``, ``|u| <= 4``,
    ``sigma_w = 0.1``, ``Q = I``, ``R = I`` (errata.md, erratum 7); reference
    ``x0 = (2, 0)`` (notebook 08's start). The paper writes it in discrete time: ``B = [0; 1]``
    is not the zero-order hold of ``xddot = u`` (that would be ``[dt^2/2; dt]``), so there is
    no continuous origin.

    Source: Dean, Tu, Matni, Recht, "Safely Learning to Control the Constrained LQR" (ACC 2019),
    Section 6.

    Returns
    -------
    Plant
    """
    from . import section6
    return Plant(name="double_integrator", system=section6.true_system(), dt=0.1, A_c=None,
                 B_c=None, X=Polytope.box(2, section6.R_X), U=Polytope.box(1, section6.R_U),
                 sigma_w=section6.SIGMA_W, Q=np.eye(2), R=np.eye(1), x0=np.array([2.0, 0.0]),
                 states=("position", "velocity"), inputs=("force",),
                 source="Dean, Tu, Matni, Recht (ACC 2019), Section 6")


def cart_pole(dt=0.05):
    """The cart-pole linearised at the upright, zero-order hold at ``dt``.

    Cart mass ``M = 1 kg``, pole mass ``m = 0.1 kg``, pole half-length ``l = 0.5 m`` (a uniform
    rod, inertia ``m l^2 / 3`` about its centre), ``g = 9.8``, no friction: the classic
    benchmark of Barto, Sutton and Anderson (IEEE SMC 1983) with the corrected equations of
    Florian (2007) and the parameters of the common reinforcement-learning implementation.
    With ``p = 4/3 m l^2`` and ``D = (M + m) p - m^2 l^2``, the linearisation at
    ``theta = 0`` (upright) is ``xddot = (p F - m^2 l^2 g theta) / D``,
    ``thetaddot = ((M + m) m g l theta - m l F) / D``.

    States ``(x [m], xdot [m/s], theta [rad], thetadot [rad/s])``, input force ``F [N]``;
    boxes ``|x| <= 1``, ``|xdot| <= 2``, ``|theta| <= 0.3``, ``|thetadot| <= 2``,
    ``|F| <= 10``; ``sigma_w = 0.001``, ``Q = diag(1, 0.1, 10, 0.1)``, ``R = 0.1``, reference
    ``x0 = (0.3, 0, 0.05, 0)`` (issue 17's numbers).

    Parameters
    ----------
    dt : float
        Sample time in seconds, ``> 0``.

    Returns
    -------
    Plant
    """
    M, m, l, g = 1.0, 0.1, 0.5, 9.8
    p = 4.0 / 3.0 * m * l ** 2
    D = (M + m) * p - m ** 2 * l ** 2
    A_c = np.array([[0, 1, 0, 0], [0, 0, -m ** 2 * l ** 2 * g / D, 0], [0, 0, 0, 1],
                    [0, 0, (M + m) * m * g * l / D, 0]], dtype=float)
    B_c = np.array([[0.0], [p / D], [0.0], [-m * l / D]])
    return _continuous(
        "cart_pole", A_c, B_c, dt, [1.0, 2.0, 0.3, 2.0], 10.0, 0.001, np.diag([1, 0.1, 10, 0.1]),
        [[0.1]], [0.3, 0.0, 0.05, 0.0], ("x [m]", "xdot [m/s]", "theta [rad]", "thetadot [rad/s]"),
        ("F [N]",), "Barto, Sutton, Anderson (IEEE SMC 1983); Florian (2007); boxes, noise, Q, R "
        "and x0 from issue 17")


def graph_laplacian():
    """The marginally unstable 3-state graph-Laplacian system of Dean et al.'s learning-based
    LQR work: ``A = [[1.01, 0.01, 0], [0.01, 1.01, 0.01], [0, 0.01, 1.01]]``, ``B = I``
    (discrete time, three nodes on a line each with its own actuator).

    Source: Dean, Mania, Matni, Recht, Tu, "On the Sample Complexity of the Linear Quadratic
    Regulator" (Found. Comput. Math. 2019), Section 6, and "Regret Bounds for Robust Adaptive
    Control of the Linear Quadratic Regulator" (NeurIPS 2018). Those papers have no
    constraints and Gaussian noise; the boxes ``|x|_inf <= 1``, ``|u|_inf <= 0.5``, the bound
    ``sigma_w = 0.05``, ``Q = R = I`` and ``x0 = (0.5, -0.5, 0.5)`` are ours.

    Returns
    -------
    Plant
    """
    A = np.array([[1.01, 0.01, 0.0], [0.01, 1.01, 0.01], [0.0, 0.01, 1.01]])
    return Plant(name="graph_laplacian", system=LinearSystem(A, np.eye(3)), dt=None, A_c=None,
                 B_c=None, X=Polytope.box(3, 1.0), U=Polytope.box(3, 0.5), sigma_w=0.05,
                 Q=np.eye(3), R=np.eye(3), x0=np.array([0.5, -0.5, 0.5]),
                 states=("x1", "x2", "x3"), inputs=("u1", "u2", "u3"),
                 source="Dean, Mania, Matni, Recht, Tu (FoCM 2019, NeurIPS 2018); boxes, noise, "
                        "Q, R, x0 ours")


def quadrotor(dt=0.05):
    """A quadrotor linearised at hover (12 states, 4 inputs), zero-order hold at ``dt``.

    States ``(x, y, z [m], phi, theta, psi [rad], vx, vy, vz [m/s], p, q, r [rad/s])``, inputs
    the deviation of the total thrust from ``m g`` and the three body torques
    ``(dT [N], tau_phi, tau_theta, tau_psi [N m])``. At hover with small angles:
    ``d(pos)/dt = v``, ``d(angles)/dt = (p, q, r)``, ``vx' = g theta``, ``vy' = -g phi``,
    ``vz' = dT / m``, ``(p, q, r)' = (tau_phi / I_xx, tau_theta / I_yy, tau_psi / I_zz)``.
    Parameters ``m = 0.468 kg``, ``I_xx = I_yy = 4.856e-3``, ``I_zz = 8.801e-3 kg m^2``
    (Luukkonen, "Modelling and control of quadcopter", Aalto University, 2011).

    Ours: boxes ``|pos| <= 1``, ``|phi|, |theta| <= 0.3``, ``|psi| <= 0.5``, ``|v| <= 1``,
    ``|p|, |q|, |r| <= 1``, ``|dT| <= 2``, ``|tau_phi|, |tau_theta| <= 0.1``,
    ``|tau_psi| <= 0.05``; ``sigma_w = 1e-4``; ``Q = diag(1, 1, 1, 0.1, 0.1, 0.1, 0.1, ...)``
    (positions weighted, the rest lightly), ``R = diag(1, 10, 10, 10)``;
    ``x0 = (0.1, -0.1, 0.1, 0, ...)``.

    Parameters
    ----------
    dt : float
        Sample time in seconds, ``> 0``.

    Returns
    -------
    Plant
    """
    m, Ixx, Iyy, Izz = 0.468, 4.856e-3, 4.856e-3, 8.801e-3
    A_c = np.zeros((12, 12))
    A_c[0:3, 6:9] = np.eye(3)
    A_c[3:6, 9:12] = np.eye(3)
    A_c[6, 4], A_c[7, 3] = G, -G
    B_c = np.zeros((12, 4))
    B_c[8, 0], B_c[9, 1], B_c[10, 2], B_c[11, 3] = 1 / m, 1 / Ixx, 1 / Iyy, 1 / Izz
    x0 = np.zeros(12)
    x0[:3] = [0.1, -0.1, 0.1]
    return _continuous(
        "quadrotor", A_c, B_c, dt, [1, 1, 1, 0.3, 0.3, 0.5, 1, 1, 1, 1, 1, 1],
        [2.0, 0.1, 0.1, 0.05], 1e-4, np.diag([1, 1, 1] + [0.1] * 9), np.diag([1, 10, 10, 10]),
        x0, ("x [m]", "y [m]", "z [m]", "phi [rad]", "theta [rad]", "psi [rad]", "vx [m/s]",
             "vy [m/s]", "vz [m/s]", "p [rad/s]", "q [rad/s]", "r [rad/s]"),
        ("dT [N]", "tau_phi [N m]", "tau_theta [N m]", "tau_psi [N m]"),
        "hover linearisation; parameters of Luukkonen (Aalto University, 2011); boxes, noise, "
        "Q, R, x0 ours")


def cessna_citation(dt=0.5):
    """The longitudinal dynamics of a Cessna Citation 500 at 128.2 m/s and 5000 m
    (Maciejowski, "Predictive Control with Constraints", Prentice Hall 2002, p. 64), zero-order
    hold at ``dt = 0.5 s`` (the book's sample time).

    States ``(alpha [rad] angle of attack, theta [rad] pitch, q [rad/s] pitch rate, h [m]
    altitude)``, input the elevator angle ``[rad]``:
    ``A_c = [[-1.2822, 0, 0.98, 0], [0, 0, 1, 0], [-5.4293, 0, -1.8366, 0],
    [-128.2, 128.2, 0, 0]]``, ``B_c = [-0.3, 0, -17, 0]^T``.

    Constraints of the book: ``|elevator| <= 0.262`` (15 deg), ``|theta| <= 0.349`` (20 deg)
    and the altitude rate ``|128.2 (theta - alpha)| <= 30 m/s`` (two rows of ``X``); the
    book's elevator slew-rate limit needs an input state and is left out. Ours: ``|alpha| <=
    0.3``, ``|q| <= 0.5``, ``|h| <= 50`` (deviations from the trim), ``sigma_w = 1e-3``,
    ``Q = diag(1, 1, 1, 1e-2)``, ``R = 1``, ``x0 = (0, 0, 0, 2)`` (2 m below the target
    altitude).

    Parameters
    ----------
    dt : float
        Sample time in seconds, ``> 0``.

    Returns
    -------
    Plant
    """
    A_c = [[-1.2822, 0, 0.98, 0], [0, 0, 1, 0], [-5.4293, 0, -1.8366, 0], [-128.2, 128.2, 0, 0]]
    B_c = [[-0.3], [0.0], [-17.0], [0.0]]
    box = Polytope.box(4, [0.3, 0.349, 0.5, 50.0])
    rate = np.array([[-128.2, 128.2, 0.0, 0.0]]) / 30.0
    X = Polytope(np.vstack([box.F, rate, -rate]), np.concatenate([box.b, [1.0, 1.0]]))
    return _continuous(
        "cessna_citation", A_c, B_c, dt, None, 0.262, 1e-3, np.diag([1, 1, 1, 1e-2]), [[1.0]],
        [0.0, 0.0, 0.0, 2.0], ("alpha [rad]", "theta [rad]", "q [rad/s]", "h [m]"),
        ("elevator [rad]",), "Maciejowski, Predictive Control with Constraints (2002), p. 64; "
        "alpha, q, h bounds, noise, Q, x0 ours", X=X)


def thermal_network(rooms=6, dt=600.0):
    """A row of ``rooms`` rooms, each a heat capacity with a heater, coupled to its neighbours
    and to the outside through thermal resistances: the resistance-capacitance (RC) network
    of building models for predictive control (e.g. Ma, Kelman, Daly, Borrelli, "Predictive
    control for energy efficient buildings with thermal storage", IEEE Control Systems
    Magazine 32(1), 2012), zero-order hold at ``dt``.

    ``C_i dT_i/dt = sum_j (T_j - T_i) / R_ij + (T_out - T_i) / R_i,out + P_i``, written for
    the deviations from the set point (the outside temperature and the heaters' nominal power
    absorbed in the operating point). States the room temperatures' deviations ``[K]``,
    inputs the heaters' power deviations ``[kW]``.

    Ours (typical of an office room): ``C = 2 MJ/K`` per room, ``1/R = 60 W/K`` between
    neighbours and ``20 W/K`` to the outside (the two end rooms ``30 W/K``), ``dt = 600 s``;
    boxes ``|T_i| <= 2 K``, ``|P_i| <= 1 kW``; ``sigma_w = 0.02 K`` a step (sun, people);
    ``Q = I``, ``R = 0.1 I``; ``x0`` alternating ``+-1 K``, with the middle rooms ``+-0.5 K``.

    Parameters
    ----------
    rooms : int
        Number of rooms, ``>= 6`` for the library's plant (any ``>= 2`` works).
    dt : float
        Sample time in seconds, ``> 0``.

    Returns
    -------
    Plant
    """
    n = as_positive_int(rooms, "rooms")
    if n < 2:
        raise ValueError(f"rooms = {n}: a network needs at least 2 rooms")
    C, k_in, k_out = 2e6, 60.0, np.full(n, 20.0)
    k_out[[0, -1]] = 30.0
    K = np.diag(k_out)
    for i in range(n - 1):
        K[i, i] += k_in
        K[i + 1, i + 1] += k_in
        K[i, i + 1] = K[i + 1, i] = -k_in
    A_c = -K / C
    B_c = np.eye(n) * 1e3 / C                       # heaters in kW
    x0 = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    x0[1:-1] *= 0.5
    return _continuous(
        "thermal_network", A_c, B_c, dt, 2.0, 1.0, 0.02, np.eye(n), 0.1 * np.eye(n), x0,
        tuple(f"T{i + 1} [K]" for i in range(n)), tuple(f"P{i + 1} [kW]" for i in range(n)),
        "RC building model (Ma, Kelman, Daly, Borrelli, IEEE CSM 2012); all numbers ours")


#: The library: name -> constructor (each returns a :class:`Plant` with its defaults).
PLANTS = {"double_integrator": double_integrator_plant, "cart_pole": cart_pole,
          "graph_laplacian": graph_laplacian, "quadrotor": quadrotor,
          "cessna_citation": cessna_citation, "thermal_network": thermal_network}


def plant(name):
    """The library plant ``name`` with its default parameters.

    Parameters
    ----------
    name : str
        A key of :data:`PLANTS`.

    Returns
    -------
    Plant

    Raises
    ------
    ValueError
        For an unknown name (the message lists the library).
    """
    if not isinstance(name, str) or name not in PLANTS:
        raise ValueError(f"plant name must be one of {sorted(PLANTS)}, got {name!r}")
    return PLANTS[name]()
