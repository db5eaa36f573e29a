"""Theorem 3.1 checked at scale: a controller synthesised on an estimate, checked on many true
systems of its uncertainty set, each with the exact infinite-horizon worst case over every
admissible disturbance and a simulation under the disturbance that attains it.

One :class:`SafetySetting` is one synthesis: a plant, an estimate of it (a random error on the
boundary of ``Uncertainty.uniform(eps)``, :func:`cslqr_lib.perturb`), box constraints, ``x0``,
and either the robust controller of (3.6) (``sigma_eta = 0``, ``gamma`` and ``tau`` optimised) or
the learning controller of Section 5 (``sigma_eta > 0``: it must keep the constraints for every
``||eta_k||_inf <= sigma_eta`` as well). :func:`check_setting` synthesises it and checks it on
``n_systems`` true systems ``estimate + Delta``, ``Delta`` drawn by
:func:`cslqr_lib.analysis.boundary.sample_errors` (at least half every-row-at-the-bound), and for
each records

* stability of the true closed loop (:func:`cslqr_lib.analysis.closed_loop.closed_loop`);
* the certificate ``r = max(r_x, r_u)``, ``r_x = max_{j,k} worst F_j x_k / b_j`` over all
  ``k >= 0`` and every admissible ``w`` (and ``eta``), the same for ``u``
  (:func:`cslqr_lib.theory.estimation.worst_case_peaks`, computed from the true closed loop,
  with a certified tail);
* the **normalised margin** ``1 - r``: the fraction of the constraint's right-hand side ``b_j``
  left over in the worst case; *unsafe* means unstable or margin ``< 0``;
* the simulation of :func:`cslqr_lib.analysis.adversary.simulate_worst_case`: the disturbance
  (and excitation) that maximises the worst row at its worst time, run through the controller's
  own ``step``; its value must not exceed the certificate (else the certificate is refuted) and
  should reach it (``gap = r - attained``, small).

A setting that (3.6) cannot meet (:class:`cslqr_lib.InfeasibleError`) or no solver certifies
(:class:`cslqr_lib.SolverFailedError`) is skipped and counted. :func:`run` sends the settings
through :func:`cslqr_lib.runtime.sweep.sweep` (joblib processes, or a Dask cluster through
``joblib.parallel_config(backend="dask")``, per-task checkpoints); every task's randomness comes
from its ``seed``, so results do not depend on scheduling. ``benchmarks/safety_report.py`` summarises.
"""
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import InfeasibleError, SolverFailedError
from ..model.plants import box_problem
from ..model.systems import LinearSystem, Uncertainty, perturb
from ..runtime.sweep import sweep
from ..sls.synthesis import synthesize
from .batch import worst_case_peaks
from ..validation import as_nonneg, as_positive_int, check_type
from .adversary import simulate_worst_case
from .boundary import classify, sample_errors
from .closed_loop import closed_loop
from .model_errors import shifted

REFUTE_TOL = 1e-9      # a simulated ratio above certificate + this refutes the certificate
FLAGS = ("in_budget", "on_boundary", "A_every_row", "A_both", "B_every_row", "B_both")


