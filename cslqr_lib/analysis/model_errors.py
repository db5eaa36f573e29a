"""The error system of Section 3.2 for a concrete model error ``(Delta_A, Delta_B)``.

With responses ``(Phi_x, Phi_u, V)`` designed on ``(A_hat, B_hat)`` (eq. 3.4)
and a true system ``A* = A_hat + Delta_A``, ``B* = B_hat + Delta_B``::

    [zI - A*, -B*] [Phi_x; Phi_u] = I + delta_L,
    delta_L = -(z^-L V + Delta_A Phi_x + Delta_B Phi_u),

so the true closed loop is ``[Phi_x; Phi_u] (I + delta_L)^{-1}`` ((3.1) and the
FIR version of Theorem 3.1 in Appendix A). For FIR taps
``z Phi_x - A Phi_x - B Phi_u = I - z^-L V`` with ``V = A Phi_x(L) + B Phi_u(L)``;
the FIR-tail identity of Appendix A and the FIR problem there print ``+ z^-L V``.
The paper's ``Delta_hat`` has the other sign for the model error; norms of
``delta_L`` over a symmetric error set are unaffected.
"""
import numpy as np

from ..validation import as_matrix, as_positive_int, check_type
from ..sls.norms import hinf_bounds, l1_norm
from ..model.systems import LinearSystem, Uncertainty


def delta_taps(phi_x, phi_u, V, Delta_A, Delta_B):
    """Taps of the error system ``delta_L`` of Section 3.2 (module docstring).

    ``-(Delta_A Phi_x(t) + Delta_B Phi_u(t))``, minus ``V`` at ``t = L``.

    Parameters
    ----------
    phi_x : array_like, shape (L, n, n)
        State response taps.
    phi_u : array_like, shape (L, d, n)
        Input response taps.
    V : array_like, shape (n, n), or None
        FIR tail (``None``: no tail).
    Delta_A : array_like, shape (n, n)
        Model error of ``A``.
    Delta_B : array_like, shape (n, d)
        Model error of ``B``.

    Returns
    -------
    numpy.ndarray, shape (L, n, n)
    """
    phi_x, phi_u = np.asarray(phi_x, float), np.asarray(phi_u, float)
    n = phi_x.shape[1]
    Delta_A = as_matrix(Delta_A, "Delta_A", (n, n))
    Delta_B = as_matrix(Delta_B, "Delta_B", (n, phi_u.shape[1]))
    D = -(np.einsum("ij,tjk->tik", Delta_A, phi_x) + np.einsum("ij,tjk->tik", Delta_B, phi_u))
    if V is not None:
        D[-1] = D[-1] - np.asarray(V, float)
    return D


def realised_norms(phi_x, phi_u, V, Delta_A, Delta_B):
    """``(||delta_L||_L1, ||delta_L||_Hinf)`` for one model error: the quantities that (3.3) bounds.

    L1 exact; H-infinity as the upper end of the certified bracket of ``hinf_bounds``.

    Parameters
    ----------
    phi_x : array_like, shape (L, n, n)
        State response taps.
    phi_u : array_like, shape (L, d, n)
        Input response taps.
    V : array_like, shape (n, n), or None
        FIR tail.
    Delta_A : array_like, shape (n, n)
        Model error of ``A``.
    Delta_B : array_like, shape (n, d)
        Model error of ``B``.

    Returns
    -------
    l1 : float
        ``||delta_L||_L1``.
    hinf : float
        Upper bound on ``||delta_L||_Hinf``.
    """
    D = delta_taps(phi_x, phi_u, V, Delta_A, Delta_B)
    return l1_norm(D), hinf_bounds(D)[1]


def true_response(phi_x, phi_u, V, Delta_A, Delta_B, T):
    """``[Phi_x; Phi_u] (I + delta_L)^{-1}``: taps 1..T of the true closed loop.

    ``D = (I + delta_L)^{-1}`` by the recursion ``D(0) = I``,
    ``D(k) = -sum_{t=1}^{k} delta(t) D(k-t)``; then ``Phi~(k) = sum_t Phi(t) D(k-t)``
    (Lemma A.1). Independent of the state-space route in :mod:`cslqr_lib.analysis.bruteforce`.

    Parameters
    ----------
    phi_x : array_like, shape (L, n, n)
        State response taps designed on the estimate.
    phi_u : array_like, shape (L, d, n)
        Input response taps.
    V : array_like, shape (n, n), or None
        FIR tail.
    Delta_A : array_like, shape (n, n)
        Model error of ``A``.
    Delta_B : array_like, shape (n, d)
        Model error of ``B``.
    T : int
        Number of taps of the true response.

    Returns
    -------
    phi_x_true : numpy.ndarray, shape (T, n, n)
        True state response.
    phi_u_true : numpy.ndarray, shape (T, d, n)
        True input response.
    """
    T = as_positive_int(T, "T")
    delta = delta_taps(phi_x, phi_u, V, Delta_A, Delta_B)
    L, n = delta.shape[0], delta.shape[1]
    D = np.zeros((T, n, n))
    D[0] = np.eye(n)
    for k in range(1, T):
        for t in range(1, min(k, L) + 1):
            D[k] -= delta[t - 1] @ D[k - t]
    out = []
    for P in (np.asarray(phi_x, float), np.asarray(phi_u, float)):
        R = np.zeros((T, P.shape[1], n))
        for k in range(1, T + 1):
            for t in range(1, min(k, L) + 1):
                R[k - 1] += P[t - 1] @ D[k - t]
        out.append(R)
    return out[0], out[1]


