"""The experiments of notebook 05 (Section 5, Theorem 5.1): the ``T^-1/2`` rate of least
squares (5.2) on learning trajectories against Theorem 5.1's bound, the dependence on
``sigma_w / sigma_eta`` only, the error against that ratio for a static and a dynamic
controller, and safety while learning on sampled true systems. The small-ball propositions and
Corollary 5.2 are in :mod:`cslqr_lib.notebook.sample_complexity`.

Each function returns numbers; the notebook prints and plots them
(:mod:`cslqr_lib.plotting.bounds`) and its folded check cells assert what its prose claims.
"""
from dataclasses import dataclass

import numpy as np

from ..analysis.closed_loop import lqr_gain  # noqa: F401 (notebook 05 calls estimation_report.lqr_gain)

from ..errors import InfeasibleError
from ..model.problem import ConstrainedLQR
from ..model.systems import LinearSystem, sample_in_uncertainty
from ..sls.synthesis import synthesize
from ..theory import bounds as bd
from ..theory import estimation as es
from ..validation import as_rng, check_type


def _check_system(system, name="true_system"):
    check_type(system, name, LinearSystem)


def infeasible_families(prob, L, settings):
    """Which learning syntheses fail, and on which constraint family.

    Parameters
    ----------
    prob : ConstrainedLQR
        The problem on the initial estimate.
    L : int
        FIR length.
    settings : sequence of (Uncertainty, float)
        Budgets and excitations ``sigma_eta`` to try.

    Returns
    -------
    list of str or None
        The failing family per setting (None where the synthesis is feasible).
    """
    check_type(prob, "prob", ConstrainedLQR)
    out = []
    for unc, sigma_eta in settings:
        try:
            synthesize(prob, L, uncertainty=unc, sigma_eta=sigma_eta)
            out.append(None)
        except InfeasibleError as exc:
            out.append(exc.family)
    return out


@dataclass
class RateCheck:
    """The estimation error against ``T`` next to Theorem 5.1 (constant 1).

    Attributes
    ----------
    result : EstimationResult
        Errors of (5.2) per trial and ``T``.
    constants : dict
        ``C_x``, ``C_u``, ``rho`` of the learning controller on the true system.
    bound : numpy.ndarray, shape (len(Ts),)
        Theorem 5.1's right-hand side with constant 1.
    """

    result: object
    constants: dict
    bound: np.ndarray

    @property
    def ratio(self):
        """Median error over the bound, per ``T``."""
        return self.result.quartiles()[1] / self.bound


def rate_check(true_system, controller, Ts, sigma_w, sigma_eta, n_trials, rng=0, delta=0.05):
    """Least-squares errors on learning trajectories from ``x0 = 0`` and Theorem 5.1's bound.

    Parameters
    ----------
    true_system : LinearSystem
        The plant the data come from.
    controller : SynthesisResult or SLSController
        The learning controller ``K`` of (5.1).
    Ts : sequence of int
        Trajectory lengths.
    sigma_w, sigma_eta : float
        Bounds of the uniform disturbance and excitation.
    n_trials : int
        Trials.
    rng : int
        Seed.
    delta : float
        Failure probability of the bound.

    Returns
    -------
    RateCheck
    """
    _check_system(true_system)
    n, d = true_system.n, true_system.d
    res = es.estimation_experiment(true_system, controller, np.zeros(n), Ts, sigma_w, sigma_eta,
                                   n_trials, rng=rng)
    c = es.response_constants(controller, true_system)
    bound = bd.theorem_5_1_bound(res.Ts, sigma_w, sigma_eta, n, d, c["C_x"], c["C_u"], c["rho"],
                                 np.linalg.norm(true_system.B, 2), 0.0, delta=delta)
    return RateCheck(res, c, np.asarray(bound, dtype=float))


def homogeneity(true_system, controller, Ts, pairs, n_trials, rng=3):
    """Largest relative difference of the errors between noise pairs ``(sigma_w, sigma_eta)``
    with the same ratio and the same seeds (0 up to rounding: only the ratio matters at ``x0 = 0``).

    Parameters
    ----------
    true_system : LinearSystem
        The plant.
    controller : SynthesisResult or SLSController
        The learning controller.
    Ts : sequence of int
        Trajectory lengths.
    pairs : sequence of two (float, float)
        The two ``(sigma_w, sigma_eta)``.
    n_trials : int
        Trials.
    rng : int
        Seed (the same for both).

    Returns
    -------
    float
    """
    _check_system(true_system)
    (w1, e1), (w2, e2) = pairs
    x0 = np.zeros(true_system.n)
    a = es.estimation_experiment(true_system, controller, x0, Ts, w1, e1, n_trials, rng=rng)
    b = es.estimation_experiment(true_system, controller, x0, Ts, w2, e2, n_trials, rng=rng)
    return float(np.max(np.abs(a.errors / b.errors - 1)))