@dataclass(frozen=True, eq=False)
class SafetySetting:
    """One synthesis and its batch of true systems (module docstring).

    Attributes
    ----------
    plant : str
        The plant's name (reports group by it).
    A : numpy.ndarray, shape (n, n)
        The true plant's ``A`` (the estimate is a perturbation of it).
    B : numpy.ndarray, shape (n, d)
        The true plant's ``B``.
    r_x : float
        State box ``|x|_inf <= r_x``.
    r_u : float
        Input box ``|u|_inf <= r_u``.
    x0 : tuple of float
        Initial state, inside the state box.
    eps : float
        The budget ``Uncertainty.uniform(eps)``.
    sigma_eta : float
        0 for the robust controller of (3.6), else the excitation of the learning controller.
    n_systems : int
        True systems checked.
    seed : int
        Seeds the estimate (``[seed, 0]``) and the true systems (``[seed, 1]``).
    sigma_w : float
        Disturbance bound ``||w_k||_inf``.
    L : int
        FIR length.
    """

    plant: str
    A: np.ndarray
    B: np.ndarray
    r_x: float
    r_u: float
    x0: tuple
    eps: float
    sigma_eta: float
    n_systems: int
    seed: int
    sigma_w: float = 0.1
    L: int = 15

    def __post_init__(self):
        system = LinearSystem(self.A, self.B)
        object.__setattr__(self, "A", system.A)
        object.__setattr__(self, "B", system.B)
        object.__setattr__(self, "x0", tuple(float(v) for v in self.x0))
        if len(self.x0) != system.n:
            raise ValueError(f"x0 = {self.x0} has {len(self.x0)} entries; the plant has "
                             f"n = {system.n} states")
        for name in ("r_x", "r_u", "eps", "sigma_eta", "sigma_w"):
            object.__setattr__(self, name, as_nonneg(getattr(self, name), name))
        as_positive_int(self.n_systems, "n_systems")
        as_positive_int(self.L, "L")

    @property
    def kind(self):
        """``"robust"`` (3.6) or ``"learning"`` (Section 5)."""
        return "learning" if self.sigma_eta > 0 else "robust"

    @property
    def label(self):
        """A one-line description."""
        x0 = ", ".join(f"{v:.3g}" for v in self.x0)
        return (f"{self.plant} {self.kind} eps={self.eps:g} |x|<={self.r_x:g} |u|<={self.r_u:g} "
                f"x0=({x0}) sigma_eta={self.sigma_eta:g}")

    def uncertainty(self):
        """The budget ``Uncertainty.uniform(eps)``.

        Returns
        -------
        Uncertainty
        """
        return Uncertainty.uniform(self.eps)

    def estimate(self):
        """The design model: the plant minus a random error on the budget's boundary.

        Returns
        -------
        LinearSystem
        """
        return perturb(LinearSystem(self.A, self.B), self.uncertainty(),
                       rng=np.random.default_rng([self.seed, 0]))

    def problem(self):
        """The constrained LQR (2.1) on the estimate (``Q = I``, ``R = I``, boxes).

        Returns
        -------
        ConstrainedLQR
        """
        return box_problem(self.estimate(), self.r_x, self.r_u, self.sigma_w, np.array(self.x0))


@dataclass
class BatchCheck:
    """Per-system results of :func:`check_errors`, arrays of shape (m,) for m true systems.

    Attributes
    ----------
    family : numpy.ndarray of str
        The sampler family of each error (:mod:`.boundary`).
    flags : dict of str to numpy.ndarray of bool
        :func:`cslqr_lib.analysis.boundary.classify` per system (keys ``FLAGS``).
    stable : numpy.ndarray of bool
        Spectral radius of the true closed loop below 1.
    ratio_x : numpy.ndarray
        Certified ``max_{j,k} worst F_j x_k / b_j`` (``inf`` if unstable).
    ratio_u : numpy.ndarray
        The same for the inputs.
    attained : numpy.ndarray
        Simulated ratio under the worst-case inputs (``nan`` if unstable: not simulated).
    peak : numpy.ndarray
        Largest simulated ratio of any row at any time (``nan`` if unstable).
    """

    family: np.ndarray
    flags: dict
    stable: np.ndarray
    ratio_x: np.ndarray
    ratio_u: np.ndarray
    attained: np.ndarray
    peak: np.ndarray

    @property
    def margin(self):
        """``1 - max(ratio_x, ratio_u)`` per system (``-inf`` if unstable)."""
        return 1.0 - np.maximum(self.ratio_x, self.ratio_u)

    @property
    def unsafe(self):
        """Unstable or a negative margin, per system."""
        return ~self.stable | (self.margin < 0)

    @property
    def refuted(self):
        """A simulation above the certificate (by more than ``REFUTE_TOL``), per system."""
        cert = np.maximum(self.ratio_x, self.ratio_u)
        return self.stable & (np.maximum(self.attained, self.peak) > cert + REFUTE_TOL)


