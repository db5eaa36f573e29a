"""Why a robust synthesis is infeasible: the smallest achievable L1 term of (3.6), and the
:class:`cslqr_lib.InfeasibleError` that names the constraint family that cannot be met."""
import dataclasses

import cvxpy as cp
import numpy as np

from ..errors import InfeasibleError, SearchInconclusiveError, SolverFailedError
from ..model.problem import ConstrainedLQR
from ..model.systems import Uncertainty
from ..validation import MAX_FIR_LENGTH, as_bool, as_positive_int, check_type
from . import loop, program_rows, solver
from .compiled import cached
from .constraints import l1_robustness
from .program import MARGIN, fir_state_responses
from .solver import ProvenInfeasible

LOOSER = 10.0        # the other family's right-hand sides this many times larger (messages)
ROWS_RTOL = 1e3      # ... and those programs only decided: any certified point shows feasibility

def smallest_tau(prob, uncertainty, L, paper_l1=False):
    r"""The smallest value of the :math:`\mathcal L_1` term of (3.6) over all FIR responses of
    length :math:`L` (the
    dynamics (3.4) only, no other constraint): (3.6) needs :math:`\tau` above it, so a value
    :math:`\ge 1` proves (3.6) infeasible whatever the constraint sets are.

    Parameters
    ----------
    prob : ConstrainedLQR
        Only its system (the design model) is used.
    uncertainty : Uncertainty
        The infinity-norm budgets are used.
    L : int
        FIR length, in ``[1, MAX_FIR_LENGTH]`` (:data:`cslqr_lib.validation.MAX_FIR_LENGTH`).
    paper_l1 : bool
        The printed stacked bound instead of the sound sum (errata.md, erratum 1).

    Returns
    -------
    float

    Raises
    ------
    TypeError, ValueError
        For bad arguments, before any solve.
    SolverFailedError
        When no solver of the chain solves the linear program.
    """
    check_type(prob, "prob", ConstrainedLQR)
    check_type(uncertainty, "uncertainty", Uncertainty)
    L, paper_l1 = as_positive_int(L, "L", MAX_FIR_LENGTH), as_bool(paper_l1, "paper_l1")
    n, d = prob.n, prob.d
    def build():
        A, B = cp.Parameter((n, n)), cp.Parameter((n, d))
        eA, eB = cp.Parameter(nonneg=True), cp.Parameter(nonneg=True)
        Yx, Yu, W = cp.Variable((n, L * n)), cp.Variable((d, L * n)), cp.Variable((n, n))
        term, cons = program_rows.l1_term(Yx, Yu, W, eA, eB, paper_l1)
        cons += program_rows.fir_dynamics(Yx, Yu, W, A, B, 1.0, L)
        return cp.Problem(cp.Minimize(term), cons), A, B, eA, eB, Yu

    problem, A, B, eA, eB, Yu = cached(("smallest_tau", n, d, L, paper_l1), build)
    A.value, B.value = prob.system.A, prob.system.B
    eA.value, eB.value = uncertainty.eps_A_inf, uncertainty.eps_B_inf

    def agrees():
        # The reported minimum must be the L1 term of the responses the solver returned (the
        # dynamics re-imposed exactly), not a number the solver merely printed.
        phi_u = Yu.value.reshape(d, L, n).transpose(1, 0, 2)
        phi_x, V = fir_state_responses(prob.system.A, prob.system.B, phi_u)
        actual = l1_robustness(phi_x, phi_u, V, uncertainty.eps_A_inf, uncertainty.eps_B_inf,
                               paper_l1)
        if abs(actual - problem.value) > 1e-6 * max(1.0, actual):
            return (f"returned a point whose L1 term {actual:.6g} differs from its objective "
                    f"{problem.value:.6g}")
        return ""
    solver.solve(problem, agrees)
    return float(problem.value)


