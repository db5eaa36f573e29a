"""The worst admissible disturbance of a closed loop, found and then simulated: the evidence that
an exact worst case (Proposition 2.1 applied to a true closed loop, Theorem 3.1's claim) is
attained, not only bounded.

For ``controller`` on ``system`` the closed loop of :mod:`cslqr_lib.analysis.closed_loop` has
inputs ``w`` (``||w_k||_inf <= sigma_w``) and the excitation ``eta`` of (5.1)
(``||eta_k||_inf <= sigma_eta``). With ``v_k = [w_k / sigma_w; eta_k / sigma_eta]`` (entries in
``[-1, 1]``) every constraint value is

    y_k = F_j C A_cl^k s_0 + sum_{t=0..k} h_j(t) v_{k-t},

``h(0)`` the direct term (``sigma_eta F_u`` for inputs, zero for states) and
``h(t) = F C A_cl^(t-1) [sigma_w B_w, sigma_eta B_eta]``. Its largest value over all admissible
inputs is ``F_j C A_cl^k s_0 + sum_t ||h_j(t)||_1``, attained by ``v_{k-t} = sign(h_j(t))``.
:func:`worst_case_inputs` finds the row ``j`` and time ``k`` with the largest ratio to ``b_j``
over ``k = 0..N`` (``N`` where ``||A_cl^N||_inf <= tol``) and builds those inputs;
:func:`simulate_worst_case` runs them through the controller's own ``step`` (the realisation
used to build them is not used to simulate) and reads the constraint values off the trajectory.
"""
from dataclasses import dataclass

import numpy as np

from ..model.polytope import Polytope
from ..validation import as_nonneg, as_vector, check_type
from .closed_loop import closed_loop
from .simulate import simulate


@dataclass
class WorstCaseInputs:
    """The admissible inputs that maximise one constraint value (module docstring).

    Attributes
    ----------
    signal : str
        ``"x"`` (a state row of ``X``) or ``"u"`` (an input row of ``U``).
    row : int
        The row ``j`` of ``F``.
    k : int
        The time of the maximum.
    ratio : float
        The predicted ``max y_k / b_j`` (exact for that row and time).
    w : numpy.ndarray, shape (k + 1, n)
        Disturbances ``w_0 .. w_k``, entries in ``{-sigma_w, 0, sigma_w}``.
    eta : numpy.ndarray, shape (k + 1, d)
        Excitation ``eta_0 .. eta_k``, entries in ``{-sigma_eta, 0, sigma_eta}``.
    """

    signal: str
    row: int
    k: int
    ratio: float
    w: np.ndarray
    eta: np.ndarray


def worst_case_inputs(controller, system, X, U, x0, sigma_w, sigma_eta=0.0, tol=1e-8):
    """The row, time and admissible ``(w, eta)`` of the largest worst-case constraint ratio.

    Parameters
    ----------
    controller : SLSController, SynthesisResult or numpy.ndarray
        The controller (a static gain has shape (d, n)).
    system : LinearSystem
        The plant it runs on (e.g. a true system).
    X : Polytope
        State constraints ``F_x x <= b_x`` (``b_x > 0``).
    U : Polytope
        Input constraints ``F_u u <= b_u`` (``b_u > 0``).
    x0 : numpy.ndarray, shape (n,)
        Initial state (the controller's state starts at 0).
    sigma_w : float
        Bound on ``||w_k||_inf``.
    sigma_eta : float
        Bound on ``||eta_k||_inf`` (0 for a controller without excitation).
    tol : float
        Times up to the first ``N`` with ``||A_cl^N||_inf <= tol`` are searched.

    Returns
    -------
    WorstCaseInputs

    Raises
    ------
    TypeError
        When ``X`` or ``U`` is not a Polytope.
    ValueError
        When the closed loop is unstable (no finite worst case) or a ``b`` is not positive.
    """
    for name, P in (("X", X), ("U", U)):
        check_type(P, name, Polytope)
        if np.any(P.b <= 0):
            raise ValueError(f"{name}.b must be positive (the origin inside {name}) for ratios")
    sigma_w, sigma_eta = as_nonneg(sigma_w, "sigma_w"), as_nonneg(sigma_eta, "sigma_eta")
    loop = closed_loop(controller, system)
    if not loop.is_stable:
        raise ValueError(f"the closed loop is unstable (spectral radius "
                         f"{loop.spectral_radius:.6g}): every constraint is violated eventually; "
                         f"there is no finite worst case to attain")
    n, d = system.n, system.d
    x0 = as_vector(x0, "x0", n)
    Bin = np.hstack([sigma_w * loop.B_w, sigma_eta * loop.B_eta])
    s0 = np.zeros(loop.A_cl.shape[0])
    s0[:n] = x0
    FC = np.vstack([X.F @ loop.C_x, U.F @ loop.C_u])             # every row: states, then inputs
    FD = np.vstack([np.zeros((X.F.shape[0], n + d)),
                    np.hstack([np.zeros((U.F.shape[0], n)), sigma_eta * U.F])])
    taps, free = _responses(loop.A_cl, Bin, FC, FD, s0, tol)
    ratios = (free + np.cumsum(np.abs(taps).sum(axis=2), axis=0)) / np.concatenate([X.b, U.b])
    k, j = np.unravel_index(int(np.argmax(ratios)), ratios.shape)
    ratio, k, j = float(ratios[k, j]), int(k), int(j)
    signal, row = ("x", j) if j < X.F.shape[0] else ("u", j - X.F.shape[0])
    v = np.sign(taps[k::-1, j, :])                  # v_{k-t} = sign(h_j(t)), t = k .. 0
    return WorstCaseInputs(signal, row, k, ratio, sigma_w * v[:, :n], sigma_eta * v[:, n:])


