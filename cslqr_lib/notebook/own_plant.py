"""The back end of notebook 09 ("Your own plant") and of ``benchmarks/plants.py``: where the
certificate of Theorem 3.1 exists on the plant library (:mod:`cslqr_lib.model.plants`).

* :func:`library`: the plants, their sizes, sample times and sources;
* :func:`row`: one line of the table (the largest certifiable ``eps`` of (3.6) by
  :func:`cslqr_lib.largest_certifiable_eps`, its proven-infeasible end and binding family, the
  L1 edge :func:`cslqr_lib.sls.certifiable.l1_edge` and ``smallest_tau`` at ``eps = 0.01``);
* re-exported from :mod:`.plant_checks` (issue 17's checks): :func:`done_when`, the check of that eps (a certified design at ``0.95 eps``, a proof
  of infeasibility at ``1.05 eps``);
* :func:`optimum_check`: ``J*`` (:func:`cslqr_lib.sls.optimum.constrained_optimum`) against
  the true cost of every controller designed for the plant, and (3.6) at ``eps = 1e-9``
  against its limit ``eps = 0``;
* :func:`conservatism`: the certified eps against the sampled-safe eps of the certified and
  the nominal design and against the additive reduction's largest eps (Appendix B);
* :func:`laplacian_loop`: the safe learning loop on the graph Laplacian;
* :func:`certmap`: the largest certifiable ``eps`` of one plant over ``L``, ``sigma_w`` or
  ``||x0||_inf``, one factor at a time;
* :func:`l1_edges`: the L1 edge over ``L`` (only ``(A, B)`` and ``L`` enter it: no box, noise
  level or initial condition can move it).
"""
import time
from dataclasses import dataclass

import numpy as np

from ..learning.safe_loop import safe_learning_loop
from ..model import plants
from ..model.scaling import Scaling
from ..model.systems import Uncertainty, perturb
from ..sls.certifiable import CertifiableEps, l1_edge, largest_certifiable_eps
from ..sls.diagnose import smallest_tau
from .plant_checks import (CONSERVATISM_HEADER, DONE_HEADER, LIMIT_EPS, OPTIMUM_HEADER,
                           Conservatism, DoneWhen, OptimumCheck, conservatism, done_when,
                           optimum_check)

EPS_REF = 0.01          # the reference eps of the table's smallest_tau column
HEADER = ("| plant | n | d | L | largest certified eps | proven infeasible at | proven | binding "
          "family there | L1 edge | smallest_tau at eps = 0.01 | syntheses | seconds |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|")


def library():
    """The plant library, one line each.

    Returns
    -------
    list of tuple
        ``(name, n, d, dt or None, source)``.
    """
    return [(p.name, p.n, p.d, p.dt, p.source) for p in (plants.plant(k) for k in plants.PLANTS)]


@dataclass(frozen=True, eq=False)
class Row:
    """One plant of the table.

    Attributes
    ----------
    name : str
    n, d, L : int
    result : CertifiableEps
    tau_ref : float
        ``smallest_tau`` at ``eps = EPS_REF``.
    seconds : float
        Wall time of :func:`cslqr_lib.largest_certifiable_eps`.
    """

    name: str
    n: int
    d: int
    L: int
    result: CertifiableEps
    tau_ref: float
    seconds: float

    def markdown(self):
        """The row as a line of :data:`HEADER`'s markdown table.

        Returns
        -------
        str
        """
        r = self.result
        status = "yes" if r.proven else (
            "no: unsettled at " + ", ".join(f"{u:.3g}" for u in r.unsettled)
            if r.unsettled else "no: bracket wider")
        return (f"| {self.name} | {self.n} | {self.d} | {self.L} | {r.eps:.3g} | "
                f"{r.eps_infeasible:.3g} | {status} | {r.family} | {r.eps_l1:.3g} | "
                f"{self.tau_ref:.3g} | {len(r.probes)} | {self.seconds:.0f} |")


def row(name, L, rtol=0.04, max_probes=16, progress=None):
    """The table's line for library plant ``name`` (its own boxes, noise, weights and ``x0``).

    Parameters
    ----------
    name : str
        A key of :data:`cslqr_lib.model.plants.PLANTS`.
    L : int
        FIR length.
    rtol : float
        Passed to :func:`cslqr_lib.largest_certifiable_eps`.
    max_probes : int
        Passed to :func:`cslqr_lib.largest_certifiable_eps`.
    progress : callable or None
        Passed to :func:`cslqr_lib.largest_certifiable_eps` (called after each probe).

    Returns
    -------
    Row
    """
    p = plants.plant(name)
    prob = p.problem()
    tau_ref = smallest_tau(prob, Uncertainty.uniform(EPS_REF), L)
    start = time.perf_counter()
    r = largest_certifiable_eps(prob, L, rtol=rtol, max_probes=max_probes, progress=progress)
    return Row(name, p.n, p.d, L, r, tau_ref, time.perf_counter() - start)


