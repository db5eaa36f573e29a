"""Solving the program at fixed numbers until the answer is certified: the H-infinity cut loop,
the numpy re-check, and the slope of the optimal value in ``tau``.

A :class:`Point` is returned only when (i) a solver of the chain reports it optimal
(:mod:`cslqr_lib.sls.solver`), (ii) after the dynamics (3.4) are re-imposed exactly, the numpy
evaluation of every polytope and L1 constraint holds (:func:`numpy_check`, tolerance
:data:`FEAS_TOL` normalised), and (iii) the H-infinity term is bounded by a *certified* upper
bound (:func:`cslqr_lib.hinf_bounds`). Between rounds the worst frequencies of the certified
bracket become new cuts (:mod:`cslqr_lib.sls.cuts`).

Slope. By the envelope theorem, the derivative in ``tau`` of the optimal value of the convex
program at fixed ``tau`` is the derivative of its Lagrangian: with ``lambda`` the dual of the L1
constraint ``L1(Y) <= tau s`` and ``mu`` those of the tightened polytope rows, in which ``tau``
enters through ``c_tau(tau) ||F_j Phi[k+1:1]||_1``::

    d value / d tau = -lambda s + c_tau'(tau) sum_{j, k} mu_{j,k} ||F_j Y[k+1:1]||_1 .

:mod:`cslqr_lib.sls.search` uses it to minimise over ``tau`` with few evaluations.
"""
import math
from dataclasses import dataclass

import numpy as np

from ..errors import SolverFailedError
from . import constraints, solver
from .cuts import directions, peak_frequencies
from .norms import hinf_bounds, stack_taps
from .program import MARGIN

FEAS_TOL = 1e-8          # normalised violation accepted by the numpy re-check
V_TOL = 1e-6             # an exact FIR structure (tail V = 0 imposed): largest |V| entry accepted
CERT_RTOL = 1e-5         # relative width of the certified H-infinity bracket of a final point
LEVEL_MARGIN = 3 * CERT_RTOL   # a fixed level is handed to the solver this much lower


@dataclass
class Point:
    """A certified solution at fixed numbers.

    Attributes
    ----------
    phi_x : numpy.ndarray, shape (L, n, n)
    phi_u : numpy.ndarray, shape (L, d, n)
    V : numpy.ndarray, shape (n, n)
    cost : float
        ``J`` on the design model (the H2 norm, not squared).
    gamma : float
        Certified ``sqrt2 ||[eps_A_2 Phi_x; eps_B_2 Phi_u]||_Hinf + ||V||_2`` (0 if not robust).
    hinf : float
        Certified upper bound on ``||[eps_A_2 Phi_x; eps_B_2 Phi_u]||_Hinf``.
    value : float
        The objective at this point: ``cost / (1 - gamma)`` (gamma free), ``cost`` (fixed
        level), ``t`` (excitation objective).
    lower : float
        Lower bound on the optimal value at these numbers (the cut relaxation's optimum).
    slope : float
        ``d value / d tau`` from the duals (module docstring); ``nan`` when unavailable.
    n_solves : int
        Conic solves used.
    s : float
        Homogenisation scalar of the solution.
    """

    phi_x: np.ndarray
    phi_u: np.ndarray
    V: np.ndarray
    cost: float
    gamma: float
    hinf: float
    value: float
    lower: float
    slope: float
    n_solves: int
    s: float


def numpy_check(prog, numbers):
    """The numpy re-check of the polytope and L1 families at ``numbers`` (no solver margin).

    Parameters
    ----------
    prog : Program
    numbers : Numbers

    Returns
    -------
    callable(phi_x, phi_u, V) -> float
        The largest normalised violation (``<= 0``: every constraint holds).
    """
    st = prog.structure

    def worst(phi_x, phi_u, V):
        v = [constraints.max_violation(prog.F_x, numbers.b_x, phi_x, numbers.x0, numbers.sigma,
                                       numbers.c_tau, 1),
             constraints.max_violation(prog.F_u, numbers.b_u, phi_u, numbers.x0, numbers.sigma,
                                       numbers.c_tau, 0)]
        if st.robust:
            eA2, eB2, eAi, eBi = numbers.eps
            v.append(constraints.l1_robustness(phi_x, phi_u, V if st.tail else None, eAi, eBi,
                                               st.paper_l1) - numbers.tau)
        if not st.tail:
            v.append(float(np.abs(V).max()) - V_TOL)
        return max(v)
    return worst


def _cost(numbers, phi_x, phi_u):
    return float(np.sqrt(np.sum((numbers.Q_half @ phi_x) ** 2)
                         + np.sum((numbers.R_half @ phi_u) ** 2)))


