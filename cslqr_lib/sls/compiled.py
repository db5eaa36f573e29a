"""The engine's one cache of compiled programs: each cvxpy program is built and compiled once per
process for what fixes its compilation (sizes, constant matrices) and then re-solved with new
numbers through its Parameters. Used by :func:`cslqr_lib.sls.program.get_program` (the program
of (3.6) and its variants) and by the finite-horizon warm start (:mod:`cslqr_lib.sls.warmstart`).
"""

_CACHE = {}


def cached(key, build_program):
    """The program under ``key``, built by ``build_program()`` the first time.

    Parameters
    ----------
    key : hashable
        What fixes the compilation (not the numbers loaded into the parameters).
    build_program : callable() -> object

    Returns
    -------
    object
    """
    if key not in _CACHE:
        _CACHE[key] = build_program()
    return _CACHE[key]


def compiled_programs():
    """How many programs this process has compiled (benchmarks: new numbers must add none).

    Returns
    -------
    int
    """
    return len(_CACHE)
