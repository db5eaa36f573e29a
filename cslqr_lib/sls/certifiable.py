"""Where the certificate exists: the largest uniform model error ``eps`` (all four budgets of
:meth:`cslqr_lib.Uncertainty.uniform` equal to it, or a budget of another fixed shape scaled
by it, ``budget.times(eps)``) for which the robust FIR problem (3.6) has a solution, by
bisection with a certified design on one side and a proof of infeasibility on the other.

Why bisection is sound: the feasible set of (3.6) shrinks as ``eps`` grows. For fixed
responses, ``tau`` and ``gamma``, every constraint that involves ``eps`` gets harder with it
(the L1 term ``eps ||Phi_x||_L1 + eps ||Phi_u||_L1 + ||V||_inf <= tau`` and the H-infinity
term ``sqrt2 eps ||[Phi_x; Phi_u]||_Hinf + ||V||_2 <= gamma``), and the polytope tightening
depends on ``tau`` only. So a design certified at ``eps`` is one at every smaller ``eps``,
and a proof at ``eps`` covers every larger one.

What proves infeasibility, cheapest first:

* ``eps eps_A_inf >= 1`` (``eps >= 1`` for the uniform budget): ``Phi_x(1) = I`` makes the L1
  term at least ``eps eps_A_inf`` (arithmetic);
* :func:`cslqr_lib.sls.diagnose.smallest_tau` ``>= 1``: the linear program over the dynamics
  alone (3.4), nondecreasing in ``eps`` (a minimum of nondecreasing functions); its
  threshold is located first by bisection on the LP;
* otherwise the probe itself, :func:`feasible_design`: its
  :class:`cslqr_lib.InfeasibleError` carries the proof (``.proof``) and the binding family
  (``.family``), the same as :func:`cslqr_lib.synthesize` would raise (the relaxation
  ``R(tau_min, 1)`` of the whole window proven infeasible, or the window covered by intervals
  whose relaxations ``R(a, b)`` are proven infeasible, :func:`cslqr_lib.sls.search.locate_window`);
  a :class:`cslqr_lib.SearchInconclusiveError` (or any other
  :class:`cslqr_lib.SolverFailedError`) proves nothing and is recorded as *unsettled* (the
  bracket above it is then not proven, :attr:`CertifiableEps.proven`);
* at ``eps = 0`` itself (:meth:`cslqr_lib.Uncertainty.uniform` ``(0)``: (3.6) at its limit
  ``eps -> 0``, the tail ``V`` free), tried once when a probe finds even the nominal problem
  infeasible (family ``"... (nominal) ..."``) or when no design is found down to
  ``EPS_FLOOR``: infeasibility there is infeasibility at every ``eps >= 0`` (the same
  monotonicity), and the result is then *proven* with ``eps = eps_infeasible = 0``: no
  model error at all can be certified at this ``L`` from this ``x0``.

What each probe establishes. The bisection needs one bit per ``eps``, so a probe is a
feasibility probe (:func:`feasible_design`), the tau search of
:func:`cslqr_lib.synthesize` stopped at its first certified point: *certified* means a design
of (3.6) at that ``eps`` whose certificate was checked (``l1 <= tau``, a certified
``gamma < 1``, the polytopes re-checked by numpy: :mod:`cslqr_lib.sls.loop`), at some ``tau``
that need not be the best; *infeasible* means the proof above; *unsettled* means neither. The
classification is the one a full synthesis gives (a design at any ``tau`` is a design; a
proof covers every ``tau``; only where solvers fail can the two differ, and a failure is never
read as a proof), only cheaper: no minimisation over ``tau`` after the first certified point,
cut loops stopped at the relaxations' tolerance (every point returned is certified whatever
the tolerance), no tight final solve, and far above the edge usually one relaxation instead of
a dozen exact evaluations. The design kept at the certified end :attr:`CertifiableEps.eps` is
then optimised once by :func:`cslqr_lib.synthesize` at that ``eps`` (:attr:`CertifiableEps.design`
is the optimised design there; should that synthesis fail, the probe's certified design is
kept and :attr:`CertifiableEps.optimised` is False). ``optimise_probes=True`` makes every probe
a full :func:`cslqr_lib.synthesize` instead (the earlier behaviour, for comparison:
``benchmarks/plants.py --part probes``): the same bracket, slower.
"""
import math
import time
from dataclasses import dataclass, field

