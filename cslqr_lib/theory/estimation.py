"""Learning with control (Section 5): trajectories of ``u = K x + eta`` (5.1)
with bounded uniform ``w`` and ``eta``, the least-squares error of (5.2) against
the trajectory length ``T`` over many trials, its log-log slope, the response
constants ``C_x, C_u, rho`` of Theorem 5.1, and the worst case over all bounded
disturbances of a learning controller on a given true system.

The simulation and worst-case primitives live in :mod:`cslqr_lib.analysis.batch` (re-exported
here: ``uniform_noise``, ``simulate_batch``, ``response_constants``, ``worst_case_peaks``).
"""
from dataclasses import dataclass

import numpy as np

from ..validation import as_positive_int, as_rng
from ..analysis.batch import (response_constants, simulate_batch, uniform_noise,
                              worst_case_peaks)

__all__ = ["EstimationResult", "estimation_experiment", "least_squares_errors", "loglog_slope",
           "response_constants", "simulate_batch", "uniform_noise", "worst_case_peaks"]


def least_squares_errors(x, u, true_system, Ts):
    """Errors of the least-squares estimate (5.2) on the first ``T`` transitions of each trial.

    ``max(||A_hat - A*||_2, ||B_hat - B*||_2)`` for every ``T`` in ``Ts`` (the quantity of
    Theorem 5.1).

    Parameters
    ----------
    x : array_like, shape (N, T_max + 1, n)
        States.
    u : array_like, shape (N, T_max, d)
        Inputs.
    true_system : LinearSystem
        ``(A*, B*)``.
    Ts : sequence of int
        Trajectory lengths ``<= T_max``.

    Returns
    -------
    numpy.ndarray, shape (N, len(Ts))

    Raises
    ------
    ValueError
        For a rank-deficient prefix (increase ``T`` or excite with ``sigma_eta > 0``).
    """
    x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
    N, T_max, d = u.shape
    n = x.shape[2]
    Ts = [as_positive_int(int(T), "T") for T in Ts]
    if max(Ts) > T_max:
        raise ValueError(f"Ts go up to {max(Ts)} but the trajectories have {T_max} transitions")
    Z = np.concatenate([x[:, :-1], u], axis=2)                    # (N, T, n + d)
    Y = x[:, 1:]                                                   # (N, T, n)
    G = np.cumsum(np.einsum("nti,ntj->ntij", Z, Z), axis=1)        # prefix Gram matrices
    H = np.cumsum(np.einsum("nti,ntj->ntij", Z, Y), axis=1)
    theta_true = np.hstack([true_system.A, true_system.B]).T       # (n + d, n)
    out = np.empty((N, len(Ts)))
    for i, T in enumerate(Ts):
        GT, HT = G[:, T - 1], H[:, T - 1]
        if np.any(np.linalg.cond(GT) > 1e12):
            raise ValueError(f"the data [x_k, u_k] of T = {T} transitions are (nearly) rank "
                             "deficient: use a longer T or sigma_eta > 0")
        E = np.linalg.solve(GT, HT) - theta_true                   # (N, n + d, n)
        out[:, i] = np.maximum(np.linalg.norm(E[:, :n], 2, axis=(1, 2)),
                               np.linalg.norm(E[:, n:], 2, axis=(1, 2)))
    return out


@dataclass
class EstimationResult:
    """Errors of (5.2) over trials.

    Attributes
    ----------
    Ts : numpy.ndarray, shape (m,)
        Trajectory lengths.
    errors : numpy.ndarray, shape (n_trials, m)
        ``errors[i, j]`` for trial ``i`` and ``T = Ts[j]``.
    sigma_w : float
        Noise level used.
    sigma_eta : float
        Excitation level used.
    """

    Ts: np.ndarray
    errors: np.ndarray
    sigma_w: float
    sigma_eta: float

    def quartiles(self):
        """The quartiles of the error at each ``T``.

        Returns
        -------
        q25, median, q75 : numpy.ndarray, shape (len(Ts),)
        """
        return tuple(np.percentile(self.errors, [25, 50, 75], axis=0))

    def slope(self):
        """Log-log slope of the median error against T (Theorem 5.1 predicts -1/2).

        Returns
        -------
        float
        """
        return loglog_slope(self.Ts, np.median(self.errors, axis=0))


def estimation_experiment(true_system, controller, x0, Ts, sigma_w, sigma_eta, n_trials, rng=None,
                          chunk=100):
    """Least-squares errors of (5.2) on trajectories of the learning controller (5.1).

    With ``w``, ``eta`` uniform on ``[-sigma_w, sigma_w]^n``, ``[-sigma_eta, sigma_eta]^d``.

    Parameters
    ----------
    true_system : LinearSystem
        ``(A*, B*)``.
    controller : SLSController, SynthesisResult or array_like, shape (d, n)
        The ``K`` of (5.1).
    x0 : array_like, shape (n,)
        Initial condition.
    Ts : sequence of int
        Trajectory lengths (sorted here).
    sigma_w : float
        Noise bound.
    sigma_eta : float
        Excitation bound.
    n_trials : int
        Number of trials.
    rng : int, numpy.random.Generator or None
        Seed or generator.
    chunk : int
        Trials simulated together.

    Returns
    -------
    EstimationResult
    """
    n_trials = as_positive_int(n_trials, "n_trials")
    Ts = np.array(sorted(int(T) for T in Ts))
    rng = as_rng(rng)
    n, d = true_system.n, true_system.d
    errs = []
    for start in range(0, n_trials, chunk):
        m = min(chunk, n_trials - start)
        w = uniform_noise(rng, (m, Ts[-1], n), sigma_w)
        eta = uniform_noise(rng, (m, Ts[-1], d), sigma_eta)
        x, u = simulate_batch(true_system, controller, x0, w, eta)
        errs.append(least_squares_errors(x, u, true_system, Ts))
    return EstimationResult(Ts, np.vstack(errs), float(sigma_w), float(sigma_eta))


def loglog_slope(Ts, values):
    """Least-squares slope of ``log(values)`` against ``log(Ts)``.

    Parameters
    ----------
    Ts : array_like, shape (m,)
        Positive abscissae, ``m >= 2``.
    values : array_like, shape (m,)
        Positive values.

    Returns
    -------
    float
    """
    Ts, values = np.asarray(Ts, dtype=float), np.asarray(values, dtype=float)
    if Ts.shape != values.shape or Ts.size < 2:
        raise ValueError("Ts and values must be 1-D arrays of the same length >= 2")
    if np.any(Ts <= 0) or np.any(values <= 0):
        raise ValueError("Ts and values must be positive for a log-log fit")
    return float(np.polyfit(np.log(Ts), np.log(values), 1)[0])
