"""The constraint rows (cvxpy) that every convex program of the engine is built from; the same
constraint functions evaluated in numpy on given taps are :mod:`cslqr_lib.sls.constraints`.

Each function returns cvxpy constraints (and, where useful, the expression it bounds) for one
constraint family of the paper, written once and shared by the synthesis program
(:mod:`cslqr_lib.sls.program`: nominal, robust (3.6), learning, largest excitation, doubly robust
(4.2), additive (B.1)), the smallest-tau LP (:mod:`cslqr_lib.sls.diagnose`) and the
finite-horizon warm start (:mod:`cslqr_lib.sls.warmstart`).

Layout. FIR taps enter as block rows: ``Y = [Phi(1) ... Phi(L)]`` of shape ``(r, L n)``, so
``A @ Y_x[:, :-n]`` maps every tap at once. The programs use homogenised responses ``Y = s Phi``
(``s = 1/(1 - gamma)``, module docstring of :mod:`cslqr_lib.sls.program`); the rows below are
homogeneous of degree one in ``(Y, s)`` and work for either.

Absolute values enter through slack variables ``T >= |M|`` (elementwise), and row sums of
prefixes ``||F_j Phi[k:1]||_1`` through a running sum ``c[:, k] = c[:, k-1] + r[:, k]``: each row
of the resulting constraint matrix touches a handful of variables, which keeps the interior-point
factorisations sparse.
"""
import cvxpy as cp
import numpy as np


def block_sums(L, n):
    """``(L n, L)`` matrix that sums each group of ``n`` consecutive columns of a block row.

    Parameters
    ----------
    L : int
        Number of taps.
    n : int
        Columns per tap.

    Returns
    -------
    numpy.ndarray
        ``kron(I_L, 1_n)``, shape ``(L n, L)``.
    """
    return np.kron(np.eye(L), np.ones((n, 1)))


def fir_dynamics(Y_x, Y_u, W, A, B, s, L):
    """The FIR dynamics (3.4), homogenised: ``Y_x(1) = s I``, ``Y_x(t+1) = A Y_x(t) + B Y_u(t)``
    for ``t < L`` and the tail ``W = A Y_x(L) + B Y_u(L)`` (``W = s V``).

    Parameters
    ----------
    Y_x : cvxpy expression, shape (n, L n)
        Block row of the state responses.
    Y_u : cvxpy expression, shape (d, L n)
        Block row of the input responses.
    W : cvxpy expression, shape (n, n)
        The (homogenised) tail.
    A, B : cvxpy Parameter or array, shapes (n, n) and (n, d)
        The design model.
    s : cvxpy expression or float
        Homogenisation scalar (1 for unscaled responses).
    L : int
        FIR length.

    Returns
    -------
    list of cvxpy constraints
    """
    n = Y_x.shape[0]
    cons = [Y_x[:, :n] == s * np.eye(n),
            W == A @ Y_x[:, (L - 1) * n:] + B @ Y_u[:, (L - 1) * n:]]
    if L > 1:
        cons.append(Y_x[:, n:] == A @ Y_x[:, :-n] + B @ Y_u[:, :-n])
    return cons


def abs_bound(M):
    """A nonnegative slack ``T >= |M|`` (elementwise) and its two constraints.

    Parameters
    ----------
    M : cvxpy expression
        Any affine expression.

    Returns
    -------
    T : cvxpy Variable, same shape as ``M``
    constraints : list of cvxpy constraints
    """
    T = cp.Variable(M.shape, nonneg=True)
    return T, [T >= M, T >= -M]


