"""The one solver policy of the engine: which conic solvers are tried, with which settings, in
which order, for which kind of program, and what counts as an answer.

:data:`POLICY` holds one chain per kind of program the engine solves, each entry with its reason:
``"synthesis"`` (the infinite-horizon program (3.6), :data:`SOLVER_CHAIN`, the default),
``"warm_start"`` (the finite-horizon tube warm start) and ``"sls_mpc"`` (robust SLS MPC's
program); :func:`chain` gives one to :func:`solve`. The engine-independent LMI reference
(:mod:`cslqr_lib.analysis.lmi`) keeps its own chain on purpose: it shares nothing with the engine.

Every chain is tried under one rule. A solve succeeds only when a solver reports an optimal status
**and** the caller's ``accept`` check passes (the numpy re-check of every constraint family,
:mod:`cslqr_lib.sls.loop`). A solver error, an inaccurate or unknown status, or a point that fails
the check moves on to the next entry of the chain; a proof of infeasibility stops at once
(:class:`ProvenInfeasible`). When every entry fails, :class:`cslqr_lib.SolverFailedError` lists
what each one did. Nothing from a failed solve is ever returned as numbers.

Near-infeasible programs. Just inside the edge of a feasible window (e.g. a ``tau`` where the
H-infinity term needs ``gamma`` within a hair of 1) every interior-point entry can end
``optimal_inaccurate``, and the first-order solver at the end of the chain (SCS, 200000
iterations at ``1e-9``) then spends a minute to end the same way; or every interior-point entry
stops with a numerical failure (the double integrator at ``L = 5``, ``eps = 9.6e-4``: Clarabel
failed three times, then SCS spent 8-10 CPU-s to end ``optimal_inaccurate``). So before a
first-order entry (:data:`FIRST_ORDER`), when the entries before it gave no answer (an error, an
inaccurate status or a point the re-check rejected), the caller's ``near_infeasible`` check runs
once: :mod:`cslqr_lib.sls.loop` solves the same program with every
right-hand side tightened by :data:`NEAR_SLACK` (``b``, ``tau``, and ``1 - gamma >= NEAR_SLACK``).
If a solver proves *that* program infeasible, no point of the original has that much slack:
the chain stops with :class:`NearInfeasible`, a :class:`cslqr_lib.SolverFailedError` (a failure,
never a proof: the original may still be feasible, and no caller treats it as infeasible),
unless the program *loosened* by as much is proven infeasible too, which proves the original
infeasible (:class:`ProvenInfeasible`, as any proof stops the chain).

Inaccurate answers. An interior-point solver can end ``optimal_inaccurate`` on a program it
has in fact solved: on the 12-state quadrotor at ``L = 20`` (:func:`cslqr_lib.model.plants.quadrotor`,
about 17000 variables and a 24 x 24 semidefinite cone for ``||V||_2``) Clarabel stalls at a
relative duality gap of 3e-7 against its tolerance 1e-8 (residuals 1e-11), reports
``AlmostSolved``, and every entry of the chain does the same (35 CPU s each) before the
near-infeasibility check (two more) and SCS at 1e-9 (many minutes). A caller whose ``accept``
certifies the point on its own (the cut loop of :mod:`cslqr_lib.sls.loop`: the dynamics
re-imposed exactly, every polytope and L1 row re-checked in numpy, the H-infinity term bounded
by a certified bracket) passes ``accept_inaccurate=True``: then such an answer of an
interior-point entry goes to ``accept`` like an optimal one and is returned when it passes. The
point's feasibility never rested on the status word; only the relaxation's optimal value, used
as a lower bound, does, and the cut loop then lowers it by the solver's own duality gap
(:attr:`cslqr_lib.sls.cutsolvers.CutClarabel.gap`). Nothing changes for proofs of infeasibility (status ``infeasible`` only).
"""
import warnings
from dataclasses import dataclass

import cvxpy as cp

from ..errors import InfeasibleError, SolverFailedError


@dataclass(frozen=True)
class Entry:
    """One entry of a chain.

    Attributes
    ----------
    solver : str
        A cvxpy solver name.
    options : dict
        Its settings, passed to ``cvxpy.Problem.solve``.
    why : str
        Why the entry is there, and there in the order.
    """

    solver: str
    options: dict
    why: str


@dataclass(frozen=True)
class ProgramPolicy:
    """The chain of one kind of program (:data:`POLICY`).

    Attributes
    ----------
    program : str
        Which program (module) it is for.
    entries : tuple of Entry
        Tried in order under :func:`solve`'s rule.
    """

    program: str
    entries: tuple

    @property
    def chain(self):
        """``((solver, options), ...)``, the form :func:`solve` takes (fresh option dicts)."""
        return tuple((e.solver, dict(e.options)) for e in self.entries)


