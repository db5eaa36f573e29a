"""Controller synthesis: Proposition 2.1 (nominal), the robust FIR problem (3.6) at fixed or
optimised ``(gamma, tau)`` (the outer minimisation (4.1)), and the learning controller of
Section 5. Entry point :func:`synthesize`.

How (3.6) is solved (details in the modules named):

* ``gamma`` needs no search: with ``s = 1/(1 - gamma)`` and ``Y = s Phi`` the problem at fixed
  ``tau`` is one convex program whose optimum is ``min_gamma J/(1 - gamma)``
  (:mod:`cslqr_lib.sls.program`);
* the H-infinity norm is held by second-order-cone cuts at the worst frequencies and certified
  by a branch and bound over frequency (:func:`cslqr_lib.sls.norms.hinf_bounds`,
  :mod:`cslqr_lib.sls.cuts`, :mod:`cslqr_lib.sls.loop`); the
  cuts found at one ``tau`` are kept for the next;
* ``tau`` is searched on a lower model built from the evaluated values and the slopes the
  duals give, where the values do not contradict them (:mod:`cslqr_lib.sls.search`,
  :mod:`cslqr_lib.sls.tau_model`), with loose solves (every point still certified) and one
  tight solve at the chosen ``tau``; the result is never worse than any ``tau`` evaluated.
"""
import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import InfeasibleError, SolverFailedError
from ..model.problem import ConstrainedLQR, sqrt_psd
from ..model.systems import Uncertainty
from ..validation import (MAX_FIR_LENGTH, as_bool, as_nonneg, as_positive_int, as_solver,
                          as_unit_interval, check_type)
from . import constraints as cons
from . import diagnose, loop
from .diagnose import smallest_tau
from .program import Numbers, Structure, get_program
from .result_base import ResultBase
from .search import TauSearch, relaxed
from .substitution import as_excitation, input_reduction, noise_increase
from .solver import SOLVER_CHAIN, ProvenInfeasible

GAP_WARN = 1e-3       # warn when the optimised bound is this far above its lower bound
FINAL_RTOL = 1e-4     # relative tolerance of the solve at the chosen tau (those inside the
                      # search: SEARCH_RTOL, RELAX_RTOL of cslqr_lib.sls.search)


@dataclass(repr=False)                  # the short repr, summary() and controller(): ResultBase
class SynthesisResult(ResultBase):
    """A synthesised controller and its certificates.

    Attributes
    ----------
    problem : ConstrainedLQR
        The problem designed on.
    L : int
        FIR length.
    phi_x : numpy.ndarray, shape (L, n, n)
        ``phi_x[0] = Phi_x(1) = I``.
    phi_u : numpy.ndarray, shape (L, d, n)
    V : numpy.ndarray, shape (n, n)
        Tail ``A Phi_x(L) + B Phi_u(L)`` (3.4); zero for the nominal problem.
    gamma, tau : float
        The values used (given, or optimised; an optimised gamma is the certified
        ``sqrt2 ||[eps_A_2 Phi_x; eps_B_2 Phi_u]||_Hinf + ||V||_2``).
    cost : float
        ``J`` on the design model, the H2 norm (not squared) of ``[Q^1/2 Phi_x; R^1/2 Phi_u]``.
    bound : float
        ``cost / (1 - gamma)``, the objective of (3.2), a bound on the true cost (3.1).
    l1 : float
        The L1 robustness term actually achieved (``<= tau``).
    uncertainty : Uncertainty or None
        The model-error budget designed against (``None`` for the nominal problem).
    sigma_eta : float or numpy.ndarray, shape (d,)
        Excitation of the learning controller (Section 5), 0 otherwise; a vector when the
        bounds differ per input.
    paper_l1 : bool
        Whether the printed L1 bound was used (errata.md, erratum 1).
    n_solves : int
        Conic solves used.
    sigma_w_eff : float
        The disturbance bound used, ``sigma_w + sigma_eta (||B_hat||_inf + eps_B_inf)``
        (per input: ``sigma_w + ||B_hat diag(sigma_eta)||_inf + eps_B_inf max sigma_eta``).
    lower : float
        A lower bound on the optimum at the chosen ``tau`` (the cut relaxation).
    info : dict
        Diagnostics: ``tau_evaluations`` (list of ``(tau, value)``), ``tau_min``,
        ``tau_search`` (how the search over ``tau`` ended and what that guarantees:
        :func:`cslqr_lib.sls.search.minimise_over_tau`), ``relative_gap``, ``hinf`` (certified
        norm), ``hinf_method``.
    """

    problem: ConstrainedLQR
    L: int
    phi_x: np.ndarray
    phi_u: np.ndarray
    V: np.ndarray
    gamma: float
    tau: float
    cost: float
    bound: float
    l1: float = 0.0
    uncertainty: Uncertainty = None
    sigma_eta: float = 0.0
    paper_l1: bool = False
    n_solves: int = 0
    sigma_w_eff: float = 0.0
    lower: float = math.nan
    info: dict = field(default_factory=dict)


