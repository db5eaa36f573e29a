"""Typed exceptions of cslqr_lib.

Bad input raises ``ValueError``/``TypeError`` (or :class:`InfeasibleError`, a
``ValueError``) naming the argument, the bad value and the remedy. A solver
that fails on a problem that may well be feasible raises
:class:`SolverFailedError`; the library never returns numbers from a failed
solve.
"""


class InfeasibleError(ValueError):
    """A synthesis problem is proven to have no solution.

    Raised only with a proof, stated in :attr:`proof`: a solver's certificate of infeasibility
    (for the program or for a relaxation of it), a linear program's bound (the smallest L1 term
    ``>= 1``), a cover of a whole search interval by proven-empty pieces, or arithmetic on the
    data. Where a search finds nothing but proves nothing, :class:`SearchInconclusiveError` is
    raised instead.

    Parameters
    ----------
    message : str
        What failed and what to change.
    family : str
        Which constraint family could not be met, e.g. ``"L1 robustness
        (tau)"``, ``"state polytope G_x^tau"``, ``"H-infinity (gamma)"``.
    proof : str
        What proves it (kept as :attr:`proof`).
    """

    def __init__(self, message, family="unknown", proof=""):
        super().__init__(message)
        self.family = family
        self.proof = proof


class SolverFailedError(RuntimeError):
    """Every solver tried (after retries) failed to return a certified answer."""


class SearchInconclusiveError(SolverFailedError):
    """A search found no feasible point and could not prove that there is none.

    Raised instead of :class:`InfeasibleError` when part of the search space could not be
    settled (its relaxation was feasible but no feasible point was found in it, down to the
    search's resolution, or every solver failed there). The message lists what was tried and
    the unsettled intervals.
    """


class DataError(ValueError):
    """Measured data cannot support an estimate or a data-driven error bound.

    Raised by :mod:`cslqr_lib.learning` before anything is estimated, so that
    bad data never reach a synthesis (and never an unsafe controller).

    Parameters
    ----------
    message : str
        What is wrong with the data and what to do instead.
    reason : str
        One of ``"shape"``, ``"non-finite"``, ``"too short"``,
        ``"not exciting"``, ``"noise-free"``, ``"diverges"`` (data that are not
        numeric arrays raise ``TypeError`` instead).
    """

    def __init__(self, message, reason="unknown"):
        super().__init__(message)
        self.reason = reason