def in_budget(Delta_A, Delta_B, uncertainty, rtol=1e-9):
    """True when ``||Delta_A||_p <= eps_A_p`` and ``||Delta_B||_p <= eps_B_p`` for p = 2, inf.

    The error budget of Section 1.

    Parameters
    ----------
    Delta_A : array_like, shape (n, n)
        Model error of ``A``.
    Delta_B : array_like, shape (n, d)
        Model error of ``B``.
    uncertainty : Uncertainty
        The budget.
    rtol : float
        Relative slack on every budget.

    Returns
    -------
    bool
    """
    u = uncertainty
    ok = (np.linalg.norm(Delta_A, 2) <= u.eps_A_2 * (1 + rtol) + 1e-15,
          np.linalg.norm(Delta_A, np.inf) <= u.eps_A_inf * (1 + rtol) + 1e-15,
          np.linalg.norm(Delta_B, 2) <= u.eps_B_2 * (1 + rtol) + 1e-15,
          np.linalg.norm(Delta_B, np.inf) <= u.eps_B_inf * (1 + rtol) + 1e-15)
    return all(ok)


def scale_into_budget(Delta_A, Delta_B, uncertainty):
    """Scale ``(Delta_A, Delta_B)`` (each separately) onto the boundary of the budget.

    Each matrix is multiplied by the largest factor keeping both its 2- and
    inf-norm within budget, so at least one of them holds with equality.

    Parameters
    ----------
    Delta_A : array_like, shape (n, n)
        Model error of ``A`` (a zero matrix stays zero).
    Delta_B : array_like, shape (n, d)
        Model error of ``B``.
    uncertainty : Uncertainty
        The budget.

    Returns
    -------
    Delta_A, Delta_B : numpy.ndarray
        The scaled errors.
    """
    u = uncertainty
    out = []
    for D, e2, ei in ((Delta_A, u.eps_A_2, u.eps_A_inf), (Delta_B, u.eps_B_2, u.eps_B_inf)):
        D = np.asarray(D, float)
        n2, ni = np.linalg.norm(D, 2), np.linalg.norm(D, np.inf)
        out.append(np.zeros_like(D) if n2 == 0 else D * min(e2 / n2, ei / ni))
    return out[0], out[1]


def vertex_errors(n, d, uncertainty):
    """Sign-aligned single-entry model errors on the boundary of the budget.

    ``Delta_A = +-e_A e_i e_p^T`` and ``Delta_B = +-e_B e_l e_q^T`` with
    ``e_A = min(eps_A_2, eps_A_inf)`` (a single entry has equal 2- and inf-norms),
    over all rows, columns and signs: ``(2 n^2) (2 n d)`` pairs. Because the L1 norm
    of each row of ``delta`` is convex in that row's error, the extreme points of
    the l1 ball of a row (the rows of an inf-norm ball) are signed unit vectors,
    and a one-row error has equal 2- and inf-norms, these include an error that
    maximises ``||delta_L||_L1`` over the whole budget whenever
    ``eps_2 >= eps_inf`` (e.g. :meth:`Uncertainty.uniform`).

    Parameters
    ----------
    n : int
        State dimension.
    d : int
        Input dimension.
    uncertainty : Uncertainty
        The budget.

    Returns
    -------
    list of tuple
        Pairs ``(Delta_A, Delta_B)`` of shapes ``(n, n)`` and ``(n, d)``.
    """
    check_type(uncertainty, "uncertainty", Uncertainty)
    eA = min(uncertainty.eps_A_2, uncertainty.eps_A_inf)
    eB = min(uncertainty.eps_B_2, uncertainty.eps_B_inf)
    return [(a, b) for a in _signed_entries(n, n, eA) for b in _signed_entries(n, d, eB)]


def _signed_entries(rows, cols, e):
    """Every ``(rows, cols)`` matrix with one entry ``+-e`` and zeros elsewhere."""
    out = []
    for i in range(rows):
        for j in range(cols):
            for s in (1.0, -1.0):
                M = np.zeros((rows, cols))
                M[i, j] = s * e
                out.append(M)
    return out


def shifted(system, Delta_A, Delta_B):
    """The true system ``(A + Delta_A, B + Delta_B)`` for a model error (Section 3.2).

    Parameters
    ----------
    system : LinearSystem
        The estimate.
    Delta_A : array_like, shape (n, n)
        Model error of ``A``.
    Delta_B : array_like, shape (n, d)
        Model error of ``B``.

    Returns
    -------
    LinearSystem
    """
    return LinearSystem(system.A + Delta_A, system.B + Delta_B)
