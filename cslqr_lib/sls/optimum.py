r"""The constrained infinite-horizon optimum :math:`J_\star` of Proposition 2.1, bracketed by two
convex programs that meet as the horizon grows.

Proposition 2.1 minimises
:math:`J = \left\lVert\begin{bmatrix}Q^{1/2}\mathbf\Phi_x\\ R^{1/2}\mathbf\Phi_u\end{bmatrix}\right\rVert_{\mathcal H_2}`
over *all* stable responses with :math:`\Phi_x(1) = I`,
:math:`\Phi_x(t+1) = A\Phi_x(t) + B\Phi_u(t)` and, for every :math:`k` and row :math:`j`,
:math:`G(\mathbf\Phi; k)_j = F_j\Phi(k+1)x_0 + \sigma_w\lVert F_j\Phi[k:1]\rVert_1 \le b_j`. The
exact FIR problem (:math:`\Phi(L+1) = 0`) is an *inner* approximation: it needs the response to
reach zero in :math:`L` steps, which on weakly controllable plants costs much more than the
optimum, or is infeasible, at every :math:`L` a notebook can afford. Here both ends are computed,
on the first :math:`L` taps and their remainder :math:`V = \Phi_x(L+1)` (the tail of (3.4)):

* **Lower bound** (a relaxation). Keep the rows of :math:`G` with :math:`k < L` (they involve
  taps :math:`1..L` only) and the limit :math:`\sigma_w\lVert F_j\Phi[L:1]\rVert_1 \le b_j` of the
  rows :math:`k \to \infty` (:math:`\Phi(k+1)x_0 \to 0` and the sums only grow), and charge the
  tail at least its unconstrained cost :math:`\operatorname{tr}(V^\top P V)` (:math:`P` the
  stabilising solution of the DARE: every column of the tail is a trajectory from a column of
  :math:`V`). Every response feasible for Proposition 2.1 gives a point of this program with no
  larger cost, so its optimum :math:`J_{lo}(L) \le J_\star`; it is nondecreasing in :math:`L`
  (Bellman: :math:`\operatorname{tr}(V_L^\top P V_L) \le` tap :math:`L+1`'s cost
  :math:`+\operatorname{tr}(V_{L+1}^\top P V_{L+1})`).
* **Upper bound** (a controller). The same program with the LQR tail made explicit:
  :math:`\Phi_x(L+1+s) = A_K^s V`, :math:`\Phi_u(L+1+s) = K A_K^s V` (:math:`u = Kx` the LQR gain,
  :math:`A_K = A + BK`), whose cost is exactly :math:`\operatorname{tr}(V^\top P V)`; the rows
  :math:`k \ge L` then read
  :math:`F_j C A_K^s V x_0 + \sigma_w\big(\lVert F_j\Phi[L:1]\rVert_1 + \sum_{r<s}\lVert F_j C A_K^r V\rVert_1\big)`
  (:math:`C = I` for states, :math:`K` for inputs), which is at most
  :math:`\alpha_j\lVert V x_0\rVert_\infty + \sigma_w\big(\lVert F_j\Phi[L:1]\rVert_1 + \beta_j\lVert V\rVert_\infty\big)`
  with :math:`\alpha_j = \sup_s\lVert F_j C A_K^s\rVert_1` and
  :math:`\beta_j = \sum_s\lVert F_j C A_K^s\rVert_1` (using
  :math:`\lVert r^\top M\rVert_1 \le \lVert r\rVert_1\lVert M\rVert_\infty`; both computed with a
  certified geometric tail). A feasible point is a stable response of the plant that meets every
  constraint at every time, so its cost :math:`J_{hi}(L) \ge J_\star`; it is re-derived in numpy
  from :math:`\Phi_v = \Phi_u - K\Phi_x` by the stable recursion
  :math:`\Phi_x(t+1) = A_K\Phi_x(t) + B\Phi_v(t)` (an exact response whatever the solver's
  accuracy, also for unstable :math:`A`) and every row is re-checked.

As :math:`L` grows the optimum's remainder :math:`V` vanishes and the two programs coincide, so
:math:`J_{lo}(L) \le J_\star \le J_{hi}(L)` closes; :func:`constrained_optimum` doubles :math:`L`
until the relative gap is below ``rtol``. The lower end is a solver's optimal value
(interior-point accuracy about :math:`10^{-8}` relative, far inside any ``rtol`` used here).
"""
import math
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np
from scipy.linalg import solve_discrete_are