def _slope(prog, s):
    """``d value / d tau`` from the duals of the last solve (module docstring)."""
    nb = prog.numbers
    total = 0.0
    lam = prog.l1_constraint.dual_value if prog.l1_constraint is not None else 0.0
    if lam is None:
        return math.nan
    total -= float(lam) * s * (1 - MARGIN)
    if nb.c_tau_rate:
        for con, expr in prog.tightening_rows:
            mu = con.dual_value
            if mu is None:
                return math.nan
            total += nb.c_tau_rate * float(np.sum(np.asarray(mu) * np.asarray(expr.value)))
    return total


def _relaxation_value(prog, used):
    """The cut relaxation's optimal value after a solve by entry ``used``, as a lower bound:
    the objective, lowered by the solver's duality gap when the answer was accepted with an
    ``optimal_inaccurate`` status (:mod:`cslqr_lib.sls.solver`, "Inaccurate answers")."""
    value = float(prog.problem.value)
    if prog.problem.status == "optimal_inaccurate":
        gap = getattr(prog.solvers.get(used), "gap", math.nan)
        value = value - gap if math.isfinite(gap) else -math.inf
    return value


def near_infeasibility_check(prog, chain=None, slack=None):
    """The ``near_infeasible`` check of :func:`cslqr_lib.sls.solver.solve` for ``prog`` at the
    numbers loaded now: the same program (with the cuts it holds) with every right-hand side
    moved by ``slack``, solved by the chain's first entry, tightened and then loosened.

    Tightened (``f = -1``) and loosened (``f = +1``): ``b_x, b_u, tau`` times ``1 + f slack``;
    the H-infinity row ``sqrt2 h + nu <= p1 s - p0`` with ``p1`` moved by ``f slack`` when
    ``gamma`` is free (tightened: ``gamma <= 1 - slack - 1/s``) and times ``1 + f slack`` at a
    fixed level. A proof that the tightened program is infeasible shows that no point of the
    loaded one has that much slack (with ``gamma`` free, none has ``J/(1 - gamma) < J/slack``):
    the check says so, and the chain stops with a failure. The loosened program contains the
    loaded one, so a proof that *it* is infeasible proves the loaded program infeasible: then
    :class:`cslqr_lib.sls.solver.ProvenInfeasible` is raised, as the chain would for a proof.
    The Parameters are restored afterwards.

    Parameters
    ----------
    prog : Program
        With its numbers loaded.
    chain : sequence of (solver, options), optional
        The chain in use (its first entry solves the moved programs).
    slack : float, optional
        Default :data:`cslqr_lib.sls.solver.NEAR_SLACK`.

    Returns
    -------
    callable() -> str
        ``""``, or the sentence naming the slack that no point has; raises
        :class:`cslqr_lib.sls.solver.ProvenInfeasible` when the loosened program is infeasible.
    """
    slack = solver.NEAR_SLACK if slack is None else float(slack)
    first = (tuple(chain) if chain is not None else solver.SOLVER_CHAIN)[:1]
    P, st = prog.par, prog.structure

    def proven_infeasible(f, saved):
        """Whether a solver proves the program moved by ``f slack`` infeasible."""
        P["b_x"].value = saved["b_x"] * (1 + f * slack)
        P["b_u"].value = saved["b_u"] * (1 + f * slack)
        if st.robust:
            P["tau"].value = float(saved["tau"]) * (1 + f * slack)
            free = prog.numbers.level is None
            p1 = float(saved["p1"])
            P["p1"].value = p1 + f * slack if free else p1 * (1 + f * slack)
        try:
            solver.solve(prog.problem, None, first, instances=prog.solvers if st.robust else None)
        except solver.ProvenInfeasible:
            return True
        except SolverFailedError:
            return False
        return False

    def check():
        names = ["b_x", "b_u"] + (["tau", "p1"] if st.robust else [])
        saved = {k: np.array(P[k].value, dtype=float) for k in names}
        try:
            if not proven_infeasible(-1, saved):
                return ""
            if proven_infeasible(+1, saved):
                raise solver.ProvenInfeasible(f"{first[0][0]}: infeasible with every right-hand "
                                              f"side loosened by {slack:g} relative")
        finally:
            for k, v in saved.items():
                P[k].value = v if v.ndim else float(v)
        return (f"with every right-hand side tightened by {slack:g} relative"
                + (" and gamma <= 1 - " + f"{slack:g}" if st.robust else "")
                + f" it is proven infeasible by {first[0][0]}, loosened it is not")
    return check