def laplacian_loop(fast, prior_eps=0.1, seed=1):
    """Notebook 09's safe learning loop on the graph Laplacian
    (:func:`cslqr_lib.model.plants.graph_laplacian`): a prior ``Uncertainty.uniform(prior_eps)``
    around an estimate drawn inside it (:func:`cslqr_lib.perturb`, ``default_rng(seed)``),
    ``sigma_eta = 0.05``; fast: ``L = 3``, two episodes of 100 steps, 50 bootstrap replicates;
    paper scale: ``L = 15``, four of 400, 200.

    Parameters
    ----------
    fast : bool
        Fast mode.
    prior_eps : float
        The prior budget (below the plant's certified eps, about 0.16).
    seed : int
        Seed of the estimate's error (the loop's own randomness is ``rng=0``).

    Returns
    -------
    LearningHistory
    """
    lap = plants.graph_laplacian()
    prior = Uncertainty.uniform(prior_eps)
    estimate = perturb(lap.system, prior, rng=np.random.default_rng(seed))
    L, episodes, T, n_boot = (3, 2, 100, 50) if fast else (15, 4, 400, 200)
    return safe_learning_loop(lap.system, lap.problem(system=estimate), prior, L=L,
                              sigma_eta=0.05, episodes=episodes, T=T, rng=0, n_boot=n_boot)


def certmap(name, factor, values, L=15, rtol=0.04):
    """The largest certifiable ``eps`` of plant ``name`` as one factor moves, the others at the
    plant's own values.

    Parameters
    ----------
    name : str
        A library plant.
    factor : {"L", "sigma_w", "x0"}
        ``"x0"``: ``x0 = a * x0_ref / ||x0_ref||_inf`` for each ``a`` in ``values`` (the first
        coordinate's direction when ``x0_ref = 0``).
    values : sequence of float
        The factor's values.
    L : int
        FIR length when ``factor`` is not ``"L"``.
    rtol : float
        Passed to :func:`cslqr_lib.largest_certifiable_eps`.

    Returns
    -------
    list of (float, CertifiableEps)
    """
    if factor not in ("L", "sigma_w", "x0"):
        raise ValueError(f"factor must be 'L', 'sigma_w' or 'x0', got {factor!r}")
    p = plants.plant(name)
    top = float(np.max(np.abs(p.x0)))
    direction = p.x0 / top if top > 0 else np.eye(p.n)[0]
    out = []
    for v in values:
        if factor == "L":
            prob, length = p.problem(), int(v)
        elif factor == "sigma_w":
            prob, length = p.problem(sigma_w=v), L
        else:
            prob, length = p.problem(x0=v * direction), L
        out.append((v, largest_certifiable_eps(prob, length, rtol=rtol)))
    return out


def scaled(name, L, x0=None, rtol=0.04):
    """The largest certifiable ``eps`` of plant ``name`` in its own units and with the
    coordinates scaled to unit boxes (:class:`cslqr_lib.Scaling`), for two statements of the
    budget.

    Parameters
    ----------
    name : str
        A library plant.
    L : int
        FIR length.
    x0 : array_like, shape (n,), or None
        Initial condition (``None``: the plant's reference ``x0``).
    rtol : float
        Passed to :func:`cslqr_lib.largest_certifiable_eps`.

    Returns
    -------
    dict
        ``"user"``: the problem as it is; ``"scaled, user's budget"``: the scaled problem for
        the user's uniform budget mapped soundly (``eps`` in the user's units, the certificate
        is the user's); ``"scaled, scaled budget"``: a uniform budget stated in the scaled
        units (another set of true systems: a budget identified on scaled data). Each a
        :class:`CertifiableEps`; and ``"scaling"``, the :class:`cslqr_lib.Scaling`.
    """
    prob = plants.plant(name).problem(x0=x0)
    sc = Scaling.from_boxes(prob)
    z = sc.problem(prob)
    return {"scaling": sc,
            "user": largest_certifiable_eps(prob, L, rtol=rtol),
            "scaled, user's budget": largest_certifiable_eps(
                z, L, rtol=rtol, budget=sc.uncertainty(Uncertainty.uniform(1.0))),
            "scaled, scaled budget": largest_certifiable_eps(z, L, rtol=rtol)}


def l1_edges(name, Ls):
    """The L1 edge (the smallest ``eps`` with ``smallest_tau >= 1``) of plant ``name`` for each
    FIR length.

    Parameters
    ----------
    name : str
        A library plant.
    Ls : sequence of int

    Returns
    -------
    list of (int, float)
    """
    prob = plants.plant(name).problem()
    return [(L, l1_edge(prob, L)[0]) for L in Ls]


__all__ = ["CONSERVATISM_HEADER", "Conservatism", "DONE_HEADER", "DoneWhen", "HEADER",
           "LIMIT_EPS", "OPTIMUM_HEADER", "OptimumCheck", "Row", "certmap", "conservatism", "done_when",
           "laplacian_loop", "optimum_check", "l1_edges", "library", "row", "scaled"]