from ..errors import InfeasibleError, SolverFailedError
from ..model.problem import ConstrainedLQR, sqrt_psd
from ..validation import MAX_FIR_LENGTH, as_positive_int, as_real, check_type
from . import constraints as cons
from . import program_rows
from .compiled import cached
from .solver import ProvenInfeasible, solve

#: Relative margin on ``b`` seen by the solver in the upper-bound program (its point must meet
#: the exact rows when re-checked in numpy).
MARGIN = 1e-6
#: Normalised tolerance of the numpy re-check of the upper bound's point.
CHECK_TOL = 1e-8
#: Relative gap at which :func:`constrained_optimum` stops.
RTOL = 1e-3


@dataclass
class ConstrainedOptimum:
    r"""A certified bracket :math:`J_{lo} \le J_\star \le J_{hi}` (``lower``, ``upper``) of the
    constrained optimum of Proposition 2.1 (module docstring).

    Attributes
    ----------
    lower : float
        :math:`J_{lo}(L)`, the relaxation's optimum (:math:`\le J_\star`).
    upper : float
        :math:`J_{hi}(L)`, the cost of a response meeting every constraint at every time
        (:math:`\ge J_\star`); ``inf`` when none was found at this :math:`L`.
    L : int
        The horizon of the last bracket.
    history : list of (int, float, float)
        ``(L, lower, upper)`` for every horizon tried.
    phi_x : numpy.ndarray, shape (L, n, n)
        First taps of the upper bound's response (``None`` without one).
    phi_u : numpy.ndarray, shape (L, d, n)
    V : numpy.ndarray, shape (n, n)
        Its remainder :math:`V = \Phi_x(L+1)`, continued by the LQR tail.
    """

    lower: float
    upper: float
    L: int
    history: list = field(default_factory=list)
    phi_x: np.ndarray = None
    phi_u: np.ndarray = None
    V: np.ndarray = None

    @property
    def gap(self):
        r""":math:`J_{hi}/J_{lo} - 1` (``inf`` without an upper bound)."""
        return self.upper / self.lower - 1.0 if self.lower > 0 else math.inf

    @property
    def value(self):
        r"""The certified lower end :math:`J_{lo}`, the number to divide by: no controller that
        meets the constraints costs less, and :math:`J_\star` is at most :math:`1 + \text{gap}`
        times it."""
        return self.lower


def lqr_tail(A, B, Q, R):
    """``(K, P)``: the LQR gain in the convention ``u = K x`` and the stabilising DARE solution.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
    B : numpy.ndarray, shape (n, d)
    Q : numpy.ndarray, shape (n, n)
    R : numpy.ndarray, shape (d, d)

    Returns
    -------
    K : numpy.ndarray, shape (d, n)
    P : numpy.ndarray, shape (n, n)
    """
    P = solve_discrete_are(A, B, Q, R)
    K = -np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return K, P


def tail_coefficients(F, C, A_K, max_steps=100000):
    """``alpha_j >= sup_s ||F_j C A_K^s||_1`` and ``beta_j >= sum_s ||F_j C A_K^s||_1``.

    Summed until ``a = ||A_K^N||_inf <= 1/2``; then every later block is at most ``a^m`` times
    one of the first ``N`` terms, so ``beta <= sum_{s<N} / (1 - a)`` and ``alpha <= max_{s<N}``.

    Parameters
    ----------
    F : numpy.ndarray, shape (m, r)
    C : numpy.ndarray, shape (r, n)
    A_K : numpy.ndarray, shape (n, n)
        A stable matrix.
    max_steps : int

    Returns
    -------
    alpha, beta : numpy.ndarray, shape (m,)

    Raises
    ------
    SolverFailedError
        When ``A_K^N`` has not contracted after ``max_steps`` (``A_K`` not stable enough).
    """
    M, Ak = F @ C, np.eye(A_K.shape[0])
    total, top = np.zeros(F.shape[0]), np.zeros(F.shape[0])
    for _ in range(max_steps):
        r = np.abs(M @ Ak).sum(axis=1)
        total, top = total + r, np.maximum(top, r)
        Ak = Ak @ A_K
        a = np.linalg.norm(Ak, np.inf)
        if a <= 0.5:
            return top, total / (1.0 - a)
    raise SolverFailedError(f"the LQR closed loop A + B K did not contract in {max_steps} steps "
                            f"(||A_K^N||_inf = {a:.3g}); J_star's tail bound needs a stable A_K")


