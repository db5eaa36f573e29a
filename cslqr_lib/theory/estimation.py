"""Learning with control (Section 5): trajectories of ``u = K x + eta`` (5.1)
with bounded uniform ``w`` and ``eta``, the least-squares error of (5.2) against
the trajectory length ``T`` over many trials, its log-log slope, the response
constants ``C_x, C_u, rho`` of Theorem 5.1, and the worst case over all bounded
disturbances of a learning controller on a given true system.

Trials are simulated together through the closed-loop realisation of
:mod:`cslqr_lib.analysis.closed_loop` (one matrix product per time step for all trials).
"""
import math
from dataclasses import dataclass

import numpy as np

from ..validation import as_nonneg, as_positive_int, as_rng, as_vector, check_type
from ..analysis.closed_loop import closed_loop, impulse_with_tail, responses
from ..model.polytope import Polytope
from ..model.systems import LinearSystem


def uniform_noise(rng, shape, bound):
    """I.i.d. coordinates uniform on ``[-bound, bound]``: the bounded noise of Section 5.

    Zero mean, ``E x^2 = bound^2/3``, ``E x^4 / (E x^2)^2 = 9/5``.

    Parameters
    ----------
    rng : int, numpy.random.Generator or None
        Seed or generator.
    shape : tuple of int
        Output shape.
    bound : float
        Half-width.

    Returns
    -------
    numpy.ndarray, shape ``shape``
    """
    bound = as_nonneg(bound, "bound")
    return as_rng(rng).uniform(-bound, bound, size=shape)


def simulate_batch(system, controller, x0, w, eta=None):
    """Simulate many trials of ``x+ = A x + B u + w``, ``u = K x + eta`` (5.1) at once.

    Parameters
    ----------
    system : LinearSystem
        The plant, e.g. the true system.
    controller : SLSController, SynthesisResult or array_like, shape (d, n)
        The ``K`` of (5.1), or a static gain; its state starts at 0.
    x0 : array_like, shape (n,)
        Initial condition.
    w : array_like, shape (N, T, n)
        Disturbances.
    eta : array_like, shape (N, T, d), or None
        Excitation.

    Returns
    -------
    x : numpy.ndarray, shape (N, T + 1, n)
        States (same as :func:`cslqr_lib.simulate` trial by trial).
    u : numpy.ndarray, shape (N, T, d)
        Inputs.
    """
    check_type(system, "system", LinearSystem)
    n, d = system.n, system.d
    x0 = as_vector(x0, "x0", n)
    w = np.asarray(w, dtype=float)
    if w.ndim != 3 or w.shape[2] != n:
        raise ValueError(f"w must have shape (N, T, {n}), got {w.shape}")
    N, T, _ = w.shape
    eta = np.zeros((N, T, d)) if eta is None else np.asarray(eta, dtype=float)
    if eta.shape != (N, T, d):
        raise ValueError(f"eta must have shape {(N, T, d)}, got {eta.shape}")
    cl = closed_loop(controller, system)
    s = np.zeros((N, cl.A_cl.shape[0]))
    s[:, :n] = x0
    x = np.empty((N, T + 1, n))
    u = np.empty((N, T, d))
    x[:, 0] = x0
    AT, BwT, BeT, CuT = cl.A_cl.T, cl.B_w.T, cl.B_eta.T, cl.C_u.T
    for k in range(T):
        u[:, k] = s @ CuT + eta[:, k]
        s = s @ AT + w[:, k] @ BwT + eta[:, k] @ BeT
        x[:, k + 1] = s[:, :n]
    return x, u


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


def response_constants(controller, system, rho=None, n_taps=2000):
    """``C_x, C_u, rho`` of Theorem 5.1 for the responses of ``controller`` on ``system``.

    ``Phi_x in (1/z) RH_inf(C_x, rho)``, i.e. ``||Phi_x(k)||_2 <= C_x rho^(k-1)``.
    ``rho`` defaults to ``(1 + r)/2`` with ``r`` the closed-loop spectral radius (the recipe of
    Lemma A.4); then ``C = max_k ||Phi(k)||_2 / rho^(k-1)`` over ``n_taps`` taps (decayed by then).

    Parameters
    ----------
    controller : SLSController, SynthesisResult or array_like, shape (d, n)
        The ``K`` of (5.1).
    system : LinearSystem
        The plant.
    rho : float or None
        Decay rate in ``(r, 1)``.
    n_taps : int
        Taps examined.

    Returns
    -------
    dict
        ``C_x``, ``C_u``, ``rho``, ``spectral_radius``.
    """
    r = closed_loop(controller, system).spectral_radius
    if r >= 1:
        raise ValueError(f"the closed loop is unstable (spectral radius {r:.4g}); "
                         "Theorem 5.1 needs a stabilising K")
    rho = (1 + r) / 2 if rho is None else float(rho)
    if not r < rho < 1:
        raise ValueError(f"rho must lie in (spectral radius {r:.4g}, 1), got {rho!r}")
    phi_x, phi_u = responses(controller, system, n_taps)
    return dict(C_x=_decay_constant(phi_x, rho), C_u=_decay_constant(phi_u, rho), rho=rho,
                spectral_radius=r)


