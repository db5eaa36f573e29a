"""The textbook formulation of the FIR problem (3.6) at fixed ``tau``: the H-infinity constraint as
the Gram-matrix (trace) LMI of Dumitrescu's Theorem 5.8 (as in Appendix G.3 of Dean et al. 2018),
every constraint written out tap by tap, the problem rebuilt on every call.

It shares no code with the synthesis engine (:mod:`cslqr_lib.sls`): it is the independent
reference the tests check the engine against, the baseline of the speed benchmarks
(``benchmarks/synthesis.py``, ``benchmarks/scaling.py``), and what notebook 03 shows the
engine's cutting planes to agree with. Its cost grows with the cube of the LMI's size
``L m + p`` (``m`` the smaller dimension of the map), which is why the engine uses cuts instead.
"""
import warnings

import cvxpy as cp
import numpy as np

from ..errors import InfeasibleError, SolverFailedError
from ..model.systems import Uncertainty


def hinf_lmi(taps_expr, h, m):
    """Constraints meaning ``||sum_t G_t z^-t||_Hinf <= h`` (Dumitrescu, Theorem 5.8).

    With ``H = [G_1 ... G_L]`` of shape ``(p, L m)``: there is a symmetric ``Q`` of shape
    ``(L m, L m)`` with ``[[Q, H^T], [H, h I]] >= 0`` and ``sum_i Q_{i+k, i} = h delta_k I_m``
    (blocks of ``Q``). Exact for FIR maps.

    Parameters
    ----------
    taps_expr : list of cvxpy expressions
        The ``L`` taps ``G_t``, each of shape ``(p, m)``.
    h : cvxpy expression (scalar)
        The bound.
    m : int
        Input dimension of the taps.

    Returns
    -------
    list of cvxpy constraints
    """
    L, p = len(taps_expr), taps_expr[0].shape[0]
    Q = cp.Variable((L * m, L * m), symmetric=True)
    H = cp.hstack(taps_expr)
    cons = [cp.bmat([[Q, H.T], [H, h * np.eye(p)]]) >> 0]
    for k in range(L):
        block = sum(Q[(i + k) * m:(i + k + 1) * m, i * m:(i + 1) * m] for i in range(L - k))
        cons.append(block == (h * np.eye(m) if k == 0 else np.zeros((m, m))))
    return cons


# The reference's own solver chain (it shares nothing with the engine's): Clarabel, Clarabel with
# a stricter stopping rule, SCS at tight tolerances.
REFERENCE_CHAIN = (
    ("CLARABEL", {}),
    ("CLARABEL", dict(max_iter=400, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)),
    ("SCS", dict(eps_abs=1e-9, eps_rel=1e-9, max_iters=100000)),
)
CHECK_TOL = 1e-7     # largest normalised residual of any constraint accepted (residuals below)


class LMIResult(tuple):
    """``(cost, phi_x, phi_u, V)`` with the solve's :attr:`report` (a dict) attached."""

    def __new__(cls, values, report):
        obj = super().__new__(cls, values)
        obj.report = report
        return obj


def residual(constraint):
    """The normalised violation of one cvxpy constraint at its variables' values, in numpy.

    Inequality ``lhs <= rhs``: ``max(lhs - rhs)``; equality: ``max |lhs - rhs|``; semidefinite
    ``M >> 0``: ``-lambda_min((M + M^T)/2)``; each divided by ``max(1, largest entry involved)``.

    Parameters
    ----------
    constraint : cvxpy constraint
        An ``Inequality``, ``Equality``, ``Zero``/``NonPos`` or ``PSD`` constraint.

    Returns
    -------
    float
        ``<= 0`` when the constraint holds exactly.
    """
    if isinstance(constraint, cp.constraints.PSD):
        M = np.asarray(constraint.args[0].value, dtype=float)
        return float(-np.linalg.eigvalsh((M + M.T) / 2).min() / max(1.0, np.abs(M).max()))
    if len(constraint.args) == 2:
        lhs, rhs = (np.asarray(a.value, dtype=float) for a in constraint.args)
    else:                                   # Zero / NonPos: one expression against 0
        lhs, rhs = np.asarray(constraint.args[0].value, dtype=float), np.zeros(1)
    diff, scale = lhs - rhs, max(1.0, np.abs(lhs).max(), np.abs(rhs).max())
    equal = isinstance(constraint, (cp.constraints.Equality, cp.constraints.Zero))
    return float((np.abs(diff).max() if equal else diff.max()) / scale)


