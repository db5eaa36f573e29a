"""The controllers of the finite-horizon warm start (:mod:`cslqr_lib.sls.warmstart`): the
time-varying disturbance feedback it designs, and the switch to the infinite-horizon controller
after ``H`` steps."""
import numpy as np


class _Stepped:
    """A controller run one step at a time from ``t = 0``: the one ``reset``/``step`` of both
    controllers below; each supplies ``_restart()`` and ``_input(x)`` (the input ``u_t`` for the
    measured ``x_t``, with ``self.t`` still at ``t``)."""

    def reset(self):
        """Start again at ``t = 0``."""
        self._restart()
        self.t = 0

    def step(self, x):
        """The input ``u_t`` for the measured state ``x_t``; then ``t`` advances by one.

        Parameters
        ----------
        x : array_like, shape (n,)

        Returns
        -------
        numpy.ndarray, shape (d,)
        """
        u = self._input(np.asarray(x, dtype=float))
        self.t += 1
        return u


class WarmStartController(_Stepped):
    """``u_t = sum_{s<=t} Phi_u[t, s] w_hat_s`` with ``w_hat`` from the nominal model; ``step``
    raises ``RuntimeError`` once ``t = H``.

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

    def _restart(self):
        self._w, self._prev = [], None            # forget the disturbance estimates

    def _input(self, x):
        if self.t >= self.H:
            raise RuntimeError(f"the warm start has horizon H = {self.H}; hand over to the "
                               "infinite-horizon controller (SwitchedController)")
        w = x if self.t == 0 else x - self.A @ self._prev[0] - self.B @ self._prev[1]
        self._w.append(w)
        u = sum(self.phi_u[self.t, s] @ self._w[s] for s in range(self.t + 1))
        self._prev = (x, u)
        return u


class SwitchedController(_Stepped):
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

    def _restart(self):
        self.warm.reset()
        self.after.reset()

    def _input(self, x):
        return self.warm.step(x) if self.t < self.warm.H else self.after.step(x)
