"""The one convex program of the engine, compiled once per problem *structure* and re-solved with
new numbers through cvxpy Parameters (DPP). Every variant of the project is this program with
different data (:class:`Numbers`) and one of two objectives:

* nominal Proposition 2.1 (FIR, tail ``V = 0``, no robustness rows);
* robust (3.6) and the learning controller of Section 5 (larger ``sigma``, smaller ``b_u``);
* the doubly robust (4.2) (``sigma / (1 - zeta_inf)``, factor-2 or factor-3 tightening, fixed
  H-infinity and L1 levels, ``V = 0``) and the additive (B.1) (enlarged ``sigma``, ``tau = 0``);
* the largest excitation of Figure 2b (objective ``"excitation"``, module docstring of
  :mod:`cslqr_lib.sls.excitation`).

Homogenised variables (Charnes-Cooper). With ``s = 1/(1 - gamma)`` and ``Y = s Phi``, every
constraint of (3.6) is homogeneous of degree one in ``(Y, s)`` and ``J(Y) = s J(Phi)``, so
``min_gamma J/(1 - gamma)`` at fixed ``tau`` is the single convex program::

    min  J(Y_x, Y_u) = ||[Q^1/2 Y_x; R^1/2 Y_u]||_F
    s.t. Y_x(1) = s I,  Y_x(t+1) = A Y_x(t) + B Y_u(t),  W = A Y_x(L) + B Y_u(L)      (3.4)
         sqrt2 h + nu <= p1 s - p0,  h >= H-infinity cuts,  nu >= ||W||_2
         L1 term(Y, W) <= tau s                                                       (3.3)
         G^tau rows <= b s for 0 <= k < L, and (3.5) for k >= L                       (3.2)
         s_lo <= s <= s_hi.

``gamma`` free: ``s in [1, S_MAX]``, ``p1 = 1``, ``p0 = 1`` (the constraint reads
``... <= s - 1 = gamma s``). A fixed level ``g`` on the H-infinity term: ``s = 1`` and
``p1 = g``, ``p0 = 0`` (then ``Y = Phi``). The solver works with a relative margin
:data:`MARGIN` on every right-hand side, so that the returned point meets the exact constraints
when :mod:`cslqr_lib.sls.loop` re-checks it in numpy.

The H-infinity norm enters through second-order-cone cuts (:mod:`cslqr_lib.sls.cuts`), added to
the compiled problem as raw cone rows by the interfaces of :mod:`cslqr_lib.sls.cutsolvers` (no
cut costs compilation time); ``||W||_2`` is held exactly (``sigma_max``). Compiled programs are
kept in the engine's one cache (:mod:`cslqr_lib.sls.compiled`).
"""
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from . import cutsolvers, program_rows
from .compiled import cached
from .cuts import CutBank

CUT_SLOTS = 32       # second-order-cone H-infinity cuts held at once (they cost no compilation)
MARGIN = 1e-6        # relative margin on b, tau and the H-infinity level seen by the solver
S_MAX = 1e6          # free gamma: s = 1/(1 - gamma) <= S_MAX, i.e. gamma <= 1 - 1e-6


@dataclass(frozen=True)
class Structure:
    """What fixes a compiled program: sizes, which constraint families exist, the objective.

    Attributes
    ----------
    n, d, L : int
        States, inputs, FIR length.
    n_x_rows, n_u_rows : int
        Rows of the state and input polytopes.
    tail : bool
        The tail ``V`` is a decision variable (robust problems) or forced to zero.
    robust : bool
        The H-infinity and L1 families are present.
    paper_l1 : bool
        The printed stacked L1 bound instead of the sound sum (errata.md, erratum 1).
    objective : str
        ``"cost"`` (``min J``) or ``"excitation"`` (``min t``, the largest ``sigma_eta``).
    """

    n: int
    d: int
    L: int
    n_x_rows: int
    n_u_rows: int
    tail: bool
    robust: bool
    paper_l1: bool = False
    objective: str = "cost"