class Design:
    """The data of one synthesis problem and the compiled program that solves it.

    Section 5's learning controller replaces ``sigma_w`` by
    ``sigma_w + sigma_eta (||B_hat||_inf + eps_B_inf)`` (the footnote's bound on
    ``||B_star||_inf``) and ``b_u`` by ``b_u - sigma_eta ||F_u||_1``.

    Parameters
    ----------
    prob : ConstrainedLQR
        Designed on ``prob.system``.
    L : int
        FIR length.
    unc : Uncertainty or None
        ``None`` for the nominal problem (Proposition 2.1, ``V = 0``).
    sigma_eta : float or numpy.ndarray, shape (d,)
        Excitation bound (one per input for a vector).
    paper_l1 : bool
        Printed L1 bound.
    tail : bool
        ``V`` free (the FIR problem (3.6)) or zero (exact FIR problems such as (4.2)).
    chain : sequence of (solver, options) or None
        Solver chain.

    Raises
    ------
    InfeasibleError
        When ``sigma_eta`` uses all of the input budget.
    """

    def __init__(self, prob, L, unc, sigma_eta=0.0, paper_l1=False, tail=True, chain=None):
        self.prob, self.L, self.unc, self.paper_l1, self.chain = prob, L, unc, paper_l1, chain
        self.sigma_eta = sigma_eta
        eB = unc.eps_B_inf if unc is not None else 0.0
        # Section 5's substitution, per input for a vector sigma_eta (sls/substitution.py)
        self.sigma_w = prob.sigma_w + noise_increase(prob.system.B, eB, sigma_eta)
        self.b_u = prob.U.b - input_reduction(prob.U.F, sigma_eta)
        if np.any(self.b_u <= 0):
            j = int(np.argmin(self.b_u))
            raise InfeasibleError(
                f"input polytope: sigma_eta = {np.round(sigma_eta, 6)} uses all of the input "
                f"budget (b_u[{j}] - (|F_u| sigma_eta)[{j}] = {self.b_u[j]:.3g} <= 0); reduce "
                "sigma_eta",
                family="input polytope G_u (excitation)",
                proof="arithmetic: the tightened input bound is not positive")
        self.m0 = max(self.sigma_w, float(np.max(np.abs(prob.x0))))
        robust = unc is not None
        self.structure = Structure(prob.n, prob.d, L, prob.X.n_rows, prob.U.n_rows,
                                   tail=tail and robust, robust=robust, paper_l1=paper_l1)
        self.program = get_program(self.structure, prob.X.F, prob.U.F)
        self.Q_half, self.R_half = sqrt_psd(prob.Q), sqrt_psd(prob.R)

    def numbers(self, tau=0.0, level=None):
        """The :class:`Numbers` of (3.6) at ``tau`` (the tightening ``tau/(1-tau) m0``) and the
        H-infinity level (``None``: gamma free).

        Parameters
        ----------
        tau : float
        level : float or None

        Returns
        -------
        Numbers
        """
        u = self.unc
        eps = None if u is None else (u.eps_A_2, u.eps_B_2, u.eps_A_inf, u.eps_B_inf)
        return Numbers(A=self.prob.system.A, B=self.prob.system.B, Q_half=self.Q_half,
                       R_half=self.R_half, x0=self.prob.x0, b_x=self.prob.X.b, b_u=self.b_u,
                       sigma=self.sigma_w, c_tau=tau / (1 - tau) * self.m0,
                       c_tau_rate=self.m0 / (1 - tau) ** 2, eps=eps, tau=tau, level=level)

    def relaxation(self, a, b, gamma=None):
        """The numbers of the relaxation ``R(a, b)`` of (3.6) over ``tau in [a, b]``: the L1
        level ``b`` with the tightening of ``a`` (:func:`cslqr_lib.sls.search.locate_window`).

        Parameters
        ----------
        a, b : float
            ``tau_min <= a < b <= 1``.
        gamma : float or None
            Fixed H-infinity level, or ``None``.

        Returns
        -------
        Numbers
        """
        return relaxed(self.numbers(a, gamma), b)

    def nominal(self):
        """The same design without model error (Proposition 2.1 on ``prob.system``, ``V = 0``):
        the first suspect when the robust one is infeasible (:mod:`cslqr_lib.sls.diagnose`).

        Returns
        -------
        Design
        """
        return Design(self.prob, self.L, None, self.sigma_eta, chain=self.chain)

    def solve(self, numbers, **kw):
        """:func:`cslqr_lib.sls.loop.solve` on this design's program with this chain.

        Parameters
        ----------
        numbers : Numbers
            From :meth:`numbers` (possibly modified by a variant).
        **kw
            Passed to :func:`cslqr_lib.sls.loop.solve` (``rtol``, ``slope``, ``check``, ...).

        Returns
        -------
        cslqr_lib.sls.loop.Point
        """
        return loop.solve(self.program, numbers, chain=self.chain, **kw)

    def result(self, pt, tau, gamma, n_solves, info=None):
        """The :class:`SynthesisResult` of a certified point.

        Parameters
        ----------
        pt : cslqr_lib.sls.loop.Point
            The certified point.
        tau : float
            The L1 level used.
        gamma : float or None
            The fixed H-infinity level, or ``None`` (then the certified ``pt.gamma``).
        n_solves : int
            Conic solves spent.
        info : dict or None
            Extra diagnostics.

        Returns
        -------
        SynthesisResult
        """
        u = self.unc
        g = pt.gamma if (gamma is None and u is not None) else (gamma or 0.0)
        l1 = (cons.l1_robustness(pt.phi_x, pt.phi_u, pt.V, u.eps_A_inf, u.eps_B_inf, self.paper_l1)
              if u is not None else 0.0)
        lower = pt.lower if gamma is None else pt.lower / (1 - g)
        return SynthesisResult(problem=self.prob, L=self.L, phi_x=pt.phi_x, phi_u=pt.phi_u,
                               V=pt.V, gamma=float(g), tau=float(tau), cost=pt.cost,
                               bound=pt.cost / (1 - g), l1=l1, uncertainty=u,
                               sigma_eta=self.sigma_eta, paper_l1=self.paper_l1,
                               n_solves=n_solves, sigma_w_eff=self.sigma_w, lower=lower,
                               info=dict({"hinf": pt.hinf, "hinf_method": "cuts"}, **(info or {})))