def check_errors(controller, problem, uncertainty, errors, sigma_eta=0.0):
    """Check one controller on the true systems ``problem.system + Delta`` (module docstring).

    Parameters
    ----------
    controller : SynthesisResult, SLSController or numpy.ndarray
        The controller designed on ``problem.system``.
    problem : ConstrainedLQR
        Its problem: the estimate, the polytopes, ``x0`` and ``sigma_w``.
    uncertainty : Uncertainty
        The budget the errors are classified against (:func:`.boundary.classify`).
    errors : list of (str, numpy.ndarray, numpy.ndarray)
        ``(family, Delta_A (n, n), Delta_B (n, d))``, as from :func:`.boundary.sample_errors`.
    sigma_eta : float
        Excitation bound checked with the disturbances (0: none).

    Returns
    -------
    BatchCheck

    Raises
    ------
    TypeError
        When ``uncertainty`` is not an Uncertainty.
    ValueError
        When ``errors`` is empty.
    """
    check_type(uncertainty, "uncertainty", Uncertainty)
    if len(errors) == 0:
        raise ValueError("errors is empty; pass at least one (family, Delta_A, Delta_B)")
    sigma_eta = as_nonneg(sigma_eta, "sigma_eta")
    p = problem
    rows = []
    for family, dA, dB in errors:
        true = shifted(p.system, dA, dB)
        flags = classify(dA, dB, uncertainty)
        stable = closed_loop(controller, true).is_stable
        rx, ru = worst_case_peaks(controller, true, p.X, p.U, p.x0, p.sigma_w, sigma_eta)
        hit = top = np.nan
        if stable:
            sim = simulate_worst_case(controller, true, p.X, p.U, p.x0, p.sigma_w, sigma_eta)
            hit, top = sim.ratio, sim.peak
        rows.append((family, flags, stable, rx, ru, hit, top))
    return BatchCheck(family=np.array([r[0] for r in rows]),
                      flags={k: np.array([r[1][k] for r in rows]) for k in FLAGS},
                      stable=np.array([r[2] for r in rows]),
                      ratio_x=np.array([r[3] for r in rows], float),
                      ratio_u=np.array([r[4] for r in rows], float),
                      attained=np.array([r[5] for r in rows], float),
                      peak=np.array([r[6] for r in rows], float))


@dataclass
class SettingResult:
    """What :func:`check_setting` found for one setting.

    Attributes
    ----------
    setting : SafetySetting
        The setting.
    status : str
        ``"ok"``, ``"infeasible"`` (InfeasibleError) or ``"solver failed"`` (SolverFailedError).
    message : str
        First line of the error for a skipped setting, else ``""``.
    check : BatchCheck or None
        The per-system results (``None`` when skipped).
    tau : float
        The synthesis' ``tau`` (``nan`` when skipped).
    gamma : float
        The synthesis' ``gamma`` (``nan`` when skipped).
    warnings : list of str
        Warnings the synthesis raised (e.g. a cut gap).
    synth_seconds : float
        Time of the synthesis.
    check_seconds : float
        Time of the checks.
    """

    setting: SafetySetting
    status: str
    message: str = ""
    check: BatchCheck = None
    tau: float = float("nan")
    gamma: float = float("nan")
    warnings: list = field(default_factory=list)
    synth_seconds: float = 0.0
    check_seconds: float = 0.0


def check_setting(setting):
    """Synthesise the controller of one setting and check it on its true systems.

    Parameters
    ----------
    setting : SafetySetting
        What to synthesise and how many true systems to check.

    Returns
    -------
    SettingResult
        Status ``"infeasible"`` or ``"solver failed"`` (no check) when the synthesis raises.

    Raises
    ------
    TypeError
        When ``setting`` is not a SafetySetting.
    """
    check_type(setting, "setting", SafetySetting)
    t0 = time.perf_counter()
    prob, unc = setting.problem(), setting.uncertainty()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = synthesize(prob, setting.L, uncertainty=unc, sigma_eta=setting.sigma_eta)
        except (InfeasibleError, SolverFailedError) as exc:
            status = "infeasible" if isinstance(exc, InfeasibleError) else "solver failed"
            return SettingResult(setting, status, str(exc).strip().splitlines()[0],
                                 synth_seconds=time.perf_counter() - t0)
    t1 = time.perf_counter()
    errors = sample_errors(prob.system, unc, setting.n_systems,
                           np.random.default_rng([setting.seed, 1]))
    check = check_errors(res, prob, unc, errors, setting.sigma_eta)
    return SettingResult(setting, "ok", check=check, tau=float(res.tau), gamma=float(res.gamma),
                         warnings=[str(w.message).splitlines()[0] for w in caught],
                         synth_seconds=t1 - t0, check_seconds=time.perf_counter() - t1)


def run(settings, n_jobs=None, checkpoint=None, desc="safety"):
    """:func:`check_setting` for every setting, through the project's sweep.

    Parameters
    ----------
    settings : list of SafetySetting
        One task each.
    n_jobs : int or None
        Workers (``None``: the sweep's default, or the enclosing ``parallel_config``).
    checkpoint : str, os.PathLike or None
        Checkpoint folder of the sweep (a killed run resumes); ``None``: none.
    desc : str
        Progress bar label.

    Returns
    -------
    list of SettingResult
        In the order of ``settings``.
    """
    return sweep(check_setting, [(s,) for s in settings], desc, n_jobs=n_jobs,
                 checkpoint=checkpoint)
