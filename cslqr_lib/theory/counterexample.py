"""errata.md, erratum 1, part 2 of 2, *the consequence*: is a controller that meets only the
printed L1 bound ever unsafe on a true system in the budget? (Part 1, the bounds themselves
compared, is :mod:`cslqr_lib.theory.erratum`.)

* :func:`margins`: the exact worst case of a controller on one true system, against the
  constraints ``b`` and against the tightened tube ``G^tau`` that Theorem 3.1's argument claims
  contains it;
* :func:`tightest_problem`: the constraint sets shrunk until that tube touches them;
* :func:`search_violation`: a search of the eps-ball for a true system that breaks either, over
  vertex, random and locally optimised model errors.
"""
from dataclasses import dataclass, field

import numpy as np

from ..analysis.bruteforce import exact_worst_case
from ..analysis.model_errors import shifted, vertex_errors
from ..analysis.tube import worst_case_tube
from ..model.systems import Uncertainty, sample_in_uncertainty
from ..sls.constraints import tightening
from ..sls.synthesis import SynthesisResult
from ..validation import as_rng, check_type
from .erratum import L1Comparison, compare_l1


@dataclass
class Margin:
    """How close a controller comes to failing on one true system.

    Attributes
    ----------
    utilisation : float
        ``max_{j,k} (max_w F_j x_k) / b_j`` over state and input rows (> 1: violation).
    tightening_used : float
        ``max_{j, k >= 1}`` of the share of the tightening margin that the model error uses
        up: ``(exact_j(k) - G_j(k)) / (G^tau_j(k) - G_j(k))`` with ``G`` the Proposition 2.1
        value of the design responses and ``G^tau`` the tightened one (and the same for the
        lower edge). ``> 1``: the true worst case leaves the tube that Theorem 3.1's argument
        claims contains it. (``k = 0`` is left out: ``x_0`` and ``u_0`` do not depend on the
        model error.)
    stable : bool
        The true closed loop is stable.
    """

    utilisation: float
    tightening_used: float
    stable: bool

    @property
    def violated(self):
        """Whether the closed loop is unstable or a constraint is violated."""
        return (not self.stable) or self.utilisation > 1 + 1e-9

    @property
    def leaves_tube(self):
        """Whether the closed loop is unstable or the worst case leaves the tightened tube."""
        return (not self.stable) or self.tightening_used > 1 + 1e-9


def _share(num, den):
    """``num / den`` elementwise with ``0/0 = 0`` and ``x/0 = inf`` for ``x > 0``."""
    num = np.maximum(num, 0.0)
    out = np.zeros_like(num)
    pos = den > 1e-14
    out[pos] = num[pos] / den[pos]
    out[~pos & (num > 1e-12)] = np.inf
    return out


def margins(res, system, T=300):
    """Exact worst case of ``res.controller()`` on ``system`` against ``b`` and the tightened tube.

    The tube of ``res`` (Theorem 3.1 and its FIR version in Appendix A).

    Parameters
    ----------
    res : SynthesisResult
        Of the robust problem (3.6) with ``sigma_eta = 0``.
    system : LinearSystem
        A true system (e.g. ``res.problem.system`` shifted by an error).
    T : int
        Horizon of the exact computation (a certified tail covers the rest).

    Returns
    -------
    Margin
    """
    check_type(res, "res", SynthesisResult)
    if res.sigma_eta != 0:
        raise ValueError("margins() checks the robust controller of (3.6); res has "
                         f"sigma_eta = {res.sigma_eta:g} (use a controller without excitation)")
    prob = res.problem
    K = res.controller()
    c_tau = tightening(res.tau, res.sigma_w_eff, prob.x0)
    util, used = -np.inf, -np.inf
    for P, taps, sig, k0 in ((prob.X, res.phi_x, "x", False), (prob.U, res.phi_u, "u", True)):
        ex = exact_worst_case(system, K, prob.x0, prob.sigma_w, P.F, T=T, signal=sig)
        if not ex.stable:
            return Margin(np.inf, np.inf, False)
        scale = np.maximum(np.abs(P.b), 1e-12)
        util = max(util, float(np.max(ex.sup / scale)), float(np.max(-ex.inf / scale)))
        kw = dict(F=P.F, horizon=T)
        tube = worst_case_tube(taps, prob.x0, res.sigma_w_eff, c_tau=c_tau, tighten_k0=k0, **kw)
        nom = worst_case_tube(taps, prob.x0, res.sigma_w_eff, **kw)
        up = _share((ex.upper - nom.upper)[1:], (tube.upper - nom.upper)[1:])
        lo = _share((nom.lower - ex.lower)[1:], (nom.lower - tube.lower)[1:])
        used = max(used, float(up.max()), float(lo.max()))
    return Margin(util, used, True)