def infeasibility(design, tau=None, gamma=None, tau_min=None, window=None, hint=True):
    """The :class:`InfeasibleError` for a robust synthesis that is proven to have no solution.

    Called only with a proof: ``tau_min >= 1`` (the L1 family alone), ``tau < tau_min``, a
    solver's certificate of infeasibility at the fixed ``tau``, or a :class:`Window` whose
    intervals cover ``[tau_min, 1]`` and are all proven empty. The message checks the nominal
    problem first (no model error: if it is infeasible too, the constraint sets themselves are
    the cause), names the rows that bind (state, input or both: the relaxation with the other
    family loosened tenfold is still infeasible, or neither alone is), and suggests a longer
    FIR where the smallest L1 term falls with ``L``.

    Parameters
    ----------
    design : cslqr_lib.sls.synthesis.Design
        The synthesis that failed.
    tau : float or None
        The fixed ``tau`` tried, or ``None`` when ``tau`` was searched.
    gamma : float or None
        The fixed ``gamma`` tried, or ``None``.
    tau_min : float or None
        :func:`smallest_tau` if already known.
    window : cslqr_lib.sls.search.Window or None
        The proof over the whole window, when ``tau`` was searched.
    hint : bool
        Whether to solve the linear program at ``2 L`` for the "increase L" advice (message
        only; the feasibility probes of :func:`cslqr_lib.largest_certifiable_eps` skip it:
        the family and the proof do not depend on it).

    Returns
    -------
    InfeasibleError
        With ``family`` one of ``"L1 robustness (tau)"``, ``"H-infinity (gamma) / polytope
        G^tau"``, ``"state/input polytope G_x, G_u (nominal): <rows>"``, ``"state/input polytope
        G^tau: <rows>"`` (``<rows>`` is ``state rows``, ``input rows`` or ``state and input
        rows``).
    """
    prob, unc, L = design.prob, design.unc, design.L
    if tau_min is None:
        tau_min = smallest_tau(prob, unc, L, design.paper_l1)
    eps = f"eps_A_inf = {unc.eps_A_inf:g}, eps_B_inf = {unc.eps_B_inf:g}"
    longer = _longer_fir_hint(design, tau_min) if hint else ""
    lp = f"the linear program smallest_tau: the smallest L1 term is {tau_min:.6g} at L = {L}"
    if tau_min >= 1:
        return InfeasibleError(
            f"L1 robustness (tau): the smallest achievable L1 term of (3.6) is {tau_min:.4f} >= 1 "
            f"at {eps}, L = {L}; no tau < 1 works whatever the constraints. Reduce the model "
            f"error (eps){longer}", family="L1 robustness (tau)", proof=lp)
    if tau is not None and tau < tau_min:
        return InfeasibleError(
            f"L1 robustness (tau): tau = {tau:g} is below the smallest achievable L1 term "
            f"{tau_min:.4f} at {eps}; use tau > {tau_min:.4f} or let synthesize optimise tau",
            family="L1 robustness (tau)", proof=lp)
    if tau is not None:
        what, proof = f"tau = {tau:g}", "a solver's certificate of infeasibility"
    else:
        what = f"any tau in [{tau_min:.4g}, 1)"
        proof = (f"{len(window.proven_empty)} intervals covering [{tau_min:.4g}, 1], each proven "
                 "empty by a solver's certificate for its relaxation (L1 level at its right end, "
                 "tightening at its left end)")
    margin = f"up to the solver margin of {MARGIN:g} relative"
    proof = f"{proof}, {margin}"
    if gamma is not None:
        return InfeasibleError(
            f"H-infinity (gamma) with polytopes: no FIR response meets gamma = {gamma:g} together "
            f"with the tightened constraints G^tau at {what} (proof: {proof}); raise "
            "gamma or let synthesize optimise it", family="H-infinity (gamma) / polytope G^tau",
            proof=proof)
    nominal = _nominal_rows(design)
    if nominal:
        return InfeasibleError(
            f"state/input polytope G_x, G_u: even without model error the exact FIR problem "
            f"(Proposition 2.1 on the estimate, V = 0, L = {L}, sigma_w = {design.sigma_w:g}) "
            f"cannot meet the {nominal} from x0 = {np.array2string(prob.x0, precision=4)}, and "
            "the free tail V of (3.6) does not rescue it (proven); enlarge X or U, reduce "
            "sigma_w, sigma_eta or ||x0||, or increase L",
            family=f"state/input polytope G_x, G_u (nominal): {nominal}", proof=proof)
    rows = _robust_rows(design, tau if tau is not None else tau_min,
                        tau if tau is not None else 1.0, gamma)
    return InfeasibleError(
        f"state/input polytope G^tau: the nominal problem is feasible, but the tightening "
        f"tau/(1-tau) max(sigma_w, ||x0||_inf) leaves no feasible response at {what}: the "
        f"{rows} bind ({eps}, sigma_w = {design.sigma_w:g}, x0 = "
        f"{np.array2string(prob.x0, precision=4)}; proof: {proof}); reduce eps, "
        f"sigma_eta or ||x0||, or enlarge {_which_set(rows)}{longer}",
        family=f"state/input polytope G^tau: {rows}", proof=proof)


