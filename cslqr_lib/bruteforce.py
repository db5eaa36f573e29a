"""Independent checks of the closed-form worst cases.

* :func:`vertex_worst_case`: the worst case of every constraint row over *all*
  disturbance sequences with entries ``+-sigma_w`` on a short horizon, by
  enumeration and simulation of the controller's state-space realisation.
  ``x_k`` is affine in the disturbances, so its extremes over the box are
  attained at vertices: this checks Proposition 2.1 without using its formula.
* :func:`closed_loop_response` / :func:`exact_worst_case`: the impulse response
  of a controller in feedback with a *given* (e.g. true) system, computed from
  the realisation (Section 3.3), and from it the exact worst case
  ``F_j Phi(k+1) x0 + sigma_w sum_{t<=k} ||F_j Phi(t)||_1`` over a long horizon,
  with a certified bound on what lies beyond it. This is what Theorem 3.1
  promises to keep below ``b``.
* :func:`h2_cost` : the LQR cost of the same closed loop from a Lyapunov equation.
"""
import itertools
from dataclasses import dataclass

import numpy as np

from ._validate import as_matrix, as_nonneg, as_positive_int, as_vector
from .systems import LinearSystem
from .tube import worst_case_tube

MAX_VERTEX_SEQUENCES = 2 ** 16


def closed_loop_matrices(system, controller):
    """State-space closed loop of ``system`` with ``controller``.

    The closed-loop state is ``z = (x, xi)``: ``z+ = A_cl z + E w``,
    ``x = C_x z``, ``u = C_u z``, with ``xi`` the controller state.

    Parameters
    ----------
    system : LinearSystem (n states, d inputs)
    controller : SLSController (anything with ``matrices()``) or a static gain (d, n)
        meaning ``u = K x``.

    Returns
    -------
    A_cl (N, N), E (N, n), C_x (n, N), C_u (d, N)
    """
    if not isinstance(system, LinearSystem):
        raise TypeError(f"system must be a LinearSystem, got {type(system).__name__}")
    A, B, n, d = system.A, system.B, system.n, system.d
    if isinstance(controller, np.ndarray) or isinstance(controller, list):
        K = as_matrix(controller, "controller", (d, n))
        A_K, B_K, C_K, D_K = np.zeros((0, 0)), np.zeros((0, n)), np.zeros((d, 0)), K
    else:
        A_K, B_K, C_K, D_K = controller.matrices()
    N_K = A_K.shape[0]
    A_cl = np.block([[A + B @ D_K, B @ C_K], [B_K, A_K]]) if N_K else A + B @ D_K
    E = np.vstack([np.eye(n), np.zeros((N_K, n))])
    C_x = np.hstack([np.eye(n), np.zeros((n, N_K))])
    C_u = np.hstack([D_K, C_K])
    return A_cl, E, C_x, C_u


def closed_loop_response(system, controller, T):
    """Impulse response ``Phi_x(1..T)``, ``Phi_u(1..T)`` of the closed loop.

    ``Phi_x(t) = C_x A_cl^{t-1} E`` and ``Phi_u(t) = C_u A_cl^{t-1} E``, so that
    ``x_k = Phi_x(k+1) x0 + sum_{t=1..k} Phi_x(t) w_{k-t}`` (eq. 1.2 with NOTES'
    indices). For a static gain this is ``(A + B K)^{t-1}`` and ``K (A + B K)^{t-1}``.

    Returns
    -------
    phi_x : (T, n, n), phi_u : (T, d, n)
    """
    T = as_positive_int(T, "T")
    A_cl, E, C_x, C_u = closed_loop_matrices(system, controller)
    M = E.copy()
    phi_x = np.empty((T, C_x.shape[0], E.shape[1]))
    phi_u = np.empty((T, C_u.shape[0], E.shape[1]))
    for t in range(T):
        phi_x[t], phi_u[t] = C_x @ M, C_u @ M
        M = A_cl @ M
    return phi_x, phi_u


@dataclass
class VertexWorstCase:
    """Brute-force extremes of ``F x_k`` (or ``F u_k``) for ``k = 0 .. horizon``.

    upper, lower : (horizon + 1, m);  n_sequences : how many were simulated.
    """

    upper: np.ndarray
    lower: np.ndarray
    n_sequences: int


def vertex_worst_case(system, controller, x0, sigma_w, F, horizon, signal="x"):
    """Max and min of ``F_j x_k`` over every disturbance sequence with entries ``+-sigma_w``.

    Enumerates all ``2^(n horizon)`` sequences ``w_0 .. w_{horizon-1}`` and
    simulates the closed loop in batch (exact, not a sample: the extremes of an
    affine function over a box are at its vertices). Checks Proposition 2.1.

    Parameters
    ----------
    system : LinearSystem       the plant the controller runs on
    controller : SLSController or static gain (d, n)
    x0 : (n,);  sigma_w : float;  F : (m, n) for ``signal="x"`` or (m, d) for ``"u"``
    horizon : int, at most ``16 / n`` (the number of sequences is capped at 2^16)

    Returns
    -------
    VertexWorstCase
    """
    n = system.n
    x0 = as_vector(x0, "x0", n)
    sigma_w = as_nonneg(sigma_w, "sigma_w")
    horizon = as_positive_int(horizon, "horizon")
    if signal not in ("x", "u"):
        raise ValueError(f"signal must be 'x' or 'u', got {signal!r}")
    count = 2 ** (n * horizon)
    if count > MAX_VERTEX_SEQUENCES:
        raise ValueError(f"horizon = {horizon} needs 2^{n * horizon} sequences (more than "
                         f"2^16); use horizon <= {16 // n}")
    A_cl, E, C_x, C_u = closed_loop_matrices(system, controller)
    C = C_x if signal == "x" else C_u
    F = as_matrix(F, "F", (None, C.shape[0]))
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=n * horizon)))
    W = sigma_w * signs.reshape(count, horizon, n)
    Z = np.tile(E @ x0, (count, 1))                                # z_0 for every sequence
    upper = np.empty((horizon + 1, F.shape[0]))
    lower = np.empty_like(upper)
    for k in range(horizon + 1):
        vals = Z @ (F @ C).T                                       # (count, m)
        upper[k], lower[k] = vals.max(axis=0), vals.min(axis=0)
        if k < horizon:
            Z = Z @ A_cl.T + W[:, k] @ E.T
    return VertexWorstCase(upper, lower, count)