#: The solvers ``synthesize(solver=...)`` accepts: those with an interface that adds the
#: H-infinity cuts (:mod:`cslqr_lib.sls.cutsolvers`), i.e. the solvers of the fallback chain.
SOLVERS = tuple(dict.fromkeys(name for name, _ in SOLVER_CHAIN))


def _validate_args(prob, L, uncertainty, gamma, tau, sigma_eta, paper_l1, solver):
    check_type(prob, "prob", ConstrainedLQR)
    L = as_positive_int(L, "L", MAX_FIR_LENGTH)
    check_type(uncertainty, "uncertainty", Uncertainty, allow_none=True)
    if uncertainty is None and (gamma is not None or tau is not None):
        raise ValueError("gamma and tau belong to the robust problem (3.6): pass uncertainty= too")
    gamma = None if gamma is None else as_unit_interval(gamma, "gamma")
    tau = None if tau is None else as_unit_interval(tau, "tau")
    sigma_eta = as_excitation(sigma_eta, prob.d)
    return (L, gamma, tau, sigma_eta, as_bool(paper_l1, "paper_l1"),
            as_solver(solver, "solver", SOLVERS))


def synthesize(prob, L, uncertainty=None, gamma=None, tau=None, sigma_eta=0.0,
               paper_l1=False, solver=None):
    """Synthesise a constraint-satisfying controller.

    * ``uncertainty=None``: Proposition 2.1 on ``prob.system`` as an exact FIR problem of
      length ``L`` (tail ``V = 0``: an inner approximation; Figure 2c's ``Phi*``, (4.2)).
    * With ``uncertainty``: the robust FIR problem (3.6) with tail ``V``; ``gamma`` and ``tau``
      fixed when given, otherwise ``min J/(1-gamma)`` over both, (4.1) (module docstring). A
      zero budget gives (3.6) at ``eps = 0``, its limit as ``eps -> 0``: ``V`` stays free, paid
      for by ``||V||_2 <= gamma``, ``||V||_inf <= tau`` and the tightening (the true loop is
      ``Phi (I + z^-L V)^-1``, proof of Proposition A.3), often far cheaper than ``V = 0``.
    * ``sigma_eta > 0``: the learning controller of Section 5 (``sigma_w`` and ``b_u`` replaced
      as stated there, :class:`Design`); the controller is ``u = K x + eta``.

    Parameters
    ----------
    prob : ConstrainedLQR
        Designed on ``prob.system`` (the estimate).
    L : int
        FIR length, in ``[1, MAX_FIR_LENGTH]`` (:data:`cslqr_lib.validation.MAX_FIR_LENGTH`).
    uncertainty : Uncertainty or None
        Model-error budget; ``None`` for the nominal problem.
    gamma : float in [0, 1) or None
        Fixed H-infinity level, or ``None`` to optimise it.
    tau : float in [0, 1) or None
        Fixed L1 level, or ``None`` to optimise it.
    sigma_eta : float or array_like, shape (d,)
        Excitation bound ``||eta_k||_inf`` of the learning controller, or one bound per input
        (``|eta_k(i)| <= sigma_eta[i]``; the substitution per input of
        :mod:`cslqr_lib.sls.substitution`).
    paper_l1 : bool
        The printed stacked L1 bound (3.3) instead of the sound sum (errata.md, erratum 1).
    solver : str or None
        One solver instead of the fallback chain, in any case: ``"CLARABEL"`` or ``"SCS"``
        (:data:`SOLVERS`, the solvers that take the H-infinity cuts), and installed.

    Returns
    -------
    SynthesisResult

    Raises
    ------
    TypeError, ValueError
        For bad arguments, before any solve (an unknown or uninstalled ``solver`` lists the
        installed ones).
    InfeasibleError
        Naming the constraint family that cannot be met.
    SolverFailedError
        When no solver returns a certified answer.
    """
    L, gamma, tau, sigma_eta, paper_l1, solver = _validate_args(
        prob, L, uncertainty, gamma, tau, sigma_eta, paper_l1, solver)
    chain = None if solver is None else ((solver, {}),)
    design = Design(prob, L, uncertainty, sigma_eta, paper_l1, chain=chain)
    if design.program.bank is not None:
        design.program.bank.clear()              # every synthesis starts from the same cuts
    if uncertainty is None:
        try:
            pt = design.solve(design.numbers())
        except ProvenInfeasible as exc:
            raise InfeasibleError(
                f"Proposition 2.1 (nominal, FIR length L = {L}) is infeasible: the state/input "
                f"polytopes cannot be met for every disturbance |w|_inf <= {design.sigma_w:g} "
                f"from x0 = {prob.x0}; enlarge X or U, reduce sigma_w or ||x0||, or increase L",
                family="state/input polytope G_x, G_u", proof=exc.proof) from None
        return design.result(pt, 0.0, 0.0, pt.n_solves)
    if tau is not None:
        try:
            pt = design.solve(design.numbers(tau, gamma), rtol=FINAL_RTOL)
        except ProvenInfeasible:
            raise diagnose.infeasibility(design, tau=tau, gamma=gamma) from None
        return design.result(pt, tau, gamma, pt.n_solves)
    return optimise_tau(design, gamma)


