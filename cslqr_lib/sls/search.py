"""The one-dimensional search over ``tau`` of the outer minimisation (4.1), shared by the
synthesis and the largest-excitation program (Figure 2b).

The paper's footnote to (4.1) says the objective is unimodal in ``tau``. Measured, it is
typically smooth on each side of the minimiser with a kink there, and very steep near the edges
of the feasible window (on Section 6's double integrator at ``eps = 0.05699``, ``L = 20``, the
window is about ``[0.8458, 0.8512]``, the value falls from 1519 to 311 at ``tau = 0.85`` and rises
to 1150 at 0.851). A secant method on the slope creeps towards such a kink, and a bracket kept by
the slopes' signs alone loses the minimiser when a slope is missing (a cut loop that ended at its
round limit gives none). So each evaluation returns its certified value, the cut relaxation's
lower bound and the slope the duals give (envelope theorem, :mod:`cslqr_lib.sls.loop`), and the
next point is where the lower model of :mod:`cslqr_lib.sls.tau_model` (secants of the values,
and the slopes the values do not contradict) says the value may be lowest: typically 3 to 8
convex programs. Where the slope is zero (neither the L1 constraint nor the tightening binds),
the tangent is flat and the search stops at once: the point is optimal for every ``tau`` (the
problem there equals the one with those constraints removed). What the result guarantees is
stated by :func:`minimise_over_tau` (the best point evaluated, always; a global optimum to
``ftol`` only where the value is convex on the window, which is checked on the data, not proven).

Infeasible evaluations (``inf``) bound the feasible window; if the first point is infeasible the
points :data:`PROBES` (fractions of ``[tau_min, 1)``) are tried towards ``tau_min`` first (a large
tightening ``tau/(1-tau)`` is the usual cause, and the feasible window can be very narrow just
above ``tau_min``), then above the start.

Probes are points, and a window narrower than their spacing can lie between two of them. When
no probe is feasible, :func:`locate_window` covers ``[tau_min, 1]`` by intervals and settles each
one with a convex relaxation: if (3.6) is feasible at some ``tau`` in ``[a, b]``, the same
response satisfies the L1 constraint at level ``b`` (the L1 term is at most ``tau <= b``) and
the tightening at ``a`` (``c(tau) = tau/(1-tau)`` grows with ``tau`` and multiplies a
nonnegative norm, so ``c(a) <= c(tau)`` only loosens it). That program, ``R(a, b)``, is the same
compiled program with other numbers. ``R(a, b)`` infeasible proves ``[a, b]`` empty; otherwise
the exact program is tried at the midpoint and the interval split there. Either a
feasible ``tau`` is found, or every interval is proven empty (then infeasibility is proven for
all of ``[tau_min, 1)``), or intervals shorter than the resolution remain unsettled (then
nothing is claimed).

The same pieces decide feasibility alone, with the same proofs (:meth:`TauSearch.run` with
``stop_at_first_feasible``, the probes of :func:`cslqr_lib.largest_certifiable_eps`).

:class:`TauSearch` is the one closure both searches minimise: the exact program of one design at
``tau`` (a certified :class:`cslqr_lib.sls.loop.Point`, or ``inf`` when a solver proves it
infeasible or every solver fails) and its relaxation ``R(a, b)``, with the probes, the window
proof and the restart from a ``tau`` the window found, in that order.
"""
import dataclasses
import functools
import math
from dataclasses import dataclass, field

from ..errors import SolverFailedError
from . import tau_model
from .solver import ProvenInfeasible

SEARCH_RTOL = 1e-3    # relative tolerance of the solves inside the tau search
RELAX_RTOL = 1e-2     # ... and of the relaxations that settle the feasible window
FEASIBLE_RTOL = 1e3   # ... and of every solve of a feasibility probe (any certified point)
WHOLE_ROUNDS = 3      # cut rounds given to R(tau_min, 1), the feasibility probe's shortcut
START = 0.3                   # first evaluation at tau_min + START (1 - tau_min)
XTOL = 1e-4                   # resolution of the search, relative to 1 - tau_min
PROBES = (0.1, 0.03, 0.01, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 0.6, 0.85)
FEASIBLE_CUTS = (0.1, 0.6, 0.85)  # a feasibility probe's cuts (PROBES: 9 more near tau_min)