_QDLDL = Entry("CLARABEL", dict(direct_solve_method="qdldl"),
               "QDLDL's factorisation is 2-4x faster than Clarabel's default (faer) on these "
               "programs, whose KKT systems are sparse and banded in time (measured on 3- and "
               "6-state plants)")
_QDLDL_SHORT = Entry("CLARABEL", dict(direct_solve_method="qdldl", max_step_fraction=0.9,
                                      max_iter=400),
                     "shorter steps and more iterations, for a solve that stalled or ended "
                     "inaccurate with the default steps")
_FAER = Entry("CLARABEL", dict(direct_solve_method="faer"), "another factorisation")

#: The one solver policy: for each kind of program, which solvers with which settings in which
#: order, and why. Every chain is tried under the same rule (:func:`solve`; module docstring).
POLICY = {
    "synthesis": ProgramPolicy(
        "the infinite-horizon program (3.6) and its relaxations (sls/program.py, sls/loop.py; "
        "also the excitation and additive variants)",
        (_QDLDL, _QDLDL_SHORT, _FAER,
         Entry("SCS", dict(eps_abs=1e-9, eps_rel=1e-9, max_iters=200000),
               "first-order, last: a point Clarabel could not give to the numpy re-check's "
               "tolerance; tight and long because the cut loop certifies to 1e-8 normalised. "
               "After entries that gave no answer the near-infeasibility check "
               "(NEAR_SLACK) runs before "
               "it, so a program at the edge of its feasible window does not spend minutes "
               "here"))),
    "warm_start": ProgramPolicy(
        "the finite-horizon tube warm start (sls/warmstart.py: time-varying responses, one "
        "program per tube iteration)",
        (Entry("CLARABEL", dict(max_step_fraction=0.9),
               "shorter steps first: with the synthesis chain's default steps Clarabel stalls on "
               "this program and every tube iteration falls through to SCS (measured 3-7x "
               "slower on the Figure 1a starts, same designs to 1e-5)"),
         Entry("CLARABEL", dict(static_regularization_constant=1e-7), "other regularisation"),
         Entry("SCS", dict(eps_abs=1e-7, eps_rel=1e-7, max_iters=100000),
               "first-order, last; at the warm start's accuracy (its re-check is on the exact "
               "recursion, FEAS_TOL normalised)"))),
    "sls_mpc": ProgramPolicy(
        "the finite-horizon robust SLS MPC program at a level interval (sls/sls_mpc_program.py, "
        "searched by sls/sls_mpc.py)",
        (_QDLDL, _QDLDL_SHORT, _FAER,
         Entry("SCS", dict(eps_abs=1e-7, eps_rel=1e-7, max_iters=20000),
               "first-order, last, with a bounded budget: at the edge of feasibility (a level "
               "just below the smallest achievable) Clarabel can report optimal for a point the "
               "numpy re-check rejects, and the synthesis chain's SCS entry (1e-9, 200000 "
               "iterations) took two minutes per solve on the 1911.06842 example. The "
               "near-infeasibility check does not cover this program (it moves the engine "
               "program's parameters), so the bound stays. Measured 2026-12-17: this entry is not reached in "
               "the tests, the 7 x 7 feasibility grid or the closed loops; as the only solver on "
               "the 3 x 3 grid it left 3 of 10 problems unverified (5 solves at the cap, at most "
               "5.8 s CPU each) where 1e-9 / 200000 decided all 10 (at most 15.6 s each)"))),
}


def chain(kind):
    """The chain of ``kind`` in :data:`POLICY`, as ``((solver, options), ...)``.

    Parameters
    ----------
    kind : {"synthesis", "warm_start", "sls_mpc"}

    Returns
    -------
    tuple of (str, dict)
    """
    try:
        return POLICY[kind].chain
    except KeyError:
        raise ValueError(f"kind must be one of {', '.join(POLICY)}, got {kind!r}") from None


#: The synthesis chain, the default of :func:`solve` (and what ``synthesize(solver=...)`` accepts).
SOLVER_CHAIN = chain("synthesis")


