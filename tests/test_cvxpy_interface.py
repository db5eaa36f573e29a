"""The cvxpy internals the H-infinity cuts rely on (cslqr_lib/sls/cutsolvers.py subclasses cvxpy's
Clarabel and SCS conic interfaces). pyproject.toml pins cvxpy up to the newest version these were
tested against; if a cvxpy release changes them, these tests say what moved, before any
synthesis gives a wrong answer."""
import inspect
import re
from pathlib import Path

import cvxpy as cp
import numpy as np
import pytest
import scipy.sparse as sp
from cvxpy import settings
from cvxpy.reductions.solvers.conic_solvers import clarabel_conif, conic_solver, scs_conif

from cslqr_lib.sls.cutsolvers import COLUMNS, for_program

PYPROJECT = (Path(__file__).resolve().parents[1] / "pyproject.toml").read_text(encoding="utf-8")


def _version(text):
    return tuple(int(p) for p in re.match(r"(\d+)\.(\d+)\.(\d+)", text).groups())


def test_installed_cvxpy_is_within_the_tested_range():
    pin = re.search(r'"cvxpy>=([\d.]+),<=([\d.]+)"', PYPROJECT)
    assert pin, "pyproject.toml must pin cvxpy as >=low,<=high (the versions the cuts were tested on)"
    low, high = (_version(v + ".0" if v.count(".") == 1 else v) for v in pin.groups())
    assert low <= _version(cp.__version__) <= high, (
        f"cvxpy {cp.__version__} is outside the tested range {pin.group(0)}: run this file and "
        "tests/test_synthesis.py, then move the pin")


def test_the_internal_names_exist():
    for name in ("CLARABEL",):
        assert hasattr(clarabel_conif, name), f"cvxpy moved {name} out of clarabel_conif"
    assert hasattr(scs_conif, "SCS"), "cvxpy moved SCS out of scs_conif"
    assert hasattr(conic_solver.ConicSolver, "DIMS")
    assert hasattr(settings, "A") and hasattr(settings, "B")
    for cls in (clarabel_conif.CLARABEL, scs_conif.SCS):
        params = list(inspect.signature(cls.solve_via_data).parameters)
        assert params[:6] == ["self", "data", "warm_start", "verbose", "solver_opts",
                              "solver_cache"], f"{cls.__name__}.solve_via_data is now {params}"
        assert list(inspect.signature(cls.invert).parameters)[:3] == ["self", "solution",
                                                                      "inverse_data"]


@pytest.mark.parametrize("solver", ["CLARABEL", "SCS"])
def test_an_inserted_cone_acts_like_the_same_constraint_written_in_cvxpy(solver):
    """min c (y + a) + t over a box, with the cone ``||y||_2 <= t`` inserted as raw rows, against
    the same program with the cone written in cvxpy: same optimum and point, and the inserted
    cone holds at the returned point (checked in numpy, not by a status word)."""
    a, c = np.array([0.3, -0.2, 0.5]), np.array([1.0, -0.5, 0.2])
    opts = {"eps_abs": 1e-9, "eps_rel": 1e-9} if solver == "SCS" else {}
    y, t = cp.Variable(3), cp.Variable()
    box = [y + a <= 1, y + a >= -1, t <= 5]
    written = cp.Problem(cp.Minimize(c @ (y + a) + t), box + [cp.SOC(t, y)])
    written.solve(solver=solver, **opts)
    y_written, value_written = y.value.copy(), written.value

    def rows(columns, n_columns):          # the cone [t; y] in cvxpy's convention A x in K
        M = sp.lil_array((4, n_columns))
        M[0, columns[t.id]] = 1.0
        for i in range(3):
            M[1 + i, columns[y.id] + i] = 1.0
        return M.tocsr(), [4]

    raw = cp.Problem(cp.Minimize(c @ (y + a) + t), box)
    raw.solve(solver=for_program(rows)[solver], **opts)
    assert raw.value == pytest.approx(value_written, abs=1e-6)
    np.testing.assert_allclose(y.value, y_written, atol=1e-5)
    assert np.linalg.norm(y.value) <= t.value + 1e-6          # the inserted cone holds
    assert np.linalg.norm(y.value) > 0.1                      # ... and it binds (not a no-op)
    assert raw.constraints[0].dual_value.shape == (3,)         # the program's duals in place
    assert COLUMNS