def minimise_over_tau(evaluate, tau_min, start=None, xtol=XTOL, ftol=1e-4, max_evals=24,
                      known=None, outcome=None):
    """Minimise the optimal value of (3.6) over ``tau in [tau_min, 1)`` with few evaluations.

    From ``start`` (or, while infeasible, the :data:`PROBES`), each step evaluates where the
    lower model of :mod:`cslqr_lib.sls.tau_model` (secants of the evaluated values and the
    slopes they do not contradict) says the value may be lowest, until no piece between
    evaluated points can hold a value ``ftol`` below the best one, or every piece that could is
    narrower than ``xtol (1 - tau_min)``, or the budget is spent.

    What is guaranteed:

    * always: the ``tau`` returned has the least value of every point evaluated (a later point
      never replaces a better one);
    * when the search stops by the model (``outcome["stop"] == "model"``) and the value is convex
      in ``tau`` on the feasible window (checked on the evaluated points, not proven): no ``tau``
      of the window has a value below ``lower_best - ftol |value_best|``, i.e. the result is
      within ``ftol`` plus the evaluations' own tolerance of the global minimum;
    * when it stops by the resolution: the same, except on pieces narrower than
      ``xtol (1 - tau_min)``; when the data are not convex, under unimodality alone, the
      minimiser lies between the returned ``tau``'s evaluated neighbours (golden section
      narrowed them to that width): a local optimum at that resolution;
    * when the budget runs out: only the first.

    Parameters
    ----------
    evaluate : callable(tau) -> (value, slope) or (value, slope, lower)
        ``value`` is ``inf`` where infeasible; ``slope`` is ``d value / d tau`` (``nan`` if not
        known); ``lower`` a lower bound on the optimal value at ``tau`` (default ``value``: the
        values are exact). Called at most once per point.
    tau_min : float
        Left end (the smallest achievable L1 term; nothing below it is feasible).
    start : float, optional
        First point (default ``tau_min + START (1 - tau_min)``).
    xtol : float
        Resolution: pieces shorter than ``xtol (1 - tau_min)`` are not split.
    ftol : float
        Relative tolerance on the value.
    max_evals : int
        Evaluation budget (points in ``known`` count).
    known : dict or None
        ``tau -> (value, slope[, lower])`` already evaluated (e.g. by :func:`locate_window`).
    outcome : dict or None
        Filled with ``stop`` (``"model"``, ``"resolution"``, ``"budget"`` or ``"infeasible"``),
        ``convex`` and ``lower_bound`` (:func:`cslqr_lib.sls.tau_model.next_point`).

    Returns
    -------
    tau : float or None
        The best point evaluated (``None`` when none was feasible).
    evaluations : dict
        ``tau -> (value, slope[, lower])`` for every point evaluated.
    """
    span = 1.0 - tau_min
    hi_end = 1.0 - 1e-6 * span
    seen = dict(known or {})
    outcome = {} if outcome is None else outcome

    def ev(t):
        if t not in seen:
            seen[t] = evaluate(t)
        return seen[t]

    t0 = tau_min + START * span if start is None else min(max(start, tau_min), hi_end)
    f0 = ev(t0)[0]
    for frac in PROBES:
        if math.isfinite(f0) or len(seen) >= max_evals:
            break
        t0 = tau_min + frac * span
        f0 = ev(t0)[0]
    if not any(math.isfinite(v[0]) for v in seen.values()):
        outcome.update(stop="infeasible", convex=True, lower_bound=math.nan)
        return None, seen
    while True:
        t, info = tau_model.next_point(seen, tau_min, hi_end, ftol, xtol * span)
        outcome.update(info)
        if t is None:
            break
        if t in seen:                           # (rounding) nothing new to learn there
            outcome["stop"] = "resolution"
            break
        if len(seen) >= max_evals:
            outcome["stop"] = "budget"
            break
        ev(t)
    best = min(seen, key=lambda t: seen[t][0])
    return best, seen