def inconclusive(design, tau_min, window, tried, failures):
    """The :class:`SearchInconclusiveError` of a tau search that found no feasible ``tau`` and
    could not prove that there is none.

    Parameters
    ----------
    design : cslqr_lib.sls.synthesis.Design
    tau_min : float
    window : cslqr_lib.sls.search.Window
        Its ``unsettled`` intervals are listed.
    tried : sequence of float
        The values of ``tau`` evaluated (none feasible).
    failures : sequence of float
        Those at which every solver failed.

    Returns
    -------
    SearchInconclusiveError
    """
    open_ = ", ".join(f"[{a:.6g}, {b:.6g}]" for a, b in sorted(window.unsettled)[:6])
    failed = (f"; every solver failed at tau = {', '.join(f'{t:.4g}' for t in failures)}"
              if failures else "")
    return SearchInconclusiveError(
        f"synthesize: no feasible tau found and infeasibility not proven: {len(tried)} values of "
        f"tau tried in [{tau_min:.4g}, 1) were infeasible{failed}; "
        f"{len(window.proven_empty)} intervals were proven empty, but {len(window.unsettled)} "
        f"could not be settled ({open_}). A feasible window, if any, lies there: pass tau= "
        "inside one of them, or loosen the constraints")


def _nominal_rows(design):
    """``""`` when the nominal FIR problem (no model error) is feasible; otherwise which rows
    cannot be met (:func:`_rows_that_bind` on the nominal program)."""
    nominal = design.nominal()
    base = nominal.numbers()
    try:
        nominal.solve(base)
        return ""
    except ProvenInfeasible:
        return _rows_that_bind(nominal, base)
    except SolverFailedError:
        return ""


def _robust_rows(design, a, b, gamma):
    """Which rows make the relaxation ``R(a, b)`` of (3.6) infeasible (:func:`_rows_that_bind`)."""
    return _rows_that_bind(design, design.relaxation(a, b, gamma))


def _rows_that_bind(design, numbers):
    """``"state rows"`` or ``"input rows"`` when the program at ``numbers`` stays infeasible with
    the *other* family loosened (its right-hand sides :data:`LOOSER` times larger), else
    ``"state and input rows"``. For the message only: one solver, no retries, and each
    program only decided, not optimised (its cut loop stops at the first certified point,
    :data:`ROWS_RTOL`; a failure there just leaves the answer at "both")."""
    alone = []
    for name, other in (("state rows", "b_u"), ("input rows", "b_x")):
        looser = dataclasses.replace(numbers, **{other: LOOSER * getattr(numbers, other)})
        try:
            loop.solve(design.program, looser, rtol=ROWS_RTOL, chain=solver.SOLVER_CHAIN[:1])
        except ProvenInfeasible:
            alone.append(name)
        except SolverFailedError:
            pass
    return alone[0] if len(alone) == 1 else "state and input rows"


def _which_set(rows):
    return {"state rows": "X", "input rows": "U"}.get(rows, "X and U")


def _longer_fir_hint(design, tau_min):
    """``"; or increase L (...)"`` when the smallest L1 term is smaller at ``2 L`` (no hint when
    that linear program cannot be solved: the hint is advice, the proof stands without it)."""
    try:
        longer = smallest_tau(design.prob, design.unc, 2 * design.L, design.paper_l1)
    except SolverFailedError:
        return ""
    if longer < tau_min * 0.99:
        return (f", or increase L (the smallest L1 term is {longer:.4f} at L = {2 * design.L}"
                f" against {tau_min:.4f} at L = {design.L})")
    return ""