def optimise_tau(design, gamma=None, stop_at_first_feasible=False):
    """The outer minimisation (4.1) over ``tau`` (module docstring) by
    :class:`cslqr_lib.sls.search.TauSearch`, then one tight solve at the chosen ``tau``.

    The result is the best certified point evaluated, or the tight solve when better (near the
    edge it can end at its round limit above the loose one): never worse than any ``tau``
    evaluated; ``info["tau_search"]`` says what is guaranteed
    (:func:`cslqr_lib.sls.search.minimise_over_tau`), ``info["tau_failures"]`` where every
    solver failed (window edges to the search: certified, maybe not the minimiser). With no
    probe feasible, :func:`cslqr_lib.sls.search.locate_window` settles the window (a ``tau``
    found restarts the search): :class:`cslqr_lib.InfeasibleError` only when every interval
    is proven empty, :class:`cslqr_lib.SearchInconclusiveError` when some are unsettled.

    Parameters
    ----------
    design : Design
        A robust design (``design.unc`` given).
    gamma : float or None
        Fixed H-infinity level, or ``None`` (free).
    stop_at_first_feasible : bool
        Feasibility only: the first certified point as it is (the probes of
        :func:`cslqr_lib.largest_certifiable_eps`); the same errors and proofs (the message
        without the "increase L" advice, a linear program at ``2 L``).

    Returns
    -------
    SynthesisResult
    """
    tau_min = diagnose.smallest_tau(design.prob, design.unc, design.L, design.paper_l1)
    if tau_min >= 1:
        raise diagnose.infeasibility(design, gamma=gamma, tau_min=tau_min,
                                     hint=not stop_at_first_feasible)
    scale = 1.0 if gamma is None else 1.0 / (1.0 - gamma)    # the value compared is J/(1-gamma)
    search = TauSearch(design.solve, lambda t: design.numbers(t, gamma),
                       len(design.chain or SOLVER_CHAIN), scale)
    t_best = search.run(tau_min, stop_at_first_feasible=stop_at_first_feasible)
    evals, failures = search.evaluations, search.failures
    if t_best is None:
        if search.window.unsettled:
            raise diagnose.inconclusive(design, tau_min, search.window, sorted(evals),
                                        sorted(failures))
        raise diagnose.infeasibility(design, gamma=gamma, tau_min=tau_min, window=search.window,
                                     hint=not stop_at_first_feasible)
    searched = search.points[t_best]
    info = dict(tau_evaluations=sorted((t, v) for t, (v, _) in evals.items()), tau_min=tau_min,
                tau_failures=sorted(failures), tau_search=dict(search.outcome))
    if stop_at_first_feasible:
        return design.result(searched, t_best, gamma, search.n_solves, info)
    try:
        pt = design.solve(design.numbers(t_best, gamma), rtol=FINAL_RTOL)
        search.n_solves += pt.n_solves
    except (SolverFailedError, ProvenInfeasible) as exc:   # keep the search's certified point:
        # t_best is feasible (that point proves it), so a "proof" otherwise is the solver's slip
        search.n_solves += search.n_chain
        failures[t_best] = exc
        pt = searched
    if pt.value > searched.value:        # the tight solve ended at its round limit above the
        pt = dataclasses.replace(searched, lower=max(searched.lower, pt.lower))   # loose one
    info["tau_failures"] = sorted(failures)
    res = design.result(pt, t_best, gamma, search.n_solves, info)
    res.info["relative_gap"] = res.bound / res.lower - 1 if res.lower > 0 else math.nan
    if res.info["relative_gap"] > GAP_WARN:
        warnings.warn(
            f"synthesize: the H-infinity cuts stopped with the certified objective "
            f"{res.bound:.6g} still {100 * res.info['relative_gap']:.2g}% above the relaxation's "
            f"lower bound at tau = {t_best:.4g}; the controller is certified but may be "
            "suboptimal (res.info['relative_gap'])", RuntimeWarning, stacklevel=3)
    return res


__all__ = ["Design", "SynthesisResult", "optimise_tau", "smallest_tau", "synthesize"]