@dataclass
class RatioScaling:
    """Median least-squares error against ``sigma_w / sigma_eta`` per controller.

    Attributes
    ----------
    ratios : numpy.ndarray, shape (m,)
    medians : dict
        Controller name -> (m,) medians.
    fit_from : float
        Smallest ratio in the slope fit.
    """

    ratios: np.ndarray
    medians: dict
    fit_from: float

    @property
    def slopes(self):
        """Log-log slope of each median curve over ``ratios >= fit_from``."""
        big = self.ratios >= self.fit_from
        return {k: es.loglog_slope(self.ratios[big], m[big]) for k, m in self.medians.items()}


def ratio_scaling(true_system, controllers, ratios, sigma_w, n_trials, T, rng=7, fit_from=2.0):
    """Median error at trajectory length ``T`` for each ``sigma_eta = sigma_w / ratio``.

    Parameters
    ----------
    true_system : LinearSystem
        The plant.
    controllers : dict
        Name -> controller (static gain or SLS controller).
    ratios : sequence of float
        Values of ``sigma_w / sigma_eta``.
    sigma_w : float
        Disturbance bound.
    n_trials : int
        Trials per point.
    T : int
        Trajectory length.
    rng : int
        Seed (the same for every point).
    fit_from : float
        Smallest ratio in the slope fit.

    Returns
    -------
    RatioScaling
    """
    _check_system(true_system)
    ratios = np.asarray(ratios, dtype=float)
    x0 = np.zeros(true_system.n)
    med = {name: np.array([np.median(es.estimation_experiment(true_system, K, x0, [T], sigma_w,
                                                              sigma_w / r, n_trials, rng=rng).errors)
                           for r in ratios]) for name, K in controllers.items()}
    return RatioScaling(ratios, med, float(fit_from))


@dataclass
class SafetyCheck:
    """Safety while learning on sampled true systems.

    Attributes
    ----------
    peaks : numpy.ndarray, shape (m, 2)
        Per system: share of the state and of the input box reached by the exact worst case
        over every admissible disturbance and excitation.
    simulated_peaks : numpy.ndarray, shape (2,)
        Largest ``|x|`` and ``|u|`` seen in the simulated learning trajectories.
    x : numpy.ndarray, shape (N, T + 1, n)
        States of the trajectories of the last simulated system.
    u : numpy.ndarray, shape (N, T, d)
        Their inputs.
    """

    peaks: np.ndarray
    simulated_peaks: np.ndarray
    x: np.ndarray
    u: np.ndarray


def safety_check(controller, true_system, prob, uncertainty, sigma_eta, n_systems, n_simulated=5,
                 n_traj=20, T=300, rng=11):
    """Exact worst cases of the learning controller on the true system and on ``n_systems`` systems
    sampled on the boundary of the budget around the estimate, and simulations on the first
    ``n_simulated`` of them.

    Parameters
    ----------
    controller : SynthesisResult
        The learning controller.
    true_system : LinearSystem
        The true plant (checked first).
    prob : ConstrainedLQR
        The problem on the estimate (constraints, ``x0``, ``sigma_w``).
    uncertainty : Uncertainty
        The budget around the estimate.
    sigma_eta : float
        The excitation bound.
    n_systems : int
        Sampled true systems.
    n_simulated : int
        Systems also simulated.
    n_traj, T : int
        Trajectories per simulated system and their length.
    rng : int
        Seed.

    Returns
    -------
    SafetyCheck
    """
    _check_system(true_system)
    check_type(prob, "prob", ConstrainedLQR)
    rng = as_rng(rng)
    systems = [true_system] + [sample_in_uncertainty(prob.system, uncertainty, rng=rng)
                               for _ in range(int(n_systems))]
    peaks = np.array([es.worst_case_peaks(controller, s, prob.X, prob.U, prob.x0, prob.sigma_w,
                                          sigma_eta) for s in systems])
    seen = np.zeros(2)
    for s in systems[:int(n_simulated)]:
        w = es.uniform_noise(rng, (n_traj, T, s.n), prob.sigma_w)
        eta = es.uniform_noise(rng, (n_traj, T, s.d), sigma_eta)
        x, u = es.simulate_batch(s, controller, prob.x0, w, eta)
        seen = np.maximum(seen, [np.abs(x).max(), np.abs(u).max()])
    return SafetyCheck(peaks, seen, x, u)
