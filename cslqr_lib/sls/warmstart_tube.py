"""The numpy side of the finite-horizon warm start (:mod:`cslqr_lib.sls.warmstart`): the
responses re-derived exactly, the state and input bounds a tube certifies, the tightest tube of
given responses, and the re-check of a design (exact, no tolerance).
"""
import numpy as np


def tube_bounds(phi_x, phi_u, x0, beta):
    """The bounds ``X_t >= ||x_t||_inf`` (t = 0..H) and ``U_t >= ||u_t||_inf`` (t = 0..H-1) of
    the responses under the tube ``beta`` (:mod:`cslqr_lib.sls.warmstart`).

    Parameters
    ----------
    phi_x : numpy.ndarray, shape (H+1, H+1, n, n)
    phi_u : numpy.ndarray, shape (H, H+1, d, n)
    x0 : numpy.ndarray, shape (n,)
    beta : numpy.ndarray, shape (H,)

    Returns
    -------
    X : numpy.ndarray, shape (H+1,)
    U : numpy.ndarray, shape (H,)
    """
    def per_t(blocks):
        a = np.abs(np.einsum("tsij,j->tsi", blocks[:, :1], x0))[:, 0]          # (T, rows)
        s = np.einsum("tsij,s->ti", np.abs(blocks[:, 1:]), beta)              # (T, rows)
        return (a + s).max(axis=1)
    return per_t(phi_x), per_t(phi_u)


def tightest_tube(phi_x, phi_u, x0, sigma_w, eps_A_inf, eps_B_inf):
    """The smallest ``beta`` meeting the tube condition for these responses.

    ``beta_t = sigma_w + eps_A X_{t-1} + eps_B U_{t-1}``, where ``X_{t-1}``, ``U_{t-1}`` use
    ``beta_1, ..., beta_{t-1}`` only (strict causality), so one forward pass is exact.

    Parameters
    ----------
    phi_x : numpy.ndarray, shape (H+1, H+1, n, n)
    phi_u : numpy.ndarray, shape (H, H+1, d, n)
    x0 : numpy.ndarray, shape (n,)
    sigma_w : float
    eps_A_inf, eps_B_inf : float
        Infinity-norm error budgets.

    Returns
    -------
    numpy.ndarray, shape (H,)
        ``beta_1, ..., beta_H``.
    """
    H = phi_u.shape[0]
    beta = np.zeros(H)
    ax = np.abs(np.einsum("tij,j->ti", phi_x[:, 0], x0))            # (H+1, n)
    au = np.abs(np.einsum("tij,j->ti", phi_u[:, 0], x0))            # (H, d)
    rx = np.abs(phi_x[:, 1:]).sum(axis=3)                            # (H+1, H, n): row l1 per block
    ru = np.abs(phi_u[:, 1:]).sum(axis=3)                            # (H, H, d)
    for t in range(1, H + 1):
        X = (ax[t - 1] + rx[t - 1, :t - 1].T @ beta[:t - 1]).max()
        U = (au[t - 1] + ru[t - 1, :t - 1].T @ beta[:t - 1]).max()
        beta[t - 1] = (sigma_w + eps_A_inf * X + eps_B_inf * U) * (1 + 1e-9)   # strict margin
    return beta


def exact_phi_x(A, B, phi_u, H):
    """``Phi_x[t, s]`` from ``Phi_u`` by the recursion ``Phi_x[s, s] = I``,
    ``Phi_x[t+1, s] = A Phi_x[t, s] + B Phi_u[t, s]`` (:mod:`cslqr_lib.sls.warmstart`), exactly.

    Parameters
    ----------
    A, B : numpy.ndarray, shapes (n, n) and (n, d)
    phi_u : numpy.ndarray, shape (H, H+1, d, n)
    H : int

    Returns
    -------
    numpy.ndarray, shape (H+1, H+1, n, n)
    """
    n = A.shape[0]
    phi_x = np.zeros((H + 1, H + 1, n, n))
    for s in range(H + 1):
        phi_x[s, s] = np.eye(n)
        for t in range(s, H):
            phi_x[t + 1, s] = A @ phi_x[t, s] + B @ phi_u[t, s]
    return phi_x


def violations(prob, unc, phi_x, phi_u, beta):
    """How far the tube condition and the robust polytope rows fail at the tube ``beta``
    (:mod:`cslqr_lib.sls.warmstart`), for :func:`certify` and the solver's acceptance check.

    Parameters
    ----------
    prob : ConstrainedLQR
    unc : Uncertainty
    phi_x : numpy.ndarray, shape (H+1, H+1, n, n)
    phi_u : numpy.ndarray, shape (H, H+1, d, n)
    beta : numpy.ndarray, shape (H,)
        ``beta_1, ..., beta_H``.

    Returns
    -------
    list of (str, float, float)
        Per family (``"tube condition"``, ``"robust polytope constraint"`` on the states, on the
        inputs): the largest excess of a left-hand side over its right-hand side, and that
        excess divided by the right-hand side's magnitude (``<= 0``: the family holds).
    """
    H, x0 = phi_u.shape[0], prob.x0
    X, U = tube_bounds(phi_x, phi_u, x0, beta)
    tube = prob.sigma_w + unc.eps_A_inf * X[:H] + unc.eps_B_inf * U
    out = [("tube condition", float(np.max(tube - beta)), float(np.max((tube - beta) / beta)))]
    for F, b, blocks in ((prob.X.F, prob.X.b, phi_x[1:]), (prob.U.F, prob.U.b, phi_u)):
        FB = np.einsum("jr,tsrc->tsjc", F, blocks)
        val = (np.einsum("tjc,c->tj", FB[:, 0], x0)
               + np.einsum("tsj,s->tj", np.abs(FB[:, 1:]).sum(axis=3), beta))
        out.append(("robust polytope constraint", float(np.max(val - b)),
                    float(np.max((val - b) / np.abs(b)))))
    return out


def certify(res):
    """Re-check a design in numpy (exactly: no tolerance).

    Parameters
    ----------
    res : WarmStartResult

    Returns
    -------
    str
        ``""`` when every condition holds, else what fails.
    """
    H = res.H
    for family, excess, _ in violations(res.problem, res.uncertainty, res.phi_x, res.phi_u,
                                         res.beta[1:]):
        if excess > 0:
            return f"{family} fails by {excess:.2e}"
    X, _ = tube_bounds(res.phi_x, res.phi_u, res.problem.x0, res.beta[1:])
    if X[H] > res.terminal_radius:
        return (f"the terminal bound ||x_H||_inf <= {X[H]:.3g} exceeds the terminal radius "
                f"{res.terminal_radius:.3g}")
    return ""