@dataclass
class ExactWorstCase:
    """Exact worst case of a closed loop over ``k = 0 .. T`` plus a certified tail.

    Attributes
    ----------
    upper, lower : (T + 1, m)   ``max_w`` / ``min_w`` of ``F_j x_k`` (exact).
    sup : (m,)   certified upper bound on ``sup_{k >= 0} max_w F_j x_k``.
    inf : (m,)   certified lower bound on ``inf_{k >= 0} min_w F_j x_k``.
    tail : float  bound used for the times beyond ``T``.
    spectral_radius : float of the closed loop (>= 1: unstable, sup = inf = +-inf).
    """

    upper: np.ndarray
    lower: np.ndarray
    sup: np.ndarray
    inf: np.ndarray
    tail: float
    spectral_radius: float

    @property
    def stable(self):
        return self.spectral_radius < 1


def _power_tail(A_cl, T, m_max=2000):
    """``c`` with ``sum_{t >= T} ||A_cl^t||_inf <= c`` (inf if no power contracts)."""
    N = A_cl.shape[0]
    P, S = np.eye(N), 0.0
    for m in range(1, m_max + 1):
        S += np.linalg.norm(P, np.inf)
        P = P @ A_cl
        q = np.linalg.norm(P, np.inf)
        if q < 1:
            break
    else:
        return np.inf
    AT = np.linalg.matrix_power(A_cl, T)
    return float(np.linalg.norm(AT, np.inf) * S / (1 - q))


def exact_worst_case(system, controller, x0, sigma_w, F, T=400, signal="x"):
    """Exact worst case of ``F_j x_k`` (or ``F_j u_k``) for a controller on a given system.

    Computes the closed-loop response ``Phi(1..T+1)`` from the realisation and
    evaluates ``F_j Phi(k+1) x0 +- sigma_w sum_{t=1..k} ||F_j Phi(t)||_1``
    (Proposition 2.1 applied to the *actual* closed loop, exact for each k).
    ``sup``/``inf`` cover all ``k >= 0`` with a geometric tail bound, so
    ``sup <= b`` certifies that the constraints hold forever (Theorem 3.1's claim).

    Parameters
    ----------
    system : LinearSystem  (e.g. a true system in the uncertainty set)
    controller : SLSController or static gain (d, n)
    x0 : (n,);  sigma_w : float;  F : (m, n) or (m, d);  T : int horizon
    signal : "x" or "u"

    Returns
    -------
    ExactWorstCase
    """
    T = as_positive_int(T, "T")
    A_cl, E, C_x, C_u = closed_loop_matrices(system, controller)
    rho = float(np.max(np.abs(np.linalg.eigvals(A_cl)))) if A_cl.size else 0.0
    phi_x, phi_u = closed_loop_response(system, controller, T + 1)
    taps, C = (phi_x, C_x) if signal == "x" else (phi_u, C_u)
    F = as_matrix(F, "F", (None, C.shape[0]))
    tube = worst_case_tube(taps, x0, sigma_w, F=F, horizon=T)
    if rho >= 1:
        m = F.shape[0]
        return ExactWorstCase(tube.upper, tube.lower, np.full(m, np.inf), np.full(m, -np.inf),
                              np.inf, rho)
    c = _power_tail(A_cl, T)
    FC = np.abs(F @ C).sum(axis=1)                          # ||F_j C||_1
    x0n = float(np.max(np.abs(x0))) if len(x0) else 0.0
    # beyond T: the noise sum grows by at most sigma_w ||F_j C||_1 c, the x0 term is at most ||F_j C||_1 c ||x0||.
    extra = FC * c * (sigma_w + x0n)
    full_noise = tube.upper[-1] - (F @ taps[T]) @ x0          # sigma_w sum_{t<=T}
    sup = np.maximum(tube.upper.max(axis=0), full_noise + extra)
    inf = np.minimum(tube.lower.min(axis=0), -(full_noise + extra))
    return ExactWorstCase(tube.upper, tube.lower, sup, inf, float(c), rho)


def h2_cost(system, controller, Q, R):
    """LQR cost ``J`` (H2 norm, not squared, eq. 2.4 normalised by sigma^2) of the
    closed loop, from the discrete Lyapunov equation of its realisation.

    ``J^2 = trace(E^T P E)`` with ``P = A_cl^T P A_cl + C_x^T Q C_x + C_u^T R C_u``.
    Returns ``inf`` for an unstable closed loop.
    """
    from scipy.linalg import solve_discrete_lyapunov
    A_cl, E, C_x, C_u = closed_loop_matrices(system, controller)
    if np.max(np.abs(np.linalg.eigvals(A_cl))) >= 1:
        return np.inf
    Qc = C_x.T @ np.asarray(Q, float) @ C_x + C_u.T @ np.asarray(R, float) @ C_u
    P = solve_discrete_lyapunov(A_cl.T, Qc)
    return float(np.sqrt(np.trace(E.T @ P @ E)))