def solve(prog, numbers, check=None, rtol=1e-4, max_rounds=25, chain=None, slope=False):
    """Solve ``prog`` at ``numbers`` and certify the answer (module docstring).

    Parameters
    ----------
    prog : Program
    numbers : Numbers
    check : callable(phi_x, phi_u, V) -> float, optional
        The numpy re-check (default :func:`numpy_check`); ``<= FEAS_TOL`` accepts the point.
    rtol : float
        Gamma free: stop when the certified objective is within ``rtol`` of the relaxation's
        lower bound.
    max_rounds : int
        Cut rounds before giving up.
    chain : sequence of (solver, options), optional
        Solver chain (default :data:`cslqr_lib.sls.solver.SOLVER_CHAIN`).
    slope : bool
        Also compute :attr:`Point.slope`.

    Returns
    -------
    Point

    Raises
    ------
    cslqr_lib.sls.solver.ProvenInfeasible
        The (relaxed) program is infeasible at these numbers.
    cslqr_lib.SolverFailedError
        No solver returned an acceptable point (:class:`cslqr_lib.sls.solver.NearInfeasible`
        when the chain stopped early on a near-infeasible program), or the cuts did not
        certify the H-infinity constraint within ``max_rounds``.
    """
    prog.load(numbers)
    check = numpy_check(prog, numbers) if check is None else check
    st = prog.structure
    found = {}

    def accept():
        found["pt"] = prog.responses()
        violation = check(*found["pt"][:3])
        if violation > FEAS_TOL:
            return f"returned a point violating the constraints by {violation:.2e} (normalised)"
        return ""

    near = near_infeasibility_check(prog, chain)
    if not st.robust:
        solver.solve(prog.problem, accept, chain, near_infeasible=near)
        phi_x, phi_u, V, s = found["pt"]
        cost = _cost(numbers, phi_x, phi_u)
        value = float(prog.problem.value) if st.objective == "excitation" else cost
        return Point(phi_x, phi_u, V, cost, 0.0, 0.0, value, value, math.nan, 1, s)

    eA2, eB2 = numbers.eps[:2]
    fixed = numbers.level is not None
    p1 = prog.par["p1"]
    if fixed:
        p1.value = numbers.level * (1 - LEVEL_MARGIN)
    best = None
    try:
        for n_solves in range(1, max_rounds + 1):
            used = solver.solve(prog.problem, accept, chain, instances=prog.solvers,
                                near_infeasible=near, accept_inaccurate=True)
            phi_x, phi_u, V, s = found["pt"]
            G = stack_taps(phi_x, phi_u, eA2, eB2)
            lower_h, hinf, w_peak = hinf_bounds(G, rtol=CERT_RTOL)
            vnorm = float(np.linalg.norm(V, 2)) if st.tail else 0.0
            gamma = math.sqrt(2) * hinf + vnorm
            cost = _cost(numbers, phi_x, phi_u)
            relaxed = _relaxation_value(prog, used)
            if st.objective == "excitation":          # the point's own t (the relaxation's)
                value, done = float(prog.problem.value), gamma <= numbers.level
            elif fixed:
                value, done = cost, gamma <= numbers.level
            else:
                value = cost / (1 - gamma) if gamma < 1 else math.inf
                done = value <= relaxed * (1 + rtol)
            pt = Point(phi_x, phi_u, V, cost, gamma, hinf, value, relaxed, math.nan, n_solves, s)
            if (not fixed) and gamma < 1 and (best is None or value < best.value):
                best = pt
            if done:
                if slope:
                    pt.slope = _slope(prog, s)
                return pt
            # New cuts where the certified bracket peaks, then at the other high local maxima.
            z, h = prog.cut_values()
            prog.bank.mark_active(z >= h * (1 - 1e-4))
            h /= s
            others = [w for w in peak_frequencies(G, floor=h) if abs(w - w_peak) > 1e-9]
            for w in [w_peak, *others]:
                for v in directions(G, w):
                    prog.bank.add(w, v)
            prog.refresh_cuts()
            if fixed and n_solves >= 4 and gamma <= numbers.level * (1 + 1e-3):
                # The cuts approach the ball from outside; near the end, tighten the level
                # by the excess (sound: a lower level only shrinks the feasible set).
                p1.value = p1.value * numbers.level / gamma
    except solver.ProvenInfeasible:
        if fixed and p1.value < numbers.level * (1 - LEVEL_MARGIN) * (1 - 1e-12):
            raise SolverFailedError("the H-infinity level had to be tightened below the requested "
                                    "one to certify it, and the tightened program is infeasible; "
                                    "raise gamma slightly") from None
        raise
    if best is not None:
        return best                      # certified and feasible, lower bound kept in .lower
    raise SolverFailedError(f"the H-infinity cuts did not certify the constraint in {max_rounds} "
                            f"rounds (last certified term {gamma:.6g}, level "
                            f"{numbers.level if fixed else '1 - 1/s'})")