def solve_checked(problem, chain=REFERENCE_CHAIN, what="the LMI reference"):
    """Solve ``problem`` and accept an answer by its residuals, not by its status word.

    Each solver of ``chain`` is tried in turn. An ``optimal`` answer whose largest normalised
    :func:`residual` is at most :data:`CHECK_TOL` is returned at once; an ``optimal_inaccurate``
    one that passes the same check is kept and the next solver tried (for an answer with a
    closed gap), and returned if none gives one. A status word alone decides nothing: an
    ``optimal`` point that fails the check is rejected too. Infeasibility is reported only on a
    solver's ``infeasible`` status (a certificate it checked), by the first solver that says so.

    Parameters
    ----------
    problem : cvxpy.Problem
    chain : sequence of (str, dict)
        Solver names and options.
    what : str
        The problem's name, for messages.

    Returns
    -------
    dict
        ``solver``, ``status``, ``residual`` (the largest normalised residual of the answer),
        ``attempts`` (one line per solver tried).

    Raises
    ------
    InfeasibleError
        On an ``infeasible`` status (family ``"LMI reference"``).
    SolverFailedError
        When no answer passes the check.
    """
    attempts, kept = [], None
    for name, opts in chain:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)   # "may be inaccurate": checked below
                problem.solve(solver=name, **opts)
        except cp.error.SolverError as exc:
            attempts.append(f"{name}: {str(exc).splitlines()[0]}")
            continue
        status = problem.status
        if status == cp.INFEASIBLE:
            raise InfeasibleError(f"{what} is infeasible ({name}: {status})",
                                  family="LMI reference",
                                  proof=f"a solver's certificate ({name}: {status})")
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            attempts.append(f"{name}: status {status}")
            continue
        worst = max(residual(c) for c in problem.constraints)
        attempts.append(f"{name}: status {status}, residual {worst:.1e}")
        if worst > CHECK_TOL:
            continue
        report = dict(solver=name, status=status, residual=worst, attempts=list(attempts),
                      values={v.id: v.value for v in problem.variables()})
        if status == cp.OPTIMAL:
            kept = report
            break
        kept = kept or report
    if kept is None:
        raise SolverFailedError(f"no solver returned a point of {what} with residuals below "
                                f"{CHECK_TOL:g}: " + "; ".join(attempts))
    for v in problem.variables():           # the accepted point, if a later solver overwrote it
        v.value = kept["values"][v.id]
    kept["attempts"] = attempts
    return {k: val for k, val in kept.items() if k != "values"}


def _half(M):
    lam, U = np.linalg.eigh((M + M.T) / 2)
    return (U * np.sqrt(np.clip(lam, 0, None))) @ U.T