from ..errors import InfeasibleError, SolverFailedError
from ..model.problem import ConstrainedLQR
from ..model.systems import Uncertainty
from ..validation import (MAX_FIR_LENGTH, as_bool, as_nonneg, as_positive_int, as_real,
                          check_type)
from .diagnose import smallest_tau
from .synthesis import Design, SynthesisResult, optimise_tau, synthesize

RTOL = 0.04             # bracket: eps_infeasible <= (1 + RTOL) eps when proven
LP_RTOL = 1e-3          # the threshold of smallest_tau = 1, this close
EPS_FLOOR = 1e-9        # below this no certificate is looked for
STEP_DOWN = 8.0         # from the L1 threshold down, this factor a probe, to the first design
MAX_PROBES = 16         # syntheses at most


@dataclass(frozen=True, eq=False)
class CertifiableEps:
    """The result of :func:`largest_certifiable_eps`.

    Attributes
    ----------
    eps : float
        The largest ``eps`` found with a certified design (0.0 when none was found down to
        ``EPS_FLOOR``).
    eps_infeasible : float
        The smallest ``eps`` at which (3.6) is proven infeasible (0.0 when it is proven
        infeasible at ``eps = 0``, :attr:`nowhere`).
    design : SynthesisResult or None
        The certified design at :attr:`eps`, optimised over ``tau`` and ``gamma`` by
        :func:`cslqr_lib.synthesize` at that ``eps`` (see :attr:`optimised`).
    family : str
        The constraint family that binds at :attr:`eps_infeasible` (the
        :class:`cslqr_lib.InfeasibleError`'s ``family``).
    proof : str
        What proves infeasibility at :attr:`eps_infeasible`.
    proven : bool
        Whether nothing in ``(eps, eps_infeasible)`` was left unsettled, and
        ``eps_infeasible <= (1 + rtol) eps``; or (3.6) is proven infeasible at ``eps = 0``.
    unsettled : tuple of float
        Values of ``eps`` where synthesize could neither certify a design nor prove
        infeasibility (:class:`cslqr_lib.SearchInconclusiveError`).
    eps_l1 : float
        The smallest ``eps`` found at which ``smallest_tau >= 1`` (the L1 family alone).
    L : int
    sigma_eta : float
    probes : tuple of (float, str, float)
        Every probe tried (module docstring): ``(eps, "certified" | "infeasible" |
        "unsettled", seconds)`` (a design certified at ``eps = 0`` certifies no model error
        and is not kept).
    budget : Uncertainty
        The budgets at ``eps = 1``: the design at :attr:`eps` is for ``budget.times(eps)``.
    optimised : bool
        Whether :attr:`design` is :func:`cslqr_lib.synthesize`'s optimised design at :attr:`eps`
        (False: that synthesis failed and the feasibility probe's certified design, at a
        ``tau`` not optimised, is kept; also False without a design).
    optimise_seconds : float
        Wall time of that final synthesis (0 without one).
    """

    eps: float
    eps_infeasible: float
    design: SynthesisResult
    family: str
    proof: str
    proven: bool
    unsettled: tuple
    eps_l1: float
    L: int
    sigma_eta: float
    probes: tuple = field(default=())
    budget: Uncertainty = field(default_factory=lambda: Uncertainty.uniform(1.0))
    optimised: bool = False
    optimise_seconds: float = 0.0

    @property
    def ratio(self):
        """``eps_infeasible / eps`` (``inf`` without a design): the width of the bracket."""
        return self.eps_infeasible / self.eps if self.eps > 0 else math.inf

    @property
    def nowhere(self):
        """Whether (3.6) is proven infeasible at ``eps = 0`` (so at every ``eps``): then
        ``eps = eps_infeasible = 0`` and there is no design."""
        return self.eps_infeasible == 0.0

    def __repr__(self):
        if self.nowhere:
            return (f"CertifiableEps(no eps certified: (3.6) proven infeasible at eps = 0 "
                    f"[{self.family}], L={self.L}, sigma_eta={self.sigma_eta:g}, proven)")
        state = "proven" if self.proven else (
            f"NOT proven: unsettled at {', '.join(f'{u:.3g}' for u in self.unsettled)}"
            if self.unsettled else "NOT proven: bracket wider than asked")
        return (f"CertifiableEps(eps={self.eps:.4g} certified, infeasible at "
                f"{self.eps_infeasible:.4g} [{self.family}], L={self.L}, "
                f"sigma_eta={self.sigma_eta:g}, {state})")


