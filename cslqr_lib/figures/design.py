"""The learning controller of Figures 1a and 2a: why the paper's ``eps = 0.1`` is
infeasible, the largest feasible ``eps``, and the controller synthesised there.

* The smallest achievable L1 term of (3.6) at ``eps = 0.1`` (:func:`cslqr_lib.smallest_tau`)
  for the sound and the printed bound, on the true system and on our estimate: (3.6)
  needs it below 1; and the verdict of :func:`cslqr_lib.synthesize` there (with the
  printed bound a perturbed estimate can have a smallest tau just below 1, and then
  the tightening ``tau/(1-tau)`` makes the polytope constraints fail).
* The largest ``eps`` for which the learning synthesis (3.6) with ``sigma_eta = 0.5`` is
  feasible at ``x0 = 0`` (a bracketing secant search on
  :func:`cslqr_lib.sls.excitation.largest_sigma_eta`;
  ``x0 = 0`` is the most favourable start for a symmetric polytope, so no initial
  condition can do better). The estimate is ``estimate(eps, seed)``: one error
  direction, rescaled with ``eps``.
* ``eps_fig``: the largest feasible ``eps`` (sound bound) rounded *down* to
  ``digits`` decimals, and the learning controller synthesised there.
"""
import math
from dataclasses import asdict, dataclass

import numpy as np

import cslqr_lib as cl

from ..sls.excitation import largest_sigma_eta
from ..sls.warmstart import handover_radius
from ..runtime import cache
from ..model import section6
from ..runtime.sweep import sweep


@dataclass(frozen=True)
class DesignSettings:
    """Settings of the learning design.

    Attributes
    ----------
    sigma_eta : float
        Excitation of the learning controller (Section 6: 0.5).
    eps_paper : float
        The paper's ``eps_inf`` (0.1), checked for feasibility.
    seed : int
        Seed of the estimate's error direction.
    L : int
        FIR length.
    eps_lo, eps_hi : float
        Bracket of the bisection on ``eps`` (feasible, infeasible).
    eps_tol : float
        Bisection tolerance.
    digits : int
        ``eps_fig`` is the largest feasible ``eps`` rounded down to this many decimals.
    """
    sigma_eta: float = 0.5
    eps_paper: float = 0.1
    seed: int = 0
    L: int = section6.L
    eps_lo: float = 0.001
    eps_hi: float = 0.05
    eps_tol: float = 1e-5
    digits: int = 4


def excitation_at(eps, s, paper_l1=False):
    """Largest feasible ``sigma_eta`` at ``x0 = 0`` on ``estimate(eps, s.seed)``.

    Parameters
    ----------
    eps : float
        Error budget.
    s : DesignSettings
        Seed and FIR length.
    paper_l1 : bool
        The printed L1 bound (errata.md, erratum 1).

    Returns
    -------
    float
        ``-inf`` if (3.6) is infeasible even without excitation, or no excitation is certified.
    """
    prob = section6.problem(section6.estimate(eps, s.seed))
    try:
        return largest_sigma_eta(prob, section6.uncertainty(eps), s.L, paper_l1).sigma_eta
    except (cl.InfeasibleError, cl.SearchInconclusiveError):
        return -math.inf


def largest_feasible_eps(s, paper_l1):
    """The largest ``eps`` with ``excitation_at(eps) >= s.sigma_eta``, to ``s.eps_tol``.

    A safeguarded secant search on ``g(eps) = excitation_at(eps) - sigma_eta``, which is
    decreasing and nearly linear here: the bracket ``[lo, hi]`` (``g(lo) >= 0 > g(hi)``) is
    kept, each step evaluates the secant root of the two ends, moved at least ``eps_tol / 2``
    inside the bracket (so that a good estimate closes the bracket from the far side on the next
    step), or the midpoint where ``g(hi)`` is ``-inf`` (no certified excitation). About 5
    evaluations where bisection takes 13; the returned end is certified like bisection's.

    Parameters
    ----------
    s : DesignSettings
        Bracket, tolerance, excitation.
    paper_l1 : bool
        The printed L1 bound.

    Returns
    -------
    eps : float
        The largest feasible ``eps`` found (``hi - eps <= eps_tol`` with ``hi`` infeasible).
    evaluations : list of tuple
        ``(eps, sigma_eta_max)`` for every evaluation.

    Raises
    ------
    ValueError
        If ``eps_lo`` is infeasible or ``eps_hi`` feasible (a bracket that does not bracket).
    """
    lo, hi = s.eps_lo, s.eps_hi
    evals = [(lo, excitation_at(lo, s, paper_l1)), (hi, excitation_at(hi, s, paper_l1))]
    if evals[0][1] < s.sigma_eta or evals[1][1] >= s.sigma_eta:
        raise ValueError(
            f"eps search: need feasibility at eps_lo = {lo:g} and infeasibility at "
            f"eps_hi = {hi:g}, got sigma_eta_max = {evals[0][1]:.3g}, {evals[1][1]:.3g}; "
            "widen the bracket (DesignSettings.eps_lo, eps_hi)")
    g_lo, g_hi = evals[0][1] - s.sigma_eta, evals[1][1] - s.sigma_eta
    while hi - lo > s.eps_tol:
        if math.isfinite(g_hi):
            x = lo + (hi - lo) * g_lo / (g_lo - g_hi)
            x = min(max(x, lo + 0.5 * s.eps_tol), hi - 0.5 * s.eps_tol)
        else:
            x = 0.5 * (lo + hi)
        v = excitation_at(x, s, paper_l1)
        evals.append((x, v))
        if v >= s.sigma_eta:
            lo, g_lo = x, v - s.sigma_eta
        else:
            hi, g_hi = x, v - s.sigma_eta
    return lo, evals


