"""The checks of notebook 05 behind the sample complexity (Appendix C, Corollary 5.2): the
small-ball Propositions C.1 and C.2 for uniform noise, and Corollary 5.2 with its hidden
constants set to 1.

Each function returns numbers; the notebook plots them (:mod:`cslqr_lib.plotting.bounds`) and its
folded check cells assert what its prose claims.
"""
import math
from dataclasses import dataclass

import numpy as np

from ..model.problem import ConstrainedLQR
from ..sls.synthesis import synthesize
from ..validation import as_rng, check_type
from ..theory import bounds as bd
from ..sls.doubly_robust import robustness_gap


@dataclass
class SmallBallC1:
    """Proposition C.1 for uniform ``X`` on ``[-1, 1]``.

    Attributes
    ----------
    C : float
        ``E X^4 / (E X^2)^2`` (9/5).
    sample_C : float
        The same from the samples.
    shifts : numpy.ndarray, shape (m,)
    panels : dict
        ``theta -> (bound, monte_carlo (m,), exact (m,))``.
    """

    C: float
    sample_C: float
    shifts: np.ndarray
    panels: dict


def small_ball_c1(thetas=(0.1, 0.5, 0.9), n_samples=400_000, shifts=None, rng=5):
    """``P(|a + X| >= sqrt(theta E X^2))`` over shifts ``a``: Monte Carlo, exact, and Proposition C.1.

    Parameters
    ----------
    thetas : sequence of float
        Values of ``theta`` in (0, 1).
    n_samples : int
        Monte Carlo samples.
    shifts : array_like or None
        The shifts ``a`` (default 81 points on ``[-2, 2]``).
    rng : int
        Seed.

    Returns
    -------
    SmallBallC1
    """
    C = bd.fourth_moment_ratio("uniform")
    x = as_rng(rng).uniform(-1, 1, int(n_samples))
    shifts = np.linspace(-2, 2, 81) if shifts is None else np.asarray(shifts, dtype=float)
    panels = {}
    for theta in thetas:
        panels[float(theta)] = (bd.paley_zygmund_bound(C, theta),
                                bd.small_ball_probability_mc(shifts, x, theta, second_moment=1 / 3),
                                bd.uniform_small_ball_exact(shifts, 1.0, math.sqrt(theta / 3)))
    return SmallBallC1(C, float(np.mean(x ** 4) / np.mean(x ** 2) ** 2), shifts, panels)


@dataclass
class SmallBallC2:
    """Proposition C.2 on random draws: the smallest probability seen and the two constants.

    Attributes
    ----------
    probabilities : numpy.ndarray, shape (m,)
        ``P(|<v, mu + M w>| >= sqrt(lambda_min(M Sigma M^T)/2))`` per draw (Monte Carlo).
    bound_192, bound_48 : float
        ``1/(C C_w)`` with the stated ``C = 192`` and the ``C = 48`` its proof gives.
    """

    probabilities: np.ndarray
    bound_192: float
    bound_48: float


def small_ball_c2(n_draws=400, n_samples=400_000, dim=3, rng=8):
    """Proposition C.2 for uniform ``w`` in ``R^dim`` and random ``M``, ``mu``, unit ``v``.

    Parameters
    ----------
    n_draws : int
        Random ``(M, mu, v)``.
    n_samples : int
        Monte Carlo samples of ``w`` (shared by the draws).
    dim : int
        Dimension.
    rng : int
        Seed.

    Returns
    -------
    SmallBallC2
    """
    rng = as_rng(rng)
    w = rng.uniform(-1, 1, size=(int(n_samples), dim))
    probs = []
    for _ in range(int(n_draws)):
        M = rng.normal(size=(dim, dim))
        mu = rng.normal(scale=rng.choice([0.1, 1.0, 3.0]), size=dim)
        v = rng.normal(size=dim)
        v /= np.linalg.norm(v)
        thr = bd.small_ball_threshold(M, np.eye(dim) / 3, v)
        probs.append(np.mean(np.abs((mu + w @ M.T) @ v) >= thr))
    C_w = bd.fourth_moment_ratio("uniform")
    return SmallBallC2(np.array(probs), bd.small_ball_bound(C_w), bd.small_ball_bound(C_w, constant=48))


@dataclass
class Corollary52:
    """Corollary 5.2 with every hidden constant set to 1.

    Attributes
    ----------
    T0 : float
        (5.3) at the reference length.
    T_needed : float
        The trajectory length (5.4) asks for.
    rows : dict
        ``T -> (eps, M_T, suboptimality bound)``.
    """

    T0: float
    T_needed: float
    rows: dict

    def table(self):
        """The numbers as text.

        Returns
        -------
        str
            ``T0``, the condition (5.4), then one line per ``T``.
        """
        lines = [f"T0 = {self.T0:.1f}; condition (5.4): T >~ {self.T_needed:.3g}"]
        for T, (eps, M, b) in self.rows.items():
            lines.append(f"T = {T:8.0f}: eps = {eps:.4f}, M_T = {M:.3g}, suboptimality bound {b:.3g}")
        return "\n".join(lines)


def corollary_5_2(true_prob, constants, sigma_eta, Ts=(1e3, 1e4, 1e5, 1e6), L_star=30, T_ref=1000):
    """``T_0``, the length condition (5.4) and the bound of Corollary 5.2 at several ``T``.

    Parameters
    ----------
    true_prob : ConstrainedLQR
        The problem on the true system (``Phi*`` and the gap ``M_T``).
    constants : dict
        ``C_x``, ``C_u``, ``rho`` of the learning controller (:func:`rate_check`).
    sigma_eta : float
        The excitation bound.
    Ts : sequence of float
        Trajectory lengths of the table.
    L_star : int
        FIR length of ``Phi*`` and of (4.2).
    T_ref : int
        ``T`` inside the logarithm of (5.3).

    Returns
    -------
    Corollary52
    """
    check_type(true_prob, "true_prob", ConstrainedLQR)
    sys_, sw = true_prob.system, true_prob.sigma_w
    n, d = sys_.n, sys_.d
    c = constants
    nrm = bd.star_norms(synthesize(true_prob, L_star))
    T0 = bd.theorem_5_1_T0(sw, sigma_eta, n, d, c["C_x"], c["C_u"], c["rho"],
                           np.linalg.norm(sys_.B, 2), 0.0, T=T_ref)
    T_needed = bd.corollary_5_2_T(T0, sw, sigma_eta, c["C_u"], n, d, nrm["K_l1"], nrm["phi_x_l1"],
                                  nrm["K_hinf"], nrm["phi_x_hinf"])
    rows = {}
    for T in Ts:
        eps = bd.corollary_5_2_eps(T, sw, sigma_eta, c["C_u"], n, d)
        M_T = robustness_gap(true_prob, bd.corollary_5_2_uncertainty(eps, n, d), L=L_star)
        rows[T] = (float(eps), float(M_T), float(bd.corollary_5_2_bound(
            T, sw, sigma_eta, c["C_u"], n, d, M_T, nrm["K_hinf"], nrm["phi_x_hinf"])))
    return Corollary52(float(T0), float(T_needed), rows)
