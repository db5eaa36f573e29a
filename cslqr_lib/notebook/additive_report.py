"""The back end of notebook 07: the additive reduction (B.1) against the system-response
reduction (3.6) on the double integrator, at a displaced initial condition (where (B.1) wins), in
a small box (where (3.6) wins), Theorem B.1 checked on sampled true systems, and the map of
Proposition B.2 over ``(r_x, ||x0||_inf)``.

Every function returns numbers; the notebook prints them and its folded check cells (and
``tests/test_notebook_claims.py``) assert what the text claims.
"""
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleError
from ..model.polytope import Polytope
from ..model.problem import ConstrainedLQR
from ..model.section6 import double_integrator
from ..model.systems import Uncertainty, perturb, sample_in_uncertainty
from ..analysis.batch import simulate_batch, worst_case_peaks
from ..sls import additive
from ..sls.synthesis import smallest_tau, synthesize
from ..validation import as_positive, as_positive_int, as_rng, as_vector

EPS, SEED, SIGMA_W, U_BOX = 0.02, 0, 0.1, 4.0


@dataclass
class Setting:
    """The double integrator of notebook 07: the true system, an estimate within the budget and
    the problem on the estimate.

    Attributes
    ----------
    true : LinearSystem
    estimate : LinearSystem
    uncertainty : Uncertainty
        ``eps`` in every norm.
    prob : ConstrainedLQR
        On the estimate: box ``|x|_inf <= r_x``, ``|u| <= 4``, ``sigma_w = 0.1``, ``Q = R = I``.
    """

    true: object
    estimate: object
    uncertainty: Uncertainty
    prob: ConstrainedLQR


def setting(r_x, x0, eps=EPS, seed=SEED):
    """The notebook's problem with state box radius ``r_x`` and initial condition ``x0``.

    Parameters
    ----------
    r_x : float
        State box radius.
    x0 : array_like, shape (2,)
        Initial condition.
    eps : float
        Model-error budget (every norm).
    seed : int
        Seed of the estimate.

    Returns
    -------
    Setting
    """
    r_x = as_positive(r_x, "r_x")
    true = double_integrator()
    unc = Uncertainty.uniform(as_positive(eps, "eps"))
    est = perturb(true, unc, rng=np.random.default_rng(seed))
    prob = ConstrainedLQR(system=est, Q=np.eye(2), R=np.eye(1), X=Polytope.box(2, r_x),
                          U=Polytope.box(1, U_BOX), x0=as_vector(x0, "x0", 2), sigma_w=SIGMA_W)
    return Setting(true, est, unc, prob)


@dataclass
class Duel:
    """Both reductions on one problem.

    Attributes
    ----------
    sls : SynthesisResult or None
        (3.6) with ``(gamma, tau)`` optimised, or ``None`` when infeasible.
    sls_error : InfeasibleError or None
        Why (3.6) is infeasible.
    additive : SynthesisResult or None
        (B.1), or ``None`` when infeasible.
    additive_error : InfeasibleError or None
        Why (B.1) is infeasible.
    switch : SwitchCondition
        Proposition B.2 at the optimised ``tau`` of (3.6), or at its smallest ``tau`` when (3.6)
        is infeasible.
    """

    sls: object
    sls_error: object
    additive: object
    additive_error: object
    switch: object


def duel(s, L=15):
    """(3.6) and (B.1) on ``s.prob`` and Proposition B.2's switch between them.

    Parameters
    ----------
    s : Setting
    L : int
        FIR length.

    Returns
    -------
    Duel
    """
    L = as_positive_int(L, "L")
    out = {}
    for name, run in (("sls", lambda: synthesize(s.prob, L, uncertainty=s.uncertainty)),
                      ("additive", lambda: additive.synthesize_additive(s.prob, L,
                                                                         s.uncertainty))):
        try:
            out[name], out[f"{name}_error"] = run(), None
        except InfeasibleError as exc:
            out[name], out[f"{name}_error"] = None, exc
    tau = out["sls"].tau if out["sls"] is not None else smallest_tau(s.prob, s.uncertainty, L)
    return Duel(switch=additive.switch_condition(tau, s.prob, s.uncertainty), **out)


@dataclass
class TheoremB1Check:
    """Theorem B.1 for one additive controller on sampled true systems.

    Attributes
    ----------
    peaks : numpy.ndarray, shape (N, 2)
        Exact worst-case use of the state and input boxes over every admissible disturbance,
        per system (``<= 1``: safe).
    trajectories : numpy.ndarray, shape (M, T + 1, 2)
        Simulated states under random vertex disturbances on the first few systems.
    largest_state, largest_input : float
        Largest ``|x|_inf`` and ``|u|`` along those trajectories.
    """

    peaks: np.ndarray
    trajectories: np.ndarray
    largest_state: float
    largest_input: float


def theorem_b1_check(s, controller, n_systems, rng=3, n_simulated=5, T=200, runs=20):
    """The true system and ``n_systems`` samples of the uncertainty set around the estimate:
    the exact worst case of ``controller`` on each (Theorem B.1 says ``<= 1``), and simulations
    under random vertex disturbances on the first ``n_simulated``.

    Parameters
    ----------
    s : Setting
    controller : SynthesisResult
        The additive controller.
    n_systems : int
        Sampled true systems (the true one is added first).
    rng : int, numpy.random.Generator or None
        Seed or generator.
    n_simulated : int
        Systems simulated.
    T : int
        Steps per run.
    runs : int
        Runs per simulated system.

    Returns
    -------
    TheoremB1Check
    """
    rng = as_rng(rng)
    n_systems = as_positive_int(n_systems, "n_systems")
    p = s.prob
    systems = [s.true] + [sample_in_uncertainty(s.estimate, s.uncertainty, rng=rng)
                          for _ in range(n_systems)]
    peaks = np.array([worst_case_peaks(controller, sys_, p.X, p.U, p.x0, p.sigma_w, 0.0)
                      for sys_ in systems])
    xs, us = [], []
    for sys_ in systems[:as_positive_int(n_simulated, "n_simulated")]:
        w = p.sigma_w * rng.choice([-1.0, 1.0], size=(runs, T, 2))
        x, u = simulate_batch(sys_, controller, p.x0, w)
        xs.append(x)
        us.append(u)
    x, u = np.concatenate(xs), np.concatenate(us)
    return TheoremB1Check(peaks, x, float(np.abs(x).max()), float(np.abs(u).max()))


def map_summary(grid):
    """Counts of the cells of :func:`cslqr_lib.sls.additive.reduction_map` by winner, and how
    often Proposition B.2 names the winner where one reduction is infeasible or cheaper.

    Parameters
    ----------
    grid : list of list of Comparison or None

    Returns
    -------
    dict
        ``counts`` (winner -> cells), ``decided`` (cells with a strict winner), ``agree``
        (of those, where the switch condition names it).
    """
    cells = [c for row in grid for c in row if c is not None]
    counts = {w: sum(c.winner == w for c in cells) for w in ("sls", "additive", "tie", "neither")}
    decided = [c for c in cells if c.winner in ("sls", "additive")]
    agree = sum(c.switch.additive_preferred == (c.winner == "additive") for c in decided)
    return dict(counts=counts, decided=len(decided), agree=int(agree))


def feasible(bound):
    """Whether a bound of :class:`cslqr_lib.sls.additive.Comparison` is finite (feasible).

    Parameters
    ----------
    bound : float

    Returns
    -------
    bool
    """
    return math.isfinite(bound)
