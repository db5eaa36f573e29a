"""The controllers of the finite-horizon warm start (:mod:`cslqr_lib.sls.warmstart`): the
time-varying disturbance feedback it designs, and the switch to the infinite-horizon controller
after ``H`` steps."""
import numpy as np


class WarmStartController:
    """``u_t = sum_{s<=t} Phi_u[t, s] w_hat_s`` with ``w_hat`` from the nominal model.

    Parameters
    ----------
    A_hat, B_hat : array_like, shapes (n, n) and (n, d)
        The design model.
    phi_u : array_like, shape (H, H+1, d, n)
        Blocks ``Phi_u[t, s]``.
    """

    def __init__(self, A_hat, B_hat, phi_u):
        self.A, self.B, self.phi_u = np.asarray(A_hat), np.asarray(B_hat), np.asarray(phi_u)
        self.H = self.phi_u.shape[0]
        self.reset()

    def reset(self):
        """Start again at ``t = 0`` (forget the disturbance estimates)."""
        self.t, self._w, self._prev = 0, [], None

    def step(self, x):
        """The input ``u_t`` for the measured state ``x_t`` (``RuntimeError`` once ``t = H``).

        Parameters
        ----------
        x : array_like, shape (n,)

        Returns
        -------
        numpy.ndarray, shape (d,)
        """
        if self.t >= self.H:
            raise RuntimeError(f"the warm start has horizon H = {self.H}; hand over to the "
                               "infinite-horizon controller (SwitchedController)")
        x = np.asarray(x, dtype=float)
        w = x if self.t == 0 else x - self.A @ self._prev[0] - self.B @ self._prev[1]
        self._w.append(w)
        u = sum(self.phi_u[self.t, s] @ self._w[s] for s in range(self.t + 1))
        self._prev = (x, u)
        self.t += 1
        return u


class SwitchedController:
    """Warm start for ``H`` steps, then ``after``, started afresh from ``x_H`` (its ``x0``).

    Parameters
    ----------
    warm : WarmStartController
    after : SLSController
        Or any object with ``reset()`` and ``step(x)``.
    """

    def __init__(self, warm, after):
        self.warm, self.after = warm, after
        self.reset()

    def reset(self):
        """Reset both controllers and start again at ``t = 0``."""
        self.warm.reset()
        self.after.reset()
        self.t = 0

    def step(self, x):
        """The input for the measured state: the warm start's for ``t < H``, then ``after``'s.

        Parameters
        ----------
        x : array_like, shape (n,)

        Returns
        -------
        numpy.ndarray, shape (d,)
        """
        self.t += 1
        if self.t <= self.warm.H:
            return self.warm.step(x)
        return self.after.step(x)
