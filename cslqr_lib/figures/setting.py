"""The experimental setting of Section 6, shared by every panel.

Double integrator ``x+ = [[1, 0.1], [0, 1]] x + [0; 1] u + w``, states in
``[-8, 8]^2``, inputs in ``[-4, 4]``, ``sigma_w = 0.1``, FIR length ``L = 15``.
The paper does not state ``Q`` and ``R``; we use ``Q = I``, ``R = I`` (NOTES
erratum 7). Estimates are random perturbations of the true system on the
boundary of the error budget (:func:`cslqr_lib.perturb`).
"""
import numpy as np

import cslqr_lib as cl

SIGMA_W = 0.1
L = 15
R_X = 8.0
R_U = 4.0
CAPTION = (r"Sec. 6 double integrator, $|x|_\infty\leq 8$, $|u|\leq 4$, $\sigma_w=0.1$, "
           r"$L=15$, $Q=R=I$ (not stated in the paper)")


def true_system():
    """``(A*, B*)`` of Section 6."""
    return cl.double_integrator()


def problem(system, x0=(0.0, 0.0), r_x=R_X, r_u=R_U, sigma_w=SIGMA_W):
    """The constrained LQR (2.1) of Section 6 on ``system`` (estimate or truth)."""
    return cl.ConstrainedLQR(system=system, Q=np.eye(2), R=np.eye(1),
                             X=cl.Polytope.box(2, r_x), U=cl.Polytope.box(1, r_u),
                             x0=np.asarray(x0, dtype=float), sigma_w=sigma_w)


def uncertainty(eps):
    """``eps_A,p = eps_B,p = eps`` for ``p = 2, inf`` (the paper's ``eps_inf``)."""
    return cl.Uncertainty.uniform(eps)


def estimate(eps, seed):
    """A random estimate with errors on the boundary of ``uncertainty(eps)``.

    The same ``seed`` gives the same error *direction* for every ``eps`` (the
    uniform draw is only rescaled), so sweeps over ``eps`` move along one ray.
    """
    return cl.perturb(true_system(), uncertainty(eps), rng=np.random.default_rng(seed))


def uniform_noise(rng, T, dim, bound):
    """``T`` i.i.d. vectors uniform on ``[-bound, bound]^dim`` (zero mean, bounded)."""
    return rng.uniform(-bound, bound, size=(T, dim))