def _responses(A, Bin, FC, FD, s0, tol, max_taps=100000):
    """Taps ``h(0) = FD``, ``h(t) = FC A^(t-1) Bin`` (t = 1..N) and the free response
    ``FC A^k s0`` (k = 0..N), ``N`` the first power with ``||A^N||_inf <= tol``."""
    taps, free = [FD], [FC @ s0]
    S, s, Ak = Bin, s0, np.eye(A.shape[0])
    while len(taps) <= max_taps:
        taps.append(FC @ S)
        S, s, Ak = A @ S, A @ s, A @ Ak
        free.append(FC @ s)
        if np.abs(Ak).sum(axis=1).max() <= tol:
            return np.array(taps), np.array(free)
    raise ValueError(f"the closed loop did not decay to ||A^N||_inf <= {tol:g} within "
                     f"{max_taps} steps; raise tol")


@dataclass
class AttainedWorstCase:
    """A simulation under :class:`WorstCaseInputs`.

    Attributes
    ----------
    inputs : WorstCaseInputs
        What was applied.
    ratio : float
        The simulated ``F_j y_k / b_j`` at the targeted row and time (equals ``inputs.ratio`` up
        to rounding).
    peak : float
        The largest ratio of any row of ``X`` or ``U`` at any time of the simulation.
    """

    inputs: WorstCaseInputs
    ratio: float
    peak: float


def simulate_worst_case(controller, system, X, U, x0, sigma_w, sigma_eta=0.0, tol=1e-8):
    """Simulate ``controller`` on ``system`` under the inputs of :func:`worst_case_inputs`.

    Parameters
    ----------
    controller : SLSController, SynthesisResult or numpy.ndarray
        Simulated through its ``step`` (a SynthesisResult through ``controller()``).
    system : LinearSystem
        The plant.
    X : Polytope
        State constraints.
    U : Polytope
        Input constraints.
    x0 : numpy.ndarray, shape (n,)
        Initial state.
    sigma_w : float
        Bound on ``||w_k||_inf``.
    sigma_eta : float
        Bound on ``||eta_k||_inf``.
    tol : float
        Passed to :func:`worst_case_inputs`.

    Returns
    -------
    AttainedWorstCase

    Raises
    ------
    ValueError
        As :func:`worst_case_inputs` (an unstable closed loop).
    """
    inputs = worst_case_inputs(controller, system, X, U, x0, sigma_w, sigma_eta, tol)
    sim = controller
    if hasattr(controller, "controller") and callable(controller.controller):
        sim = controller.controller()
    traj = simulate(system, sim, x0, inputs.w, inputs.eta)
    rx = (traj.x @ X.F.T) / X.b                      # (k + 2, rows)
    ru = (traj.u @ U.F.T) / U.b                      # (k + 1, rows)
    hit = (rx if inputs.signal == "x" else ru)[inputs.k, inputs.row]
    return AttainedWorstCase(inputs, float(hit), float(max(rx.max(), ru.max())))