class _Program:
    """The lower- and upper-bound programs at one horizon (one compiled cvxpy problem; the
    upper bound's tail coefficients are Parameters, zero for the lower bound)."""

    def __init__(self, prob, L):
        n, d = prob.n, prob.d
        A, B = prob.system.A, prob.system.B
        self.K, self.P = lqr_tail(A, B, prob.Q, prob.R)
        self.A_K = A + B @ self.K
        self.prob, self.L = prob, L
        Yx, Yu = cp.Variable((n, L * n)), cp.Variable((d, L * n))
        W = cp.Variable((n, n))
        self.x0 = cp.Parameter(n)
        self.b = {k: cp.Parameter(P.n_rows) for k, P in (("x", prob.X), ("u", prob.U))}
        self.alpha = {k: cp.Parameter(P.n_rows, nonneg=True) for k, P in (("x", prob.X),
                                                                           ("u", prob.U))}
        self.sbeta = {k: cp.Parameter(P.n_rows, nonneg=True) for k, P in (("x", prob.X),
                                                                           ("u", prob.U))}
        nu, nu0 = cp.Variable(nonneg=True), cp.Variable(nonneg=True)
        Aw, c = program_rows.abs_bound(W)
        c += program_rows.fir_dynamics(Yx, Yu, W, A, B, 1.0, L)
        c += [cp.sum(Aw, axis=1) <= nu, cp.abs(W @ self.x0) <= nu0]
        # sigma and the (zero) tightening enter as Parameters, as in the engine's program: with
        # constants in their place Clarabel's iterations were 5x slower (6 states, L = 30).
        sigma = cp.Parameter(nonneg=True, value=float(prob.sigma_w))
        zero = cp.Parameter(nonneg=True, value=0.0)
        for key, Y, P, k0 in (("x", Yx, prob.X, 1), ("u", Yu, prob.U, 0)):
            more, t_rows = program_rows.polytope_rows(P.F, Y, self.x0, self.b[key], sigma, zero,
                                                      L, k0)
            c += more
            c_end = t_rows[0][1]             # polytope_rows lists the k >= L pair first
            c.append(sigma * c_end + self.alpha[key] * nu0 + self.sbeta[key] * nu <= self.b[key])
        Qh, Rh, Ph = sqrt_psd(prob.Q), sqrt_psd(prob.R), sqrt_psd(self.P)
        cost = cp.norm(cp.hstack([cp.vec(M, order="F") for M in (Qh @ Yx, Rh @ Yu, Ph @ W)]), 2)
        self.problem = cp.Problem(cp.Minimize(cost), c)
        self.var = dict(Y_x=Yx, Y_u=Yu, W=W)
        coef = {"x": np.eye(n), "u": self.K}
        self.tail = {k: tail_coefficients(P.F, coef[k], self.A_K)
                     for k, P in (("x", prob.X), ("u", prob.U))}

    def lower(self, x0):
        """``J_lo(L)`` from ``x0`` (``ProvenInfeasible``: Proposition 2.1 is infeasible)."""
        self._load(x0, upper=False)
        solve(self.problem)
        return float(self.problem.value)

    def upper(self, x0):
        """``(J_hi(L), phi_x, phi_u, V)`` from ``x0``, re-derived and re-checked in numpy, or
        ``(inf, None, None, None)`` when the upper program has no certified point."""
        self._load(x0, upper=True)
        found = {}

        def accept():
            found["point"] = self._exact_point(x0)
            return "" if found["point"] is not None else "fails the numpy re-check"
        try:
            solve(self.problem, accept=accept)
        except (ProvenInfeasible, SolverFailedError):
            return math.inf, None, None, None
        return found["point"]

    def _load(self, x0, upper):
        self.x0.value = np.asarray(x0, float)
        for key, P in (("x", self.prob.X), ("u", self.prob.U)):
            alpha, beta = self.tail[key]
            self.b[key].value = P.b * ((1 - MARGIN) if upper else 1.0)
            self.alpha[key].value = alpha if upper else np.zeros_like(alpha)
            self.sbeta[key].value = self.prob.sigma_w * beta if upper else np.zeros_like(beta)

    def _exact_point(self, x0):
        """The solver's point as an exact response (stable recursion on ``Phi_v``), its exact
        cost, or None when a row fails the re-check."""
        prob, n, d, L = self.prob, self.prob.n, self.prob.d, self.L
        phi_x_s = self.var["Y_x"].value.reshape(n, L, n).transpose(1, 0, 2)
        phi_u_s = self.var["Y_u"].value.reshape(d, L, n).transpose(1, 0, 2)
        phi_v = phi_u_s - np.einsum("dn,tnm->tdm", self.K, phi_x_s)
        phi_x, phi_u = np.empty((L, n, n)), np.empty((L, d, n))
        x = np.eye(n)
        for t in range(L):
            phi_x[t], phi_u[t] = x, self.K @ x + phi_v[t]
            x = self.A_K @ x + prob.system.B @ phi_v[t]
        V = x
        for key, P, taps, k0 in (("x", prob.X, phi_x, 1), ("u", prob.U, phi_u, 0)):
            alpha, beta = self.tail[key]
            vals = cons.worst_case_values(P.F, taps, x0, prob.sigma_w, 0.0, k0)
            vals[-1] += alpha * np.abs(V @ x0).max() + prob.sigma_w * beta * np.abs(V).sum(1).max()
            if np.max((vals - P.b) / np.maximum(1.0, np.abs(P.b))) > CHECK_TOL:
                return None
        Qh, Rh, Ph = sqrt_psd(prob.Q), sqrt_psd(prob.R), sqrt_psd(self.P)
        J = math.sqrt(np.sum((Qh @ phi_x) ** 2) + np.sum((Rh @ phi_u) ** 2) + np.sum((Ph @ V) ** 2))
        return J, phi_x, phi_u, V