def synthesize_lmi(prob, L, uncertainty, gamma, tau, paper_l1=False, solver=None,
                   sigma_eta=0.0):
    """Solve (3.6) at fixed ``tau`` with the Gram LMI; ``gamma`` fixed, or free.

    ``gamma=None`` minimises ``J/(1 - gamma)`` over ``gamma`` by the homogenisation
    ``s = 1/(1 - gamma)``, ``Y = s Phi``. Section 5's substitution is applied for
    ``sigma_eta > 0`` (``sigma_w + sigma_eta (||B||_inf + eps_B_inf)``,
    ``b_u - sigma_eta ||F_u||_1``), input constraints are imposed from ``k = 0`` and the
    tightening is ``tau/(1-tau) max(sigma_w, ||x0||_inf)``, as in the engine.

    Parameters
    ----------
    prob : ConstrainedLQR
        Designed on ``prob.system``.
    L : int
        FIR length.
    uncertainty : Uncertainty
        Model-error budget.
    gamma : float or None
        Fixed H-infinity level, or ``None`` for gamma free.
    tau : float
        Fixed L1 level.
    paper_l1 : bool
        Printed stacked L1 bound (errata.md, erratum 1).
    solver : str or None
        One cvxpy solver instead of :data:`REFERENCE_CHAIN`.
    sigma_eta : float
        Excitation of the learning controller.

    Returns
    -------
    LMIResult
        Unpacks as ``cost, phi_x, phi_u, V``; ``.report`` says which solver answered, with which
        status and residual (:func:`solve_checked`).
    cost : float
        ``J`` (H2 norm, not squared) of the returned responses.
    phi_x : numpy.ndarray, shape (L, n, n)
    phi_u : numpy.ndarray, shape (L, d, n)
    V : numpy.ndarray, shape (n, n)

    Raises
    ------
    InfeasibleError
        When a solver proves infeasibility (family ``"LMI reference"``).
    SolverFailedError
        When no solver of the chain returns a point that passes the residual check.
    """
    if not isinstance(uncertainty, Uncertainty):
        raise TypeError(f"uncertainty must be an Uncertainty, got {type(uncertainty).__name__}")
    A, B, n, d = prob.system.A, prob.system.B, prob.n, prob.d
    unc = uncertainty
    sig = prob.sigma_w + sigma_eta * (np.abs(B).sum(axis=1).max() + unc.eps_B_inf)
    b_u = prob.U.b - sigma_eta * np.abs(prob.U.F).sum(axis=1)
    c_tau = tau / (1 - tau) * max(sig, float(np.max(np.abs(prob.x0))))
    s = cp.Variable(nonneg=True) if gamma is None else 1.0 / (1.0 - gamma)
    Px = [cp.Variable((n, n)) for _ in range(L)]
    Pu = [cp.Variable((d, n)) for _ in range(L)]
    V = A @ Px[-1] + B @ Pu[-1]
    cons = [Px[0] == s * np.eye(n)]
    cons += [Px[t + 1] == A @ Px[t] + B @ Pu[t] for t in range(L - 1)]
    if gamma is None:
        cons.append(s >= 1)
    nu = cp.Variable(nonneg=True)
    cons.append(cp.sigma_max(V) <= nu)
    h = ((s - 1 if gamma is None else gamma * s) - nu) / np.sqrt(2)
    cons += hinf_lmi([cp.vstack([unc.eps_A_2 * Px[t], unc.eps_B_2 * Pu[t]]) for t in range(L)],
                     h, n)
    l1x = cp.max(sum(cp.sum(cp.abs(P), axis=1) for P in Px))
    l1u = cp.max(sum(cp.sum(cp.abs(P), axis=1) for P in Pu))
    lv = cp.max(cp.sum(cp.abs(V), axis=1))
    if paper_l1:
        cons.append(cp.maximum(unc.eps_A_inf * l1x, unc.eps_B_inf * l1u) + lv <= tau * s)
    else:
        cons.append(unc.eps_A_inf * l1x + unc.eps_B_inf * l1u + lv <= tau * s)
    for P, F, b, k0 in ((Px, prob.X.F, prob.X.b, 1), (Pu, prob.U.F, b_u, 0)):
        rows = [cp.sum(cp.abs(F @ P[t]), axis=1) for t in range(L)]     # ||F_j Phi(t)||_1
        for k in range(k0, L + 1):
            x0_term = F @ P[k] @ prob.x0 if k < L else 0
            noise = sum(rows[:k]) if k > 0 else 0
            tight = sum(rows[:min(k + 1, L)])
            cons.append(x0_term + sig * noise + c_tau * tight <= b * s)
    Qh, Rh = _half(prob.Q), _half(prob.R)
    J = cp.norm(cp.hstack([cp.vec(Qh @ P, order="F") for P in Px]
                          + [cp.vec(Rh @ P, order="F") for P in Pu]))
    problem = cp.Problem(cp.Minimize(J), cons)
    report = solve_checked(problem, chain=REFERENCE_CHAIN if solver is None else ((solver, {}),),
                           what=f"the LMI formulation of (3.6) at gamma = {gamma}, tau = {tau:g}")
    sv = float(s.value) if gamma is None else s
    phi_x = np.array([P.value for P in Px]) / sv
    phi_u = np.array([P.value for P in Pu]) / sv
    return LMIResult((float(J.value) / sv, phi_x, phi_u, np.asarray(V.value) / sv), report)