def _budget(budget):
    """The shape of the budget (``Uncertainty.uniform(1)`` by default) and the ``eps`` at which
    ``Phi_x(1) = I`` alone makes the L1 term 1."""
    if budget is None:
        return Uncertainty.uniform(1.0), 1.0
    check_type(budget, "budget", Uncertainty)
    if not budget.eps_A_inf > 0:
        raise ValueError("budget.eps_A_inf must be > 0 (the L1 family's edge is found from "
                         "eps_A_inf; a budget without one has no L1 edge)")
    return budget, 1.0 / budget.eps_A_inf


def l1_edge(prob, L, budget=None):
    """The smallest ``eps`` (within ``LP_RTOL``) at which ``smallest_tau >= 1``: above it the
    L1 family of (3.6) alone is infeasible, whatever the constraint sets, noise and ``x0``
    (only the model ``(A, B)`` and ``L`` enter).

    ``t(eps) = smallest_tau`` is a minimum over the responses of functions affine in ``eps``,
    hence concave, and ``t(0) >= 0``: the chord gives ``t(e) >= (e / h) t(h)`` for
    ``e <= h``, so ``h' = h / t(h)`` still has ``t(h') >= 1``. The iteration from ``h = 1``
    (where ``t >= 1`` because ``Phi_x(1) = I``) decreases to the edge (in one step where
    ``t`` is linear); each ``h`` is checked by its own LP.

    Parameters
    ----------
    prob : ConstrainedLQR
        Only its system is used.
    L : int
        FIR length.
    budget : Uncertainty or None
        The budgets at ``eps = 1`` (``None``: all four 1); the edge is in units of it.

    Returns
    -------
    (float, float)
        The edge found and ``smallest_tau`` there (``>= 1``).
    """
    budget, h = _budget(budget)
    try:
        t = smallest_tau(prob, budget.times(h), L)
    except SolverFailedError:           # h is proven by arithmetic all the same
        return h, 1.0
    for _ in range(40):
        if t <= 1 + LP_RTOL or h / t < EPS_FLOOR:
            break
        # At h / t the chord says t >= 1; the LP may miss that by its own tolerance (or not
        # solve): then a little above, and else keep the last point it proved.
        found = None
        for widen in (1.0, 1 + LP_RTOL, 1 + 10 * LP_RTOL):
            try:
                t_next = smallest_tau(prob, budget.times(h / t * widen), L)
            except SolverFailedError:
                continue
            if t_next >= 1:
                found = (h / t * widen, t_next)
                break
        if found is None or found[0] >= h:
            break
        h, t = found
    return h, t