@dataclass
class Numbers:
    """Everything a variant writes into the Parameters of a :class:`Program`.

    Attributes
    ----------
    A, B : numpy.ndarray, shapes (n, n), (n, d)
        Design model.
    Q_half, R_half : numpy.ndarray, shapes (n, n), (d, d)
        Square roots of the cost weights.
    x0 : numpy.ndarray, shape (n,)
    b_x, b_u : numpy.ndarray
        Polytope right-hand sides (before the margin).
    sigma : float
        Coefficient of ``||F_j Phi[k:1]||_1`` (the disturbance bound).
    c_tau : float
        Coefficient of ``||F_j Phi[k+1:1]||_1`` (the tightening of (3.2)).
    c_tau_rate : float
        ``d c_tau / d tau`` (for the slope of the optimal value in ``tau``; 0 if not searched).
    eps : tuple of 4 floats or None
        ``(eps_A_2, eps_B_2, eps_A_inf, eps_B_inf)``; ``None`` for a structure without
        robustness rows.
    tau : float
        Level of the L1 term.
    level : float or None
        ``None``: gamma free (homogenised); a float: fixed level of
        ``sqrt2 ||[eps_A_2 Phi_x; eps_B_2 Phi_u]||_Hinf + ||V||_2`` with ``s = 1``.
    u_offset : numpy.ndarray or None
        Objective ``"excitation"`` only: the input rows read ``... <= b_u t - u_offset``.
    """

    A: np.ndarray
    B: np.ndarray
    Q_half: np.ndarray
    R_half: np.ndarray
    x0: np.ndarray
    b_x: np.ndarray
    b_u: np.ndarray
    sigma: float
    c_tau: float = 0.0
    c_tau_rate: float = 0.0
    eps: tuple = None
    tau: float = 0.0
    level: float = None
    u_offset: np.ndarray = None