@dataclass
class Window:
    """What :func:`locate_window` established about the feasible ``tau`` of (3.6).

    Attributes
    ----------
    tau : float or None
        A feasible ``tau`` (``None`` when none was found).
    proven_empty : list of (float, float)
        Intervals ``[a, b]`` whose relaxation ``R(a, b)`` a solver proved infeasible.
    unsettled : list of (float, float)
        Intervals neither proven empty nor found feasible (shorter than the resolution, or
        the budget ran out, or every solver failed on them).
    n_relaxations : int
        Relaxations solved.
    """

    tau: float = None
    proven_empty: list = field(default_factory=list)
    unsettled: list = field(default_factory=list)
    n_relaxations: int = 0


def locate_window(evaluate, relax, tau_min, known, resolution=1e-5, max_relaxations=60,
                  cuts=()):
    """Find a feasible ``tau`` in ``[tau_min, 1]``, or prove there is none (module docstring).

    Parameters
    ----------
    evaluate : callable(tau) -> (value, slope)
        The exact program at ``tau`` (``inf`` where infeasible), as for :func:`minimise_over_tau`.
    relax : callable(a, b) -> float
        The relaxation ``R(a, b)``: ``inf`` when a solver proves it infeasible, a finite number
        when it has a point, ``nan`` when every solver fails.
    tau_min : float
        Left end (below it the L1 constraint alone is infeasible).
    known : dict
        ``tau -> (value, slope)`` evaluated so far (all infeasible); updated in place.
    resolution : float
        Intervals shorter than ``resolution (1 - tau_min)`` are not split further.
    max_relaxations : int
        Budget of relaxations.
    cuts : sequence of float
        More points splitting ``[tau_min, 1]`` at the start (not evaluated).

    Returns
    -------
    Window
    """
    span = 1.0 - tau_min
    cuts = sorted({tau_min, 1.0, *(t for t in (*known, *cuts) if tau_min < t < 1.0)})
    queue = list(zip(cuts[:-1], cuts[1:]))
    out = Window()
    while queue:
        queue.sort(key=lambda ab: ab[0] - ab[1])          # widest first
        a, b = queue.pop(0)
        if out.n_relaxations >= max_relaxations:
            out.unsettled.append((a, b))
            continue
        out.n_relaxations += 1
        if relax(a, b) == math.inf:
            out.proven_empty.append((a, b))
            continue
        if b - a <= resolution * span:
            out.unsettled.append((a, b))
            continue
        # Bisect. (The L1 term of R(a, b)'s point is no guide: nothing in R(a, b) penalises an
        # L1 term up to b, so the solver's point sits near b whatever the window.)
        t = 0.5 * (a + b)
        if t not in known:
            known[t] = evaluate(t)
        if math.isfinite(known[t][0]):
            out.tau = t
            return out
        queue += [(a, t), (t, b)]
    return out


def relaxed(numbers_a, b):
    """The numbers of the relaxation ``R(a, b)`` (module docstring) from those of the exact
    program at ``a``: the L1 level ``b`` with the tightening of ``a``, held fixed.

    Parameters
    ----------
    numbers_a : cslqr_lib.sls.program.Numbers
        The exact program's numbers at ``tau = a``.
    b : float
        Right end of the interval, ``a < b <= 1``.

    Returns
    -------
    cslqr_lib.sls.program.Numbers
    """
    return dataclasses.replace(numbers_a, tau=b, c_tau_rate=0.0)


