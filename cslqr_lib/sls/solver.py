"""The one solver policy of the engine: which conic solvers are tried, in which order, and
what counts as an answer.

A solve succeeds only when a solver reports an optimal status **and** the caller's ``accept``
check passes (the numpy re-check of every constraint family, :mod:`cslqr_lib.sls.loop`). A solver
error, an inaccurate or unknown status, or a point that fails the check moves on to the next
entry of :data:`SOLVER_CHAIN`; a proof of infeasibility stops at once
(:class:`ProvenInfeasible`). When every entry fails, :class:`cslqr_lib.SolverFailedError` lists
what each one did. Nothing from a failed solve is ever returned as numbers.
"""
import warnings

import cvxpy as cp

from ..errors import InfeasibleError, SolverFailedError

SOLVER_CHAIN = (
    # QDLDL's factorisation is 2-4x faster than Clarabel's default (faer) on these programs,
    # whose KKT systems are sparse and banded in time (measured on 3- and 6-state plants).
    ("CLARABEL", dict(direct_solve_method="qdldl")),
    ("CLARABEL", dict(direct_solve_method="qdldl", max_step_fraction=0.9, max_iter=400)),
    ("CLARABEL", dict(direct_solve_method="faer")),           # another factorisation
    ("SCS", dict(eps_abs=1e-9, eps_rel=1e-9, max_iters=200000)),
)

# The warm start's chain (sls/warmstart.py; same rule, other entries): shorter Clarabel steps
# first (the default steps of SOLVER_CHAIN stall on that program and every solve falls through to
# SCS, 3-7x slower), then other regularisation, then SCS.
WARM_START_CHAIN = (("CLARABEL", dict(max_step_fraction=0.9)),
                    ("CLARABEL", dict(static_regularization_constant=1e-7)),
                    ("SCS", dict(eps_abs=1e-7, eps_rel=1e-7, max_iters=100000)))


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


def solve(problem, accept=None, chain=None, instances=None):
    """Solve ``problem`` through the chain until an answer passes ``accept``.

    Parameters
    ----------
    problem : cvxpy.Problem
    accept : callable() -> str, optional
        Called after an optimal status with the variables set; returns ``""`` to accept or the
        reason for rejecting the point (then the next solver is tried).
    chain : sequence of (solver name, options) or None
        Defaults to :data:`SOLVER_CHAIN`.
    instances : dict of str to cvxpy Solver, optional
        Solver interfaces to use in place of the named ones (e.g. the cut-adding interfaces of
        :mod:`cslqr_lib.sls.cutsolvers`).

    Returns
    -------
    str
        The solver that produced the accepted answer.

    Raises
    ------
    ProvenInfeasible
        A solver proved infeasibility (status ``infeasible``). ``infeasible_inaccurate`` is no
        proof: it counts as a failure and the next solver is tried.
    SolverFailedError
        No solver produced an accepted answer.
    """
    chain = SOLVER_CHAIN if chain is None else tuple(chain)
    tried = []
    for i, (name, opts) in enumerate(chain):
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
        if status != cp.OPTIMAL:
            tried.append(f"{name}: status {status}")
            continue
        reason = accept() if accept is not None else ""
        if not reason:
            return name
        tried.append(f"{name}: {reason}")
    raise SolverFailedError("every solver failed to return an acceptable answer: " + "; ".join(tried))
