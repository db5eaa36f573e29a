"""Conic solvers that add the H-infinity cuts to the compiled program as raw cone rows.

cvxpy compiles a parametrised (DPP) program once and then only substitutes Parameter values;
but the first compilation slows down sharply with the number of Parameter entries, and a cut
written on ``(vec Y_u, s)`` needs ``2 (n + d) (d L n + 1)`` of them (measured: 8 such cuts raise
the compile time of a 3-state, 2-input, ``L = 30`` program from 0.3 s to 12-14 s). The cuts
therefore do not live in the cvxpy problem at all. These two solver interfaces (thin subclasses
of cvxpy's own Clarabel and SCS interfaces) take the stuffed conic data cvxpy produces, insert
one second-order cone ``[h; K_k y] in SOC`` per cut after the program's own second-order cones
(the position both solvers' cone orders require), solve, and strip the extra dual entries
before cvxpy maps the solution back. The program (:mod:`cslqr_lib.sls.program`) supplies the
rows through its :meth:`~cslqr_lib.sls.program.Program.cut_rows` method.
"""
import copy
import types

import numpy as np
import scipy.sparse as sp
from cvxpy import settings as s
from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL
from cvxpy.reductions.solvers.conic_solvers.conic_solver import ConicSolver
from cvxpy.reductions.solvers.conic_solvers.scs_conif import SCS

COLUMNS = "cslqr_var_columns"     # key under which apply() passes the variable columns on


class _WithCuts:
    """The shared part: insert the rows in ``solve_via_data``, strip their duals in ``invert``.

    Parameters
    ----------
    rows : callable(columns, n_columns) -> (scipy.sparse matrix or None, list of int)
        Returns the extra rows of the affine expressions ``[h; K_k y]`` (one block per cut, in
        cvxpy's convention ``A x + b in K``, with ``b = 0``) and their cone sizes, given the
        map from variable ids to their first column.
    """

    def __init__(self, rows):
        super().__init__()
        self._rows = rows
        self._inserted = None          # (first row, number of rows) of the last solve

    def apply(self, problem):
        data, inv = super().apply(problem)
        data[COLUMNS] = problem.var_id_to_col
        return data, inv

    def _with_cut_rows(self, data):
        extra, sizes = self._rows(data[COLUMNS], data[s.A].shape[1])
        if extra is None or not sizes:
            self._inserted = None
            return data
        dims = data[ConicSolver.DIMS]
        at = dims.zero + dims.nonneg + sum(dims.soc)
        A = sp.csr_array(data[s.A])
        out = dict(data)
        out[s.A] = sp.vstack([A[:at], -sp.csr_array(extra), A[at:]]).tocsc()
        out[s.B] = np.concatenate([data[s.B][:at], np.zeros(extra.shape[0]), data[s.B][at:]])
        new_dims = copy.copy(dims)
        new_dims.soc = list(dims.soc) + list(sizes)
        out[ConicSolver.DIMS] = new_dims
        self._inserted = (at, extra.shape[0])
        return out

    def solve_via_data(self, data, warm_start, verbose, solver_opts, solver_cache=None):
        """The solver on ``data`` with the cut rows inserted (no warm start, no solver cache).

        Parameters
        ----------
        data : dict
            cvxpy's stuffed problem.
        warm_start : bool
            Ignored: every solve starts cold.
        verbose : bool
            Solver output.
        solver_opts : dict
            The solver's settings.
        solver_cache : dict or None
            Ignored.

        Returns
        -------
        object
            The solver's raw answer.
        """
        return super().solve_via_data(self._with_cut_rows(data), False, verbose, solver_opts,
                                      None)

    def _strip(self, vec):
        if self._inserted is None or vec is None:
            return vec
        at, m = self._inserted
        vec = np.asarray(vec)
        return np.concatenate([vec[:at], vec[at + m:]])


class CutClarabel(_WithCuts, CLARABEL):
    """Clarabel with the program's cut cones (module docstring).

    Parameters
    ----------
    rows : callable
        The program's row supplier (:meth:`cslqr_lib.sls.program.Program.cut_rows`).

    Attributes
    ----------
    gap : float
        ``|primal - dual objective|`` of the last answer (``nan`` before one): what the primal
        objective of an ``optimal_inaccurate`` answer may exceed the optimum by, to the
        answer's dual feasibility (:mod:`cslqr_lib.sls.solver`, "Inaccurate answers").
    """

    gap = float("nan")

    def name(self):
        return "CSLQR_CLARABEL"

    def invert(self, solution, inverse_data):
        """cvxpy's inversion after removing the duals and slacks of the inserted rows.

        Parameters
        ----------
        solution : clarabel.DefaultSolution
            Clarabel's answer.
        inverse_data : object
            cvxpy's inverse data.

        Returns
        -------
        cvxpy Solution
        """
        self.gap = abs(float(solution.obj_val) - float(solution.obj_val_dual))
        sol = types.SimpleNamespace(status=solution.status, x=solution.x,
                                    z=self._strip(solution.z), s=self._strip(solution.s),
                                    obj_val=solution.obj_val, solve_time=solution.solve_time,
                                    iterations=solution.iterations)
        return super().invert(sol, inverse_data)


class CutSCS(_WithCuts, SCS):
    """SCS with the program's cut cones (module docstring).

    Parameters
    ----------
    rows : callable
        The program's row supplier (:meth:`cslqr_lib.sls.program.Program.cut_rows`).
    """

    def name(self):
        return "CSLQR_SCS"

    def invert(self, solution, inverse_data):
        """cvxpy's inversion after removing the duals and slacks of the inserted rows.

        Parameters
        ----------
        solution : dict
            SCS's answer.
        inverse_data : object
            cvxpy's inverse data.

        Returns
        -------
        cvxpy Solution
        """
        sol = dict(solution)
        sol["y"], sol["s"] = self._strip(solution["y"]), self._strip(solution["s"])
        return super().invert(sol, inverse_data)


def for_program(rows):
    """The two solver instances of one program: ``{"CLARABEL": ..., "SCS": ...}``.

    Parameters
    ----------
    rows : callable
        The program's row supplier (see :class:`_WithCuts`).

    Returns
    -------
    dict of str to cvxpy Solver
    """
    return {"CLARABEL": CutClarabel(rows), "SCS": CutSCS(rows)}