def prefix_row_l1(F, Y, L):
    """Running row sums ``c[j, k-1] >= ||F_j Phi[k:1]||_1`` for ``k = 1 .. L``.

    Parameters
    ----------
    F : numpy.ndarray, shape (m, r)
        Polytope rows.
    Y : cvxpy expression, shape (r, L n)
        Block row of responses.
    L : int
        FIR length.

    Returns
    -------
    c : cvxpy Variable, shape (m, L)
    FY : cvxpy expression, shape (m, L n)
        ``F Y``, reused for the ``x0`` term.
    constraints : list of cvxpy constraints
    """
    FY = F @ Y
    T, cons = abs_bound(FY)
    r = T @ block_sums(L, Y.shape[1] // L)          # r[j, t-1] >= ||F_j Phi(t)||_1
    c = cp.Variable(r.shape)
    cons.append(c[:, 0] == r[:, 0])
    if L > 1:
        cons.append(c[:, 1:] == c[:, :-1] + r[:, 1:])
    return c, FY, cons


def polytope_rows(F, Y, x0, rhs, sigma, c_tau, L, start_k):
    """The worst-case polytope constraints of Proposition 2.1 with the tightening of (3.2),
    ``G^tau(Phi; k)_j <= rhs_j``, for ``k = start_k .. L-1`` and, for every ``k >= L`` at
    once, the pair (3.5):

    * ``k = 0`` (inputs only, ``u_0 = Phi_u(1) x0``): ``F_j Phi(1) x0 + c_tau ||F_j Phi(1)||_1``;
    * ``1 <= k < L``: ``F_j Phi(k+1) x0 + sigma ||F_j Phi[k:1]||_1 + c_tau ||F_j Phi[k+1:1]||_1``;
    * ``k >= L``: ``(sigma + c_tau) ||F_j Phi[L:1]||_1`` (an FIR response has ended).

    Parameters
    ----------
    F : numpy.ndarray, shape (m, r)
        Polytope rows (constants of the compiled program).
    Y : cvxpy expression, shape (r, L n)
        Block row of (homogenised) responses.
    x0 : cvxpy Parameter, shape (n,)
        Initial condition.
    rhs : cvxpy expression, shape (m,)
        Right-hand side, e.g. ``b s``.
    sigma : cvxpy Parameter or float
        Coefficient of the disturbance term (``sigma_w``, enlarged as the variant needs).
    c_tau : cvxpy Parameter or float
        Coefficient of the tightening, ``tau/(1-tau) max(sigma_w, ||x0||_inf)`` in (3.2).
    L : int
        FIR length.
    start_k : int
        0 for inputs (constrained from ``k = 0``, errata.md, conventions), 1 for states.

    Returns
    -------
    constraints : list of cvxpy constraints
    tightening_rows : list of (constraint, expression)
        Each constraint that contains ``c_tau``, with the expression ``c_tau`` multiplies in it
        (used for the slope of the optimal value in ``tau``, :mod:`cslqr_lib.sls.loop`).
    """
    m = F.shape[0]
    c, FY, cons = prefix_row_l1(F, Y, L)
    r, n = Y.shape[0], x0.shape[0]
    Yx0 = cp.reshape(cp.reshape(Y, (r * L, n), order="C") @ x0, (r, L), order="C")
    a = F @ Yx0                                    # a[j, t-1] = F_j Phi(t) x0
    rows = []
    tail = (sigma + c_tau) * c[:, L - 1] <= rhs
    rows.append((tail, c[:, L - 1]))
    if L > 1:
        mid = (a[:, 1:] + sigma * c[:, :-1] + c_tau * c[:, 1:]
               <= cp.reshape(rhs, (m, 1), order="F") @ np.ones((1, L - 1)))
        rows.append((mid, c[:, 1:]))
    if start_k == 0:
        rows.append((a[:, 0] + c_tau * c[:, 0] <= rhs, c[:, 0]))
    return cons + [con for con, _ in rows], rows


def _row_l1(Y, n):
    """``r[i] >= ||row i of [Y(1) ... Y(L)]||_1`` (``n`` columns per tap), through a running sum
    over the taps so that every constraint row stays local in time (a single sum over all taps
    would couple every tap of the row in the solver's factorisation)."""
    L = Y.shape[1] // n
    T, cons = abs_bound(Y)
    per_tap = T @ block_sums(L, n)                 # per_tap[i, t-1] >= ||row i of Y(t)||_1
    run = cp.Variable(per_tap.shape)
    cons.append(run[:, 0] == per_tap[:, 0])
    if L > 1:
        cons.append(run[:, 1:] == run[:, :-1] + per_tap[:, 1:])
    return run[:, L - 1], cons


def l1_term(Y_x, Y_u, W, eps_A_inf, eps_B_inf, paper_l1):
    """The L1 robustness term of (3.6) (the L1 half of (3.3) plus the tail).

    Sound (default, errata.md, erratum 1): ``eps_A_inf ||Phi_x||_L1 + eps_B_inf ||Phi_u||_L1 +
    ||V||_inf``. Printed (``paper_l1=True``): ``||[eps_A_inf Phi_x; eps_B_inf Phi_u]||_L1 +
    ||V||_inf``, the larger of the two weighted blocks.

    Parameters
    ----------
    Y_x : cvxpy expression, shape (n, L n)
    Y_u : cvxpy expression, shape (d, L n)
    W : cvxpy expression, shape (n, n)
        Tail.
    eps_A_inf, eps_B_inf : cvxpy Parameter or float
        Infinity-norm error budgets.
    paper_l1 : bool
        Use the printed bound.

    Returns
    -------
    term : cvxpy expression (scalar)
    constraints : list of cvxpy constraints
    """
    n = Y_x.shape[0]
    rx, cons = _row_l1(Y_x, n)
    ru, more = _row_l1(Y_u, n)
    Aw, tail = abs_bound(W)
    cons += more + tail
    rx, ru, lv = cp.max(rx), cp.max(ru), cp.max(cp.sum(Aw, axis=1))
    if paper_l1:
        return cp.maximum(eps_A_inf * rx, eps_B_inf * ru) + lv, cons
    return eps_A_inf * rx + eps_B_inf * ru + lv, cons