def _decay_constant(taps, rho):
    """``max_k ||taps[k]||_2 / rho^k``, computed in log space (``rho^-k`` overflows for fast
    loops), over the taps above round-off (``1e-12`` of the largest): a finite response, such as
    an exact FIR closed loop, leaves taps of order ``1e-16`` that are zero, not a slow decay."""
    norms = np.linalg.norm(taps, 2, axis=(1, 2))
    k = np.flatnonzero(norms > 1e-12 * norms.max())
    if k.size == 0:
        return 0.0
    return float(np.exp(np.max(np.log(norms[k]) - k * math.log(rho))))


def worst_case_peaks(controller, system, X, U, x0, sigma_w, sigma_eta, tol=1e-10):
    """Exact worst case of ``F_x x_k`` and ``F_u u_k`` over all bounded ``w`` and ``eta``.

    Over *all* ``||w_k||_inf <= sigma_w``, ``||eta_k||_inf <= sigma_eta``, for ``controller``
    on ``system`` (Proposition 2.1's formula applied to the true closed loop, inputs ``w`` and
    ``eta``). The sums over the infinite past are truncated where ``||A_cl^N|| <= tol`` and the
    omitted part is bounded and added. Requires ``b > 0`` and a stable closed loop.

    Parameters
    ----------
    controller : SLSController, SynthesisResult or array_like, shape (d, n)
        The controller, or a static gain.
    system : LinearSystem
        The plant.
    X : Polytope
        State constraint set.
    U : Polytope
        Input constraint set.
    x0 : array_like, shape (n,)
        Initial condition.
    sigma_w : float
        Bound on ``||w_k||_inf``.
    sigma_eta : float
        Bound on ``||eta_k||_inf``.
    tol : float
        Truncation tolerance.

    Returns
    -------
    state_ratio : float
        ``max_{k, j} (worst F_j x_k) / b_j`` (<= 1 means no disturbance sequence can violate
        the constraint on this system).
    input_ratio : float
        The same for ``u``.
    """
    for name, P in (("X", X), ("U", U)):
        check_type(P, name, Polytope)
        if np.any(P.b <= 0):
            raise ValueError(f"{name}.b must be positive (the origin inside {name}) for ratios")
    cl = closed_loop(controller, system)
    if not cl.is_stable:
        return math.inf, math.inf
    n, d = system.n, system.d
    x0 = as_vector(x0, "x0", n)
    Bin = np.hstack([sigma_w * cl.B_w, sigma_eta * cl.B_eta])     # scaled inputs (w, eta)
    ratios = []
    for F, b, C, D in ((X.F, X.b, cl.C_x, np.zeros((n, n + d))),
                       (U.F, U.b, cl.C_u, np.hstack([np.zeros((d, n)), sigma_eta * np.eye(d)]))):
        taps, _, tail = impulse_with_tail(cl.A_cl, Bin, F @ C, F @ D, tol)
        # taps[0]: direct term at lag 0; taps[t] = F C A^(t-1) Bin: lag t, t = 1..N.
        N = taps.shape[0] - 1
        noise = np.cumsum(np.abs(taps).sum(axis=2), axis=0)        # (N + 1, rows), k = 0..N
        s0 = np.zeros(cl.A_cl.shape[0])
        s0[:n] = x0
        P, x0_part, sum_P = F @ C, [], 0.0                        # P = F C A^k
        for _ in range(N + 1):
            x0_part.append(P @ s0)
            sum_P += np.linalg.norm(P, np.inf) if len(x0_part) <= N else 0.0
            P = P @ cl.A_cl
        vals = np.array(x0_part) + noise                            # worst F_j (.)_k, k = 0..N
        # k > N: |F C A^k s0| <= ||A^(N+1) s0||_inf sum_m ||F C A^m||_inf (geometric in blocks of N).
        AN = np.linalg.matrix_power(cl.A_cl, N)
        a = np.linalg.norm(AN, np.inf)
        rem = np.abs(AN @ cl.A_cl @ s0).max() * sum_P / (1 - a) if a < 1 else math.inf
        later = noise[-1] + tail + rem
        ratios.append(float(max(np.max(vals / b), np.max(later / b))))
    return ratios[0], ratios[1]