class TauSearch:
    """The outer search over ``tau`` of (4.1) on one compiled program: the closure shared by
    :func:`cslqr_lib.synthesize` (``min J/(1 - gamma)``) and
    :func:`cslqr_lib.sls.excitation.largest_sigma_eta` (``min 1/sigma_eff``).

    An exact evaluation at ``tau`` is a certified point of ``solve(numbers(tau))`` at
    :data:`SEARCH_RTOL` with its slope; a solver's proof of infeasibility gives ``inf``, and so
    does a ``tau`` at which every solver fails (this happens just inside the edge of the
    feasible window, where the program is nearly infeasible): the search treats it as an edge of
    the window it explores and records it in :attr:`failures`. A relaxation ``R(a, b)``
    (:func:`relaxed`) is solved at :data:`RELAX_RTOL`: any certified point will do, so the cut
    loop stops early.

    Parameters
    ----------
    solve : callable(numbers, rtol, slope=False) -> cslqr_lib.sls.loop.Point
        :func:`cslqr_lib.sls.loop.solve` on the program; raises
        :class:`cslqr_lib.sls.solver.ProvenInfeasible` or :class:`cslqr_lib.SolverFailedError`.
    numbers : callable(tau) -> cslqr_lib.sls.program.Numbers
        The exact program's numbers at ``tau``.
    n_chain : int
        Solves charged to an evaluation at which every solver failed (the chain's length).
    scale : float
        Values and slopes are multiplied by it (the synthesis at fixed ``gamma`` compares
        ``J/(1 - gamma)``).

    Attributes
    ----------
    points : dict
        ``tau -> Point`` of every feasible exact evaluation, in the order evaluated.
    failures : dict
        ``tau -> SolverFailedError`` where every solver failed.
    evaluations : dict
        ``tau -> (value, slope)`` of every exact evaluation of :meth:`run`.
    window : Window or None
        What :func:`locate_window` established, when no probe was feasible.
    outcome : dict
        How :meth:`run`'s last :func:`minimise_over_tau` ended (its ``outcome``).
    n_solves : int
        Conic solves spent.
    """

    def __init__(self, solve, numbers, n_chain, scale=1.0):
        self.solve, self.numbers, self.n_chain, self.scale = solve, numbers, n_chain, scale
        self.points, self.failures, self.evaluations = {}, {}, {}
        self.window, self.n_solves, self.outcome = None, 0, {}

    def evaluate(self, tau):
        """The exact program at ``tau``.

        Parameters
        ----------
        tau : float

        Returns
        -------
        value, slope : float
            ``(inf, nan)`` when proven infeasible or when every solver failed.
        """
        return self.measure(tau)[:2]

    def measure(self, tau, rtol=SEARCH_RTOL, slope=True):
        """:meth:`evaluate` with the lower bound the search's model uses.

        Parameters
        ----------
        tau : float
        rtol, slope : float, bool
            The cut loop's tolerance (its points are certified at any); the slope or ``nan``.

        Returns
        -------
        value, slope, lower : float
            ``lower`` is the cut relaxation's optimum at ``tau`` (``<= value``), scaled like
            ``value``; ``(inf, nan, inf)`` when proven infeasible or every solver failed.
        """
        try:
            pt = self.solve(self.numbers(tau), rtol=rtol, slope=slope)
        except ProvenInfeasible:
            self.n_solves += 1
            return math.inf, math.nan, math.inf
        except SolverFailedError as exc:
            self.n_solves += self.n_chain
            self.failures[tau] = exc
            return math.inf, math.nan, math.inf
        self.n_solves += pt.n_solves
        self.points[tau] = pt
        lower = getattr(pt, "lower", pt.value)    # (a stand-in point may carry no lower bound)
        return pt.value * self.scale, pt.slope * self.scale, lower * self.scale

    def relax(self, a, b, rtol=RELAX_RTOL, max_rounds=None):
        """The relaxation ``R(a, b)`` (:func:`relaxed`), as :func:`locate_window` asks it.

        Parameters
        ----------
        a, b : float
        rtol, max_rounds : float, int or None
            Of its cut loop (only a proof is used; rounds run out: ``nan``, nothing proven).

        Returns
        -------
        float
            ``inf`` when proven infeasible, ``nan`` when every solver failed, else its value.
        """
        try:
            kw = {} if max_rounds is None else dict(max_rounds=max_rounds)
            pt = self.solve(relaxed(self.numbers(a), b), rtol=rtol, **kw)
        except ProvenInfeasible:
            self.n_solves += 1
            return math.inf
        except SolverFailedError:
            self.n_solves += self.n_chain
            return math.nan
        self.n_solves += pt.n_solves
        return pt.value

    def run(self, tau_min, ftol=1e-4, stop_at_first_feasible=False):
        """Minimise over ``tau in [tau_min, 1)``: :func:`minimise_over_tau` from the probes;
        when none is feasible, :func:`locate_window` over the whole window and, if it finds a
        feasible ``tau``, the search again from there.

        With ``stop_at_first_feasible``, feasibility only (solves at :data:`FEASIBLE_RTOL`, no
        slopes): ``R(tau_min, 1)`` in :data:`WHOLE_ROUNDS` cut rounds (proven infeasible: every
        ``tau`` at once, as usual far above the edge), the exact program at the start, then
        :func:`locate_window` cut there and at :data:`FEASIBLE_CUTS` (an empty interval costs one
        relaxation; a feasible one is bisected) to the first certified ``tau``: feasibility.

        Parameters
        ----------
        tau_min : float
            The smallest achievable L1 term (``< 1``).
        ftol : float
            As for :func:`minimise_over_tau`.
        stop_at_first_feasible : bool
            Decide feasibility instead of minimising (above).

        Returns
        -------
        float or None
            The best feasible ``tau`` (a key of :attr:`points`; with ``stop_at_first_feasible``
            the first one certified), ``None`` when none was found (then :attr:`window` says
            whether infeasibility is proven).
        """
        if stop_at_first_feasible:
            return self._first_feasible(tau_min)
        t_best, evals = minimise_over_tau(self.measure, tau_min, ftol=ftol, outcome=self.outcome)
        if t_best not in self.points:         # no probe was feasible: settle the whole window
            self.window = locate_window(self.measure, self.relax, tau_min, evals)
            if self.window.tau is not None:
                t_best, evals = minimise_over_tau(self.measure, tau_min, start=self.window.tau,
                                                  ftol=ftol, known=evals,
                                                  max_evals=len(evals) + 24, outcome=self.outcome)
        self.evaluations = {t: v[:2] for t, v in evals.items()}
        return t_best if t_best in self.points else None

    def _first_feasible(self, tau_min):
        """:meth:`run` with ``stop_at_first_feasible`` (its docstring)."""
        relax = functools.partial(self.relax, rtol=FEASIBLE_RTOL)
        feasible = functools.partial(self.measure, rtol=FEASIBLE_RTOL, slope=False)
        span, t, evals = 1.0 - tau_min, tau_min + START * (1.0 - tau_min), {}
        if relax(tau_min, 1.0, max_rounds=WHOLE_ROUNDS) == math.inf:
            self.window, t = Window(proven_empty=[(tau_min, 1.0)], n_relaxations=1), None
        elif not math.isfinite(evals.setdefault(t, feasible(t))[0]):
            self.window = locate_window(feasible, relax, tau_min, evals,
                                        cuts=[tau_min + f * span for f in FEASIBLE_CUTS])
            self.window.n_relaxations += 1                      # R(tau_min, 1) above
            t = self.window.tau
        found = t in self.points
        self.outcome = dict(stop="first feasible" if found else "infeasible", convex=True,
                            lower_bound=math.nan)
        self.evaluations = {k: v[:2] for k, v in evals.items()}
        return t if found else None