@dataclass
class Program:
    """A compiled program: the cvxpy problem, its Parameters and variables, the cut bank and
    the constraints whose duals give the slope in ``tau``.

    Attributes
    ----------
    structure : Structure
        What was compiled.
    problem : cvxpy.Problem
        The compiled problem.
    var : dict
        cvxpy Variables: ``Y_x``, ``Y_u``, ``s``, ``W``; ``h`` if robust; ``t`` for the
        excitation objective.
    par : dict
        cvxpy Parameters.
    bank : CutBank or None
        The cut slots (robust programs).
    l1_constraint : cvxpy constraint or None
        ``L1 term <= tau s``.
    tightening_rows : list of (constraint, expression)
        Polytope constraints and the expression ``c_tau`` multiplies in each.
    F_x, F_u : numpy.ndarray
        The polytope rows compiled into the program.
    numbers : Numbers or None
        Last numbers loaded.
    cut_matrices : list of numpy.ndarray
        Coefficients of the cuts in use (:func:`cslqr_lib.sls.cuts.cut_coefficients`).
    solvers : dict or None
        Robust programs: the solver interfaces that add the cuts (``{"CLARABEL": ..., "SCS":
        ...}``, :mod:`cslqr_lib.sls.cutsolvers`).
    """

    structure: Structure
    problem: cp.Problem
    var: dict
    par: dict
    F_x: np.ndarray
    F_u: np.ndarray
    bank: CutBank = None
    l1_constraint: object = None
    tightening_rows: list = field(default_factory=list)
    numbers: Numbers = None
    cut_matrices: list = field(default_factory=list)
    solvers: dict = None

    def load(self, numbers):
        """Write ``numbers`` into the Parameters (with the solver margin) and refresh the cuts.

        Parameters
        ----------
        numbers : Numbers
            The data of the variant.
        """
        st, P = self.structure, self.par
        P["A"].value, P["B"].value = numbers.A, numbers.B
        P["Q_half"].value, P["R_half"].value = numbers.Q_half, numbers.R_half
        P["x0"].value = np.asarray(numbers.x0, float)
        P["b_x"].value = np.asarray(numbers.b_x, float) * (1 - MARGIN)
        P["b_u"].value = np.asarray(numbers.b_u, float) * (1 - MARGIN)
        P["sigma"].value, P["c_tau"].value = numbers.sigma, numbers.c_tau
        if st.objective == "excitation":
            P["u_offset"].value = np.asarray(numbers.u_offset, float)
        if numbers.level is None:
            P["s_lo"].value, P["s_hi"].value = 1.0, S_MAX
        else:
            P["s_lo"].value = P["s_hi"].value = 1.0
        if st.robust:
            eA2, eB2, eAi, eBi = numbers.eps
            P["eps_A_inf"].value, P["eps_B_inf"].value = eAi, eBi
            P["tau"].value = numbers.tau * (1 - MARGIN)
            if numbers.level is None:
                P["p1"].value, P["p0"].value = 1.0 - MARGIN, 1.0
            else:
                P["p1"].value, P["p0"].value = numbers.level * (1 - MARGIN), 0.0
        self.numbers = numbers
        if st.robust:
            self.refresh_cuts()

    def refresh_cuts(self):
        """Recompute the cut coefficients from the bank and the loaded ``A``, ``B``, ``eps``."""
        nb = self.numbers
        self.cut_matrices = [M for M, c in zip(
            self.bank.matrices(nb.A, nb.B, nb.eps[0], nb.eps[1], self.structure.L),
            self.bank.cuts) if c is not None]

    def cut_rows(self, columns, n_columns):
        """The rows of the cut cones ``[h; K_k y] in SOC``, ``y = [vec(Y_u, order="F"); s]``,
        for the solver interfaces of :mod:`cslqr_lib.sls.cutsolvers`.

        Parameters
        ----------
        columns : dict
            cvxpy variable id -> first column of that variable in the stuffed problem.
        n_columns : int
            Columns of the stuffed problem.

        Returns
        -------
        rows : scipy.sparse.csr_array or None
        sizes : list of int
            One cone size ``2 (n + d) + 1`` per cut.
        """
        if not self.cut_matrices:
            return None, []
        y_cols = np.append(columns[self.var["Y_u"].id] + np.arange(self.var["Y_u"].size),
                           columns[self.var["s"].id])
        h_col = columns[self.var["h"].id]
        sizes = [K.shape[0] + 1 for K in self.cut_matrices]
        first = np.cumsum([0] + sizes[:-1])                 # row of each cone's h entry
        rows, cols, vals = [first], [np.full(len(sizes), h_col)], [np.ones(len(sizes))]
        for r0, K in zip(first, self.cut_matrices):
            rr, cc = np.nonzero(K)
            rows.append(r0 + 1 + rr)
            cols.append(y_cols[cc])
            vals.append(K[rr, cc])
        M = sp.coo_array((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(sum(sizes), n_columns))
        return M.tocsr(), sizes

    def cut_values(self):
        """``(||K_k y|| for every cut, h)`` at the last solution (homogenised).

        Returns
        -------
        values : numpy.ndarray, shape (n_cuts,)
            ``||K_k y||`` for every cut in use.
        h : float
            The H-infinity variable.
        """
        y = np.append(self.var["Y_u"].value.ravel(order="F"), float(self.var["s"].value))
        return np.array([np.linalg.norm(K @ y) for K in self.cut_matrices]), float(self.var["h"].value)

    def responses(self):
        """``(phi_x, phi_u, V, s)`` of the last solution: ``Y_u / s`` and the dynamics (3.4)
        re-imposed exactly by forward recursion on the loaded ``A``, ``B`` (so ``phi_x`` is an
        exact response of the design model whatever the solver's accuracy).

        Returns
        -------
        phi_x : numpy.ndarray, shape (L, n, n)
        phi_u : numpy.ndarray, shape (L, d, n)
        V : numpy.ndarray, shape (n, n)
        s : float
        """
        st, nb = self.structure, self.numbers
        n, d, L = st.n, st.d, st.L
        s = float(self.var["s"].value)
        phi_u = (self.var["Y_u"].value / s).reshape(d, L, n).transpose(1, 0, 2)
        phi_x, V = fir_state_responses(nb.A, nb.B, phi_u)
        return phi_x, phi_u, V, s


def fir_state_responses(A, B, phi_u):
    """``Phi_x`` and the tail ``V`` from ``Phi_u`` by the recursion (3.4), ``Phi_x(1) = I``.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
    B : numpy.ndarray, shape (n, d)
    phi_u : numpy.ndarray, shape (L, d, n)

    Returns
    -------
    phi_x : numpy.ndarray, shape (L, n, n)
    V : numpy.ndarray, shape (n, n)
        ``A Phi_x(L) + B Phi_u(L)``.
    """
    L, n = phi_u.shape[0], A.shape[0]
    phi_x = np.empty((L, n, n))
    phi_x[0] = np.eye(n)
    for t in range(L - 1):
        phi_x[t + 1] = A @ phi_x[t] + B @ phi_u[t]
    return phi_x, A @ phi_x[-1] + B @ phi_u[-1]


def build(st, F_x, F_u):
    """Compile the program of ``st`` (module docstring) with the polytope rows ``F_x``, ``F_u``.

    Parameters
    ----------
    st : Structure
    F_x : numpy.ndarray, shape (n_x_rows, n)
    F_u : numpy.ndarray, shape (n_u_rows, d)

    Returns
    -------
    Program
    """
    n, d, L = st.n, st.d, st.L
    Yx = cp.Variable((n, L * n), name="Y_x")
    Yu = cp.Variable((d, L * n), name="Y_u")
    s = cp.Variable(name="s")
    W = cp.Variable((n, n), name="W")
    P = dict(
        A=cp.Parameter((n, n), name="A"), B=cp.Parameter((n, d), name="B"),
        Q_half=cp.Parameter((n, n), name="Q_half"), R_half=cp.Parameter((d, d), name="R_half"),
        x0=cp.Parameter(n, name="x0"),
        b_x=cp.Parameter(st.n_x_rows, name="b_x"), b_u=cp.Parameter(st.n_u_rows, name="b_u"),
        sigma=cp.Parameter(nonneg=True, name="sigma"),
        c_tau=cp.Parameter(nonneg=True, name="c_tau"),
        s_lo=cp.Parameter(nonneg=True, name="s_lo"), s_hi=cp.Parameter(nonneg=True, name="s_hi"),
    )
    var = dict(Y_x=Yx, Y_u=Yu, s=s, W=W)
    cons = program_rows.fir_dynamics(Yx, Yu, W, P["A"], P["B"], s, L) + [s >= P["s_lo"], s <= P["s_hi"]]
    if not st.tail:
        cons.append(W == 0)
    if st.objective == "excitation":
        t = var["t"] = cp.Variable(name="t")               # 1 / sigma_eff (sls/excitation.py)
        P["u_offset"] = cp.Parameter(st.n_u_rows, name="u_offset")
        rhs_x, rhs_u = P["b_x"] * t, P["b_u"] * t - P["u_offset"]
    else:
        rhs_x, rhs_u = P["b_x"] * s, P["b_u"] * s
    tightening = []
    for Y, F, rhs, k0 in ((Yx, F_x, rhs_x, 1), (Yu, F_u, rhs_u, 0)):
        c, t_rows = program_rows.polytope_rows(F, Y, P["x0"], rhs, P["sigma"], P["c_tau"], L, k0)
        cons += c
        tightening += t_rows
    prog_kw = {}
    if st.robust:
        P.update(eps_A_inf=cp.Parameter(nonneg=True, name="eps_A_inf"),
                 eps_B_inf=cp.Parameter(nonneg=True, name="eps_B_inf"),
                 tau=cp.Parameter(nonneg=True, name="tau"),
                 p1=cp.Parameter(nonneg=True, name="p1"), p0=cp.Parameter(nonneg=True, name="p0"))
        l1, c = program_rows.l1_term(Yx, Yu, W, P["eps_A_inf"], P["eps_B_inf"], st.paper_l1)
        l1_con = l1 <= P["tau"] * s
        cons += c + [l1_con]
        # h bounds the H-infinity cuts, which the solver interfaces add as raw cone rows
        # (cutsolvers.py); h, Y_u and s carry no attributes so that they keep their ids.
        h = var["h"] = cp.Variable(name="h")
        cons.append(h >= 0)
        if st.tail:
            nu = cp.Variable(nonneg=True, name="nu")
            cons.append(cp.sigma_max(W) <= nu)
        else:
            nu = 0.0
        cons.append(np.sqrt(2) * h + nu <= P["p1"] * s - P["p0"])
        prog_kw = dict(bank=CutBank(CUT_SLOTS), l1_constraint=l1_con)
    if st.objective == "excitation":
        objective = cp.Minimize(var["t"])
    else:
        objective = cp.Minimize(cp.norm(cp.vstack([P["Q_half"] @ Yx, P["R_half"] @ Yu]), "fro"))
    problem = cp.Problem(objective, cons)
    assert problem.is_dcp(dpp=True), "the synthesis program must be DPP"
    prog = Program(st, problem, var, P, np.array(F_x, float), np.array(F_u, float),
                   tightening_rows=tightening, **prog_kw)
    if st.robust:
        prog.solvers = cutsolvers.for_program(prog.cut_rows)
    return prog


def get_program(st, F_x, F_u):
    """The compiled program for this structure and these polytope rows (cached per process).

    Parameters
    ----------
    st : Structure
    F_x : numpy.ndarray, shape (n_x_rows, n)
    F_u : numpy.ndarray, shape (n_u_rows, d)

    Returns
    -------
    Program
    """
    return cached((st, F_x.shape, F_x.tobytes(), F_u.shape, F_u.tobytes()),
                  lambda: build(st, F_x, F_u))