def compute(s):
    """Everything the figures need about the learning design (module docstring).

    Parameters
    ----------
    s : DesignSettings
        The settings.

    Returns
    -------
    dict
        The smallest tau and verdict at ``eps_paper`` per bound, ``eps_max_sound``,
        ``eps_max_printed``, ``eps_fig``, the estimate ``A_hat``, ``B_hat``, the
        controller ``phi_x``, ``phi_u``, ``V``, ``gamma``, ``tau``, ``bound``,
        ``sigma_w_eff``, and the hand-over radius ``r_T``.
    """
    est_paper = section6.problem(section6.estimate(s.eps_paper, s.seed))
    true_prob = section6.problem(section6.true_system())
    unc_paper = section6.uncertainty(s.eps_paper)
    paper = {}
    for bound, pl in (("sound", False), ("printed", True)):
        paper[f"tau_min_true_{bound}"] = cl.smallest_tau(true_prob, unc_paper, s.L, paper_l1=pl)
        paper[f"tau_min_{bound}"] = cl.smallest_tau(est_paper, unc_paper, s.L, paper_l1=pl)
        try:
            cl.synthesize(est_paper, s.L, uncertainty=unc_paper, sigma_eta=s.sigma_eta, paper_l1=pl)
            paper[f"verdict_{bound}"] = "feasible"
        except cl.InfeasibleError as exc:
            paper[f"verdict_{bound}"] = f"infeasible: {exc.family}"
        except cl.SearchInconclusiveError:
            paper[f"verdict_{bound}"] = "not settled (no controller found, none excluded)"
    (eps_sound, ev_s), (eps_printed, ev_p) = sweep(
        largest_feasible_eps, [(s, False), (s, True)], desc="largest feasible eps",
        checkpoint="design")
    scale = 10 ** s.digits
    eps_fig = math.floor(eps_sound * scale) / scale
    prob = section6.problem(section6.estimate(eps_fig, s.seed))
    unc = section6.uncertainty(eps_fig)
    ex = largest_sigma_eta(prob, unc, s.L)
    try:                       # optimise (gamma, tau) ...
        res = cl.synthesize(prob, s.L, uncertainty=unc, sigma_eta=s.sigma_eta)
        tau_mode = "optimised"
    except (cl.InfeasibleError, cl.SearchInconclusiveError):   # ... or fix tau where the
        # largest excitation was certified (that point proves the window is not empty)
        res = cl.synthesize(prob, s.L, uncertainty=unc, sigma_eta=s.sigma_eta,
                            tau=min(ex.tau * (1 + 1e-9), 1 - 1e-9))
        tau_mode = "fixed at the tau of largest_sigma_eta"
    return dict(
        **paper,
        eps_max_sound=eps_sound, eps_max_printed=eps_printed, eps_fig=eps_fig,
        eps_evals_sound=np.array(ev_s), eps_evals_printed=np.array(ev_p),
        sigma_eta_max_at_fig=ex.sigma_eta, A_hat=prob.system.A, B_hat=prob.system.B,
        phi_x=res.phi_x, phi_u=res.phi_u, V=res.V, gamma=res.gamma, tau=res.tau,
        bound=res.bound, sigma_w_eff=res.sigma_w_eff, tau_mode=tau_mode,
        r_T=handover_radius(prob, unc, s.sigma_eta),
    )


def learning_design(s=None, refresh=False):
    """The cached design (shared by Figures 1a and 2a).

    Parameters
    ----------
    s : DesignSettings or None
        Default ``DesignSettings()``.
    refresh : bool
        Recompute even when cached.

    Returns
    -------
    data : dict
        :func:`compute`'s dict.
    info : dict
        Cache information.
    """
    s = s or DesignSettings()
    return cache.cached("design", asdict(s), lambda: compute(s), ["figures.design"], refresh)