def tightest_problem(res, T=None):
    """``res`` with its constraint sets shrunk to what its own tightened tube certifies.

    Each ``b_j`` becomes ``max_k`` of the tightened worst case ``G^tau_j(k)`` of
    (3.2)/(3.5) (for the input also ``-min_k`` is irrelevant: rows are one-sided), so the
    same responses stay feasible for (3.6) with every constraint active somewhere. Theorem
    3.1 (with whichever L1 bound ``res`` was synthesised under) then claims that no true
    system in the budget pushes ``F_j x_k`` above this ``b_j``.

    Parameters
    ----------
    res : SynthesisResult
    T : int or None
        Horizon of the tube (default ``2 L``).

    Returns
    -------
    SynthesisResult
        A copy of ``res`` whose ``problem`` carries the new polytopes.
    """
    import dataclasses
    from ..model.polytope import Polytope
    prob = res.problem
    T = 2 * res.L if T is None else T
    c_tau = tightening(res.tau, res.sigma_w_eff, prob.x0)
    b = {}
    for name, P, taps, k0 in (("X", prob.X, res.phi_x, False), ("U", prob.U, res.phi_u, True)):
        tube = worst_case_tube(taps, prob.x0, res.sigma_w_eff, F=P.F, c_tau=c_tau, horizon=T,
                               tighten_k0=k0)
        b[name] = Polytope(P.F, tube.upper.max(axis=0))
    if not b["X"].contains(prob.x0):
        raise ValueError("x0 lies outside the shrunk state set; tightest_problem needs x0 inside")
    return dataclasses.replace(res, problem=prob.replace(X=b["X"], U=b["U"]))


@dataclass
class SearchReport:
    """What :func:`search_violation` found.

    Attributes
    ----------
    n_checked : int
        True systems evaluated.
    best_utilisation : float
        The largest utilisation; ``best_error`` is its ``(Delta_A, Delta_B)``.
    best_error : tuple
    best_tightening_used : float
        The largest share of the tightening margin used (> 1: the true worst case left the
        tube); ``tightening_error`` is its model error.
    tightening_error : tuple
    by_stage : dict
        Stage name -> (largest utilisation, largest tightening_used) in that stage.
    l1 : L1Comparison
        Of the controller.
    """

    n_checked: int
    best_utilisation: float
    best_error: tuple
    best_tightening_used: float
    tightening_error: tuple
    by_stage: dict = field(default_factory=dict)
    l1: L1Comparison = None

    @property
    def violation_found(self):
        """Whether some true system violates a constraint."""
        return self.best_utilisation > 1 + 1e-9

    @property
    def tube_exit_found(self):
        """Whether some true system leaves the tightened tube."""
        return self.best_tightening_used > 1 + 1e-9


