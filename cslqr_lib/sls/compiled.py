"""The engine's one cache of compiled programs: each cvxpy program is built and compiled once per
process and thread for what fixes its compilation (sizes, constant matrices) and then re-solved
with new numbers through its Parameters. Used by :func:`cslqr_lib.sls.program.get_program` (the
program of (3.6) and its variants), by the smallest-tau LP (:func:`cslqr_lib.sls.diagnose.
smallest_tau`) and by the finite-horizon warm start (:mod:`cslqr_lib.sls.warmstart`).

**One cache per thread.** A solve loads numbers into the program's Parameters and then runs the
solver on them; two threads sharing one program (a threaded Dask worker, a notebook running a
sweep in threads) would overwrite each other's numbers between the two steps, and Clarabel's
solver object refuses concurrent use ("Already mutably borrowed"). Each thread therefore
compiles its own copy (a few hundred milliseconds once per thread); processes have their own
memory anyway.
"""
import threading

_LOCAL = threading.local()


def _cache():
    if not hasattr(_LOCAL, "programs"):
        _LOCAL.programs = {}
    return _LOCAL.programs


def cached(key, build_program, limit=None):
    """The program under ``key`` for this thread, built by ``build_program()`` the first time.

    Parameters
    ----------
    key : tuple
        What fixes the compilation (not the numbers loaded into the parameters); its first
        entry names the kind of program.
    build_program : callable() -> object
    limit : int or None
        Keep at most this many programs of this kind (``key[0]``), dropping the oldest: for
        programs whose key holds the data themselves (a plant), not only sizes.

    Returns
    -------
    object
    """
    programs = _cache()
    if key not in programs:
        if limit is not None:
            same = [k for k in programs if k[0] == key[0]]
            for old in same[:max(0, len(same) - limit + 1)]:
                del programs[old]
        programs[key] = build_program()
    return programs[key]


def compiled_programs():
    """How many programs this thread has compiled (benchmarks: new numbers must add none).

    Returns
    -------
    int
    """
    return len(_cache())