#: Solvers of the chain that are first-order methods: slow to fail on a near-infeasible program,
#: so the ``near_infeasible`` check of :func:`solve` runs before them.
FIRST_ORDER = ("SCS",)
#: Relative slack of the near-infeasibility check (module docstring): a program whose
#: right-hand sides tightened by this much (``b (1 - s)``, ``tau (1 - s)``, ``gamma <= 1 - s``)
#: is proven infeasible has no point with a bound ``J/(1 - gamma)`` below ``J / s``.
NEAR_SLACK = 1e-3


class NearInfeasible(SolverFailedError):
    """The chain stopped early: no solver tried so far gave an accepted point (an error, an
    inaccurate status or a point the re-check rejected) and the program with
    its right-hand sides tightened by :data:`NEAR_SLACK` is proven infeasible (module docstring).
    A failure, not a proof of infeasibility."""


class ProvenInfeasible(InfeasibleError):
    """A solver proved the program infeasible at the loaded numbers (status ``infeasible``).

    For a cutting-plane relaxation this proves the full problem infeasible too: the relaxation
    is larger. The public functions translate it into an :class:`cslqr_lib.InfeasibleError` that
    names the constraint family; it is a subclass, so that one that is not translated is still
    caught by ``except cslqr_lib.InfeasibleError`` (family ``"proven infeasible (solver)"``).

    Parameters
    ----------
    message : str
        The solver and its status.
    family : str, optional
        The family, when the caller knows it.
    """

    def __init__(self, message, family="proven infeasible (solver)"):
        super().__init__(message, family, proof=f"a solver's certificate ({message})")


def solve(problem, accept=None, chain=None, instances=None, near_infeasible=None,
          accept_inaccurate=False):
    """Solve ``problem`` through the chain until an answer passes ``accept``.

    Parameters
    ----------
    problem : cvxpy.Problem
    accept : callable() -> str, optional
        Called after an optimal status with the variables set; returns ``""`` to accept or the
        reason for rejecting the point (then the next solver is tried).
    chain : sequence of (solver name, options) or None
        A chain of :data:`POLICY` (:func:`chain`); defaults to :data:`SOLVER_CHAIN`.
    instances : dict of str to cvxpy Solver, optional
        Solver interfaces to use in place of the named ones (e.g. the cut-adding interfaces of
        :mod:`cslqr_lib.sls.cutsolvers`).
    near_infeasible : callable() -> str, optional
        Called at most once, before the first entry of :data:`FIRST_ORDER` that follows
        entries that gave no answer; returns ``""`` to go on, or why the program is near
        infeasible (then :class:`NearInfeasible` is raised).
    accept_inaccurate : bool
        Also hand an ``optimal_inaccurate`` answer of an entry that is not :data:`FIRST_ORDER`
        to ``accept`` (required then), and return it when accepted (module docstring,
        "Inaccurate answers"): for callers whose ``accept`` certifies the point itself.

    Returns
    -------
    str
        The solver that produced the accepted answer.

    Raises
    ------
    ProvenInfeasible
        A solver proved infeasibility (status ``infeasible``). ``infeasible_inaccurate`` is no
        proof: it counts as a failure and the next solver is tried.
    NearInfeasible
        ``near_infeasible`` found the program near infeasible (a :class:`SolverFailedError`).
    SolverFailedError
        No solver produced an accepted answer.
    """
    chain = SOLVER_CHAIN if chain is None else tuple(chain)
    tried = []                      # what each entry that gave no answer did
    for i, (name, opts) in enumerate(chain):
        if near_infeasible is not None and tried and name in FIRST_ORDER:
            near_infeasible, why = None, near_infeasible()
            if why:
                raise NearInfeasible("the solvers stopped early, the program is near infeasible ("
                                     + why + "): " + "; ".join(tried) + "; a tau (or level) "
                                     "further inside the feasible window avoids it")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)     # "solution may be inaccurate"
                problem.solve(solver=(instances or {}).get(name, name), **opts)
        except cp.error.SolverError as exc:
            tried.append(f"{name}: {str(exc).splitlines()[0]}")
            continue
        status = problem.status
        if status == cp.INFEASIBLE:        # a certificate the solver checked to its tolerances
            raise ProvenInfeasible(f"{name}: {status}")
        if (accept_inaccurate and status == cp.OPTIMAL_INACCURATE and name not in FIRST_ORDER
                and accept is not None):
            reason = accept()
            if not reason:
                return name
            tried.append(f"{name}: status {status}, {reason}")
            continue
        if status != cp.OPTIMAL:
            tried.append(f"{name}: status {status}")
            continue
        reason = accept() if accept is not None else ""
        if not reason:
            return name
        tried.append(f"{name}: {reason}")
    raise SolverFailedError("every solver failed to return an acceptable answer: " + "; ".join(tried))