def smallest_gamma(prob, uncertainty, L, solver=None):
    """The smallest H-infinity term of (3.6) over all FIR responses of length ``L``.

    ``sqrt2 ||[eA2 Phi_x; eB2 Phi_u]||_Hinf + ||V||_2`` under the dynamics (3.4) only, by the
    Gram-matrix LMI of Dumitrescu's Theorem 5.8 (:func:`hinf_lmi`).
    (3.6) needs ``gamma`` above it, so a value ``>= 1`` proves (3.6) infeasible whatever the
    polytopes and L1 bound.

    Parameters
    ----------
    prob : ConstrainedLQR
        Only its system is used.
    uncertainty : Uncertainty
    L : int
    solver : str or None
        One cvxpy solver instead of the reference's chain (the answer is accepted by its
        residuals, :func:`solve_checked`; ``SolverFailedError`` if none
        passes).

    Returns
    -------
    float
    """
    A, B, n, d = prob.system.A, prob.system.B, prob.n, prob.d
    u = uncertainty
    Px = [cp.Variable((n, n)) for _ in range(L)]
    Pu = [cp.Variable((d, n)) for _ in range(L)]
    V = A @ Px[-1] + B @ Pu[-1]
    h, nu = cp.Variable(nonneg=True), cp.Variable(nonneg=True)
    cons = [Px[0] == np.eye(n), cp.sigma_max(V) <= nu]
    cons += [Px[t + 1] == A @ Px[t] + B @ Pu[t] for t in range(L - 1)]
    cons += hinf_lmi([cp.vstack([u.eps_A_2 * Px[t], u.eps_B_2 * Pu[t]]) for t in range(L)], h, n)
    problem = cp.Problem(cp.Minimize(np.sqrt(2) * h + nu), cons)
    solve_checked(problem, REFERENCE_CHAIN if solver is None else ((solver, {}),),
                  what="the smallest-gamma SDP")
    return float(np.sqrt(2) * h.value + nu.value)


def hinf_norm_lmi(G, solver=None):
    """``||sum_t G_t z^-t||_Hinf`` of fixed FIR taps by the Gram LMI (:func:`hinf_lmi`): the
    smallest ``h`` it admits, accepted by its residuals (:func:`solve_checked`).

    Parameters
    ----------
    G : numpy.ndarray, shape (L, p, m)
        The taps.
    solver : str or None
        One cvxpy solver instead of :data:`REFERENCE_CHAIN`.

    Returns
    -------
    float
    """
    G = np.asarray(G, dtype=float)
    h = cp.Variable(nonneg=True)
    sdp = cp.Problem(cp.Minimize(h), hinf_lmi([cp.Constant(g) for g in G], h, G.shape[2]))
    solve_checked(sdp, REFERENCE_CHAIN if solver is None else ((solver, {}),),
                  what="the H-infinity SDP")
    return float(h.value)
