"""Plants beyond the paper's double integrator, for tests, benchmarks and readers who want to
try the library on something larger: random well-conditioned plants of any size, and boxes
around them.
"""
import numpy as np

from ..validation import as_positive_int, as_rng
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