def _program(prob, L):
    """The :class:`_Program` of ``prob`` at ``L``, in the engine's per-thread cache
    (:mod:`.compiled`) on everything but ``x0`` (a Parameter), so that the safe learning loop's
    ``J_star`` from each episode's start re-solves without recompiling; at most 16 kept, since
    the key holds the plant's data."""
    data = (prob.system.A, prob.system.B, prob.Q, prob.R, prob.X.F, prob.X.b, prob.U.F, prob.U.b)
    key = ("optimum", L, float(prob.sigma_w)) + tuple(
        (M.shape, np.asarray(M, float).tobytes()) for M in data)
    return cached(key, lambda: _Program(prob, L), limit=16)


def constrained_optimum(prob, L=30, rtol=RTOL, L_max=480):
    r"""Bracket :math:`J_\star` of Proposition 2.1 on ``prob.system`` from ``prob.x0`` (module
    docstring): :math:`J_{lo}(L) \le J_\star \le J_{hi}(L)`, doubling :math:`L` until
    :math:`J_{hi}/J_{lo} - 1 \le` ``rtol``.

    Parameters
    ----------
    prob : ConstrainedLQR
        The problem; ``prob.system`` is the plant whose optimum is wanted (the true system).
    L : int
        First horizon.
    rtol : float in (0, 1)
        Relative gap at which to stop.
    L_max : int
        Largest horizon tried; the bracket reached there is returned with its gap.

    Returns
    -------
    ConstrainedOptimum

    Raises
    ------
    TypeError, ValueError
        For bad arguments.
    InfeasibleError
        When the relaxation is proven infeasible: then Proposition 2.1 has no solution at all.
    SolverFailedError
        When no solver returns the relaxation's optimum.
    """
    check_type(prob, "prob", ConstrainedLQR)
    L = as_positive_int(L, "L", MAX_FIR_LENGTH)
    L_max = as_positive_int(L_max, "L_max", MAX_FIR_LENGTH)
    rtol = as_real(rtol, "rtol", 0.0, 1.0, low_open=True, high_open=True,
                   hint="a relative gap such as 1e-3")
    history, best = [], None
    while True:
        pg = _program(prob, L)
        try:
            lo = pg.lower(prob.x0)
        except ProvenInfeasible as exc:
            raise InfeasibleError(
                f"Proposition 2.1 is infeasible from x0 = {prob.x0}: even the relaxation that "
                f"keeps the constraints of the first {L} steps only has no solution",
                family="state/input polytope G_x, G_u (infinite horizon)",
                proof=exc.proof) from None
        hi, phi_x, phi_u, V = pg.upper(prob.x0)
        history.append((L, lo, hi))
        if best is None or hi <= best[1]:
            best = (L, hi, phi_x, phi_u, V)
        lower = max(h[1] for h in history)            # nondecreasing in L up to solver accuracy
        if best[1] <= lower * (1 + rtol) or 2 * L > L_max:
            return ConstrainedOptimum(lower=lower, upper=best[1], L=L, history=history,
                                      phi_x=best[2], phi_u=best[3], V=best[4])
        L *= 2


__all__ = ["ConstrainedOptimum", "constrained_optimum", "lqr_tail", "tail_coefficients"]