def _clip(x, n, d, unc):
    """Vector -> (Delta_A, Delta_B), each scaled down into the budget when outside it."""
    out = []
    for D, e2, ei in ((x[:n * n].reshape(n, n), unc.eps_A_2, unc.eps_A_inf),
                      (x[n * n:].reshape(n, d), unc.eps_B_2, unc.eps_B_inf)):
        n2, ni = np.linalg.norm(D, 2), np.linalg.norm(D, np.inf)
        out.append(D if n2 == 0 else D * min(1.0, e2 / n2, ei / ni))
    return out[0], out[1]


def search_violation(res, uncertainty=None, n_random=200, n_starts=3, maxfev=300, rng=0, T=300):
    """Search the eps-ball around the design model for a true system that breaks ``res``.

    One on which ``res``'s controller violates a constraint (or leaves its tightened tube).
    Stages: all vertex errors (:func:`cslqr_lib.analysis.model_errors.vertex_errors`); ``n_random``
    errors on the budget boundary (:func:`cslqr_lib.sample_in_uncertainty`); then Nelder-Mead
    from the ``n_starts`` best errors so far (``maxfev`` evaluations each), maximising the
    utilisation and, separately, the share of the tightening used. Every candidate is inside
    the budget and judged by the exact worst case (:func:`margins`, horizon ``T``), so a
    reported violation is a real counterexample; finding none is evidence, not proof.

    Parameters
    ----------
    res : SynthesisResult
        Robust, no excitation.
    uncertainty : Uncertainty or None
        Defaults to ``res.uncertainty``.
    n_random, n_starts, maxfev : int
        Search effort.
    rng : int or numpy.random.Generator
    T : int

    Returns
    -------
    SearchReport
    """
    from scipy.optimize import minimize

    unc = res.uncertainty if uncertainty is None else uncertainty
    if not isinstance(unc, Uncertainty):
        raise TypeError("pass uncertainty= (res has none: it is not a robust synthesis)")
    centre = res.problem.system
    n, d = centre.n, centre.d
    rng = as_rng(rng)
    seen = []                                    # (utilisation, tightening_used, (dA, dB), stage)

    def evaluate(dA, dB, stage):
        m = margins(res, shifted(centre, dA, dB), T=T)
        seen.append((m.utilisation, m.tightening_used, (dA, dB), stage))
        return m

    for dA, dB in vertex_errors(n, d, unc):
        evaluate(dA, dB, "vertices")
    for _ in range(int(n_random)):
        s = sample_in_uncertainty(centre, unc, rng=rng)
        evaluate(s.A - centre.A, s.B - centre.B, "random")
    for which in (0, 1):                         # 0: utilisation, 1: tightening used
        starts = sorted(seen, key=lambda r: -r[which])[:int(n_starts)]
        for _, _, (dA, dB), _ in starts:
            x0 = np.concatenate([dA.ravel(), dB.ravel()])

            def f(x):
                m = evaluate(*_clip(x, n, d, unc), "optimised")
                val = m.utilisation if which == 0 else m.tightening_used
                return -min(val, 1e6)

            minimize(f, x0, method="Nelder-Mead",
                     options=dict(maxfev=int(maxfev), xatol=1e-7, fatol=1e-9,
                                  initial_simplex=_simplex(x0, unc)))
    by_stage = {}
    for u, e, _, stage in seen:
        bu, be = by_stage.get(stage, (-np.inf, -np.inf))
        by_stage[stage] = (max(bu, u), max(be, e))
    bu = max(seen, key=lambda r: r[0])
    be = max(seen, key=lambda r: r[1])
    return SearchReport(len(seen), float(bu[0]), bu[2], float(be[1]), be[2], by_stage,
                        compare_l1(res.phi_x, res.phi_u, res.V, unc))


def _simplex(x0, unc):
    """Initial Nelder-Mead simplex: steps of a quarter of the budget along each entry."""
    step = 0.25 * max(unc.eps_A_inf, unc.eps_B_inf, 1e-12)
    pts = [x0] + [x0 + step * e for e in np.eye(x0.size)]
    return np.array(pts)