def feasible_design(prob, L, uncertainty, sigma_eta=0.0):
    """One probe of the bisection (module docstring): whether the robust FIR problem (3.6)
    (``gamma`` and ``tau`` free) is feasible, by the tau search of :func:`synthesize` stopped at
    its first certified point (:func:`cslqr_lib.sls.synthesis.optimise_tau` with
    ``stop_at_first_feasible``), without the tight final solve.

    Parameters
    ----------
    prob : ConstrainedLQR
    L : int
        FIR length, in ``[1, MAX_FIR_LENGTH]``.
    uncertainty : Uncertainty
        The model-error budget.
    sigma_eta : float
        Excitation of Section 5's learning controller (0: the controller of (3.6)).

    Returns
    -------
    SynthesisResult
        A certified design of (3.6) (``l1 <= tau``, a certified ``gamma < 1``: Theorem 3.1
        applies) whose ``bound`` is not minimised over ``tau``
        (``info["tau_search"]["stop"] == "first feasible"``).

    Raises
    ------
    InfeasibleError
        With ``proof`` and ``family``, as :func:`synthesize` raises it (the message without its
        "increase L" advice).
    SolverFailedError
        (:class:`cslqr_lib.SearchInconclusiveError`) when neither a design nor a proof was
        found.
    """
    check_type(prob, "prob", ConstrainedLQR)
    check_type(uncertainty, "uncertainty", Uncertainty)
    design = Design(prob, as_positive_int(L, "L", MAX_FIR_LENGTH), uncertainty,
                    as_nonneg(sigma_eta, "sigma_eta"))
    if design.program.bank is not None:
        design.program.bank.clear()            # from the same cuts as a synthesis
    return optimise_tau(design, None, stop_at_first_feasible=True)


