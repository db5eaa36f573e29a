"""The record of a library plant (:mod:`cslqr_lib.model.plants`) and the one zero-order-hold
discretisation the library uses."""
from dataclasses import dataclass

import numpy as np

from ..validation import as_positive
from .conversion import zero_order_hold
from .polytope import Polytope
from .problem import ConstrainedLQR
from .systems import LinearSystem


@dataclass(frozen=True, eq=False)
class Plant:
    """A plant of the library: a discrete-time model with its constraint boxes (in physical
    units), disturbance bound, LQR weights and a reference initial condition, i.e. everything
    problem (2.1) needs.

    Attributes
    ----------
    name : str
        Short name (the key of :data:`PLANTS`).
    system : LinearSystem
        The discrete-time model ``x+ = A x + B u + w`` (eq. 1.1), shapes ``(n, n)``, ``(n, d)``.
    dt : float or None
        Sample time in seconds (``None`` for a plant written in discrete time without one).
    A_c, B_c : numpy.ndarray or None
        The continuous-time model ``xdot = A_c x + B_c u`` that ``system`` is the zero-order
        hold of at ``dt`` (``None`` for a plant written in discrete time).
    X, U : Polytope
        State and input constraint sets, in the units of ``states`` and ``inputs``.
    sigma_w : float
        Disturbance bound ``||w_k||_inf`` (units of the states, per step).
    Q, R : numpy.ndarray, shapes (n, n), (d, d)
        LQR weights.
    x0 : numpy.ndarray, shape (n,)
        A reference initial condition inside ``X``.
    states, inputs : tuple of str
        Names with units.
    source : str
        Where the model comes from (and which numbers are ours).
    """

    name: str
    system: LinearSystem
    dt: float
    A_c: np.ndarray
    B_c: np.ndarray
    X: Polytope
    U: Polytope
    sigma_w: float
    Q: np.ndarray
    R: np.ndarray
    x0: np.ndarray
    states: tuple
    inputs: tuple
    source: str

    @property
    def n(self):
        """State dimension."""
        return self.system.n

    @property
    def d(self):
        """Input dimension."""
        return self.system.d

    def problem(self, system=None, x0=None, sigma_w=None):
        """The constrained LQR (2.1) of this plant.

        Parameters
        ----------
        system : LinearSystem or None
            Design model (an estimate); ``None`` for the plant's own model.
        x0 : array_like, shape (n,), or None
            Initial condition; ``None`` for the reference :attr:`x0`.
        sigma_w : float or None
            Disturbance bound; ``None`` for :attr:`sigma_w`.

        Returns
        -------
        ConstrainedLQR
        """
        return ConstrainedLQR(system=self.system if system is None else system, Q=self.Q,
                              R=self.R, X=self.X, U=self.U,
                              x0=self.x0 if x0 is None else x0,
                              sigma_w=self.sigma_w if sigma_w is None else sigma_w)

    def __repr__(self):
        dt = "discrete" if self.dt is None else f"dt={self.dt:g} s"
        return (f"Plant({self.name!r}, n={self.n}, d={self.d}, {dt}, "
                f"sigma_w={self.sigma_w:g})")


def zoh(A_c, B_c, dt):
    """The plant ``dx/dt = A_c x + B_c u`` sampled by zero-order hold at ``dt``: the one
    discretisation of the library (:func:`cslqr_lib.model.conversion.zero_order_hold`, also
    behind ``LinearSystem.from_control``), with the sample time kept on the system.

    Parameters
    ----------
    A_c : numpy.ndarray, shape (n, n)
    B_c : numpy.ndarray, shape (n, d)
    dt : float
        Sample time, ``> 0``.

    Returns
    -------
    LinearSystem
    """
    A_c, B_c = np.asarray(A_c, dtype=float), np.asarray(B_c, dtype=float)
    dt = as_positive(dt, "dt")
    return LinearSystem(*zero_order_hold(A_c, B_c, dt), dt=dt)


__all__ = ["Plant", "zoh"]