def largest_certifiable_eps(prob, L, sigma_eta=0.0, rtol=RTOL, max_probes=MAX_PROBES,
                            budget=None, optimise_probes=False, progress=None):
    """The largest uniform model error ``eps`` for which the robust FIR problem (3.6) of
    length ``L`` is feasible (a certified controller exists, Theorem 3.1), bracketed by a
    certified design and a proof of infeasibility (module docstring).

    Parameters
    ----------
    prob : ConstrainedLQR
        Designed on ``prob.system``.
    L : int
        FIR length, in ``[1, MAX_FIR_LENGTH]``.
    sigma_eta : float
        Excitation of Section 5's learning controller (0: the controller of (3.6)).
    rtol : float
        Stop when ``eps_infeasible <= (1 + rtol) eps``; in ``[1e-4, 1]``.
    max_probes : int
        At most this many probes (each a feasibility probe, module docstring; the one at
        ``eps = 0`` included; the final optimising synthesis at :attr:`CertifiableEps.eps` is
        not counted), in ``[1, 100]``.
    budget : Uncertainty or None
        The shape of the model error: the design at ``eps`` is for ``budget.times(eps)``
        (``None``: ``Uncertainty.uniform(eps)``). For example the user's uniform budget seen in
        scaled coordinates, ``Scaling.uncertainty(Uncertainty.uniform(1))``: then ``eps`` is in
        the user's units.
    optimise_probes : bool
        Every probe a full :func:`synthesize` (optimised over ``tau``) instead of a feasibility
        probe: the earlier behaviour, the same bracket at a higher cost (for comparison).
    progress : callable or None
        Called after the L1 edge with ``(eps_l1, "L1 edge", seconds)`` and after every probe
        with its entry of :attr:`CertifiableEps.probes` (long runs print them as they come).

    Returns
    -------
    CertifiableEps
        ``.eps`` the certified end (with ``.design``), ``.eps_infeasible`` the proven end
        (with ``.family`` and ``.proof``); ``.proven`` is False when a probe was unsettled
        inside the bracket. ``.nowhere``: (3.6) proven infeasible at ``eps = 0`` (so
        ``eps = eps_infeasible = 0``).

    Raises
    ------
    TypeError, ValueError
        For bad arguments, before any solve.
    SolverFailedError
        Never: an unsolved linear program :func:`smallest_tau` leaves the L1 edge at the last
        point it proved, and a synthesis that neither certifies nor proves
        (:class:`cslqr_lib.SearchInconclusiveError`, or every solver failing) is recorded as
        unsettled.
    """
    check_type(prob, "prob", ConstrainedLQR)
    L = as_positive_int(L, "L", MAX_FIR_LENGTH)
    sigma_eta = as_nonneg(sigma_eta, "sigma_eta")
    rtol = as_real(rtol, "rtol", 1e-4, 1.0)
    max_probes = as_positive_int(max_probes, "max_probes", 100)
    optimise_probes = as_bool(optimise_probes, "optimise_probes")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be a callable or None, got {type(progress).__name__}")
    report = progress or (lambda entry: None)
    start = time.perf_counter()
    engine = synthesize if optimise_probes else feasible_design
    shape, _ = _budget(budget)
    eps_l1, tau_l1 = l1_edge(prob, L, shape)
    report((eps_l1, "L1 edge", time.perf_counter() - start))
    hi, family = eps_l1, "L1 robustness (tau)"
    proof = (f"the linear program smallest_tau: the smallest L1 term is {tau_l1:.6g} >= 1 at "
             f"eps = {eps_l1:.6g}, L = {L}")
    lo, design, unsettled, probes = 0.0, None, [], []

    def probe(eps):
        nonlocal hi, family, proof, lo, design
        start = time.perf_counter()
        try:
            res = engine(prob, L, uncertainty=shape.times(eps), sigma_eta=sigma_eta)
        except InfeasibleError as exc:
            hi, family, proof, outcome = eps, exc.family, exc.proof, "infeasible"
        except SolverFailedError:       # SearchInconclusiveError, or every solver failed
            unsettled.append(eps)
            outcome = "unsettled"
        else:
            lo, design, outcome = eps, res, "certified"
        probes.append((eps, outcome, time.perf_counter() - start))
        report(probes[-1])
        return outcome

    def settle_at_zero():
        """(3.6) at eps = 0: infeasible there means infeasible everywhere (module docstring)."""
        nonlocal hi, family, proof
        start, outcome = time.perf_counter(), "certified"
        try:
            engine(prob, L, uncertainty=shape.times(0.0), sigma_eta=sigma_eta)
        except InfeasibleError as exc:
            hi, family, proof, outcome = 0.0, exc.family, exc.proof, "infeasible"
        except SolverFailedError:
            outcome = "unsettled"
        probes.append((0.0, outcome, time.perf_counter() - start))
        report(probes[-1])
        return outcome == "infeasible"

    eps, zero_tried = hi / (1 + rtol) ** 0.5, False
    while design is None and eps >= EPS_FLOOR and len(probes) < max_probes:
        outcome = probe(eps)
        if (outcome == "infeasible" and "(nominal)" in family and not zero_tried
                and len(probes) < max_probes):
            zero_tried = True
            if settle_at_zero():
                break
        if outcome != "certified":                   # down to the first certified design
            eps = min([eps, hi] + unsettled) / STEP_DOWN
    if design is None and hi > 0 and not zero_tried and len(probes) < max_probes:
        settle_at_zero()
    while design is not None and len(probes) < max_probes:
        # The bracket (lo, hi) with the unsettled points inside split it; shrink the wider of
        # its two end gaps (lo, first unsettled) and (last unsettled, hi) by a geometric mid.
        inside = sorted(u for u in unsettled if lo < u < hi)
        gaps = [(lo, inside[0] if inside else hi), (inside[-1] if inside else lo, hi)]
        a, b = max(gaps, key=lambda g: g[1] / g[0])
        if b <= (1 + rtol) * a:
            break
        probe(math.sqrt(a * b))
    if design is None:
        lo = 0.0
    optimised, optimise_seconds = optimise_probes and design is not None, 0.0
    if design is not None and not optimise_probes:
        start = time.perf_counter()
        try:        # the probe's design is certified; this one is also optimised over tau
            design, optimised = synthesize(prob, L, uncertainty=shape.times(lo),
                                           sigma_eta=sigma_eta), True
        except (InfeasibleError, SolverFailedError):
            pass    # a solver's slip against a certified point: keep the probe's design
        optimise_seconds = time.perf_counter() - start
    bracketed = design is not None and hi <= (1 + rtol) * lo * (1 + 1e-12) and not any(
        lo < u < hi for u in unsettled)
    proven = bracketed or hi == 0.0
    return CertifiableEps(eps=lo, eps_infeasible=hi, design=design, family=family, proof=proof,
                          proven=proven, unsettled=tuple(sorted(unsettled)), eps_l1=eps_l1, L=L,
                          sigma_eta=sigma_eta, probes=tuple(probes), budget=shape,
                          optimised=optimised, optimise_seconds=optimise_seconds)


__all__ = ["CertifiableEps", "feasible_design", "l1_edge", "largest_certifiable_eps"]
