"""A result one call away from what a control engineer checks: the true cost, the exact
worst-case margins and the worst-case tube of a :class:`~cslqr_lib.SynthesisResult`.

These are thin methods over ``analysis/`` (:func:`~cslqr_lib.analysis.closed_loop.true_cost`,
:func:`~cslqr_lib.analysis.batch.worst_case_peaks`, :func:`~cslqr_lib.analysis.tube.worst_case_tube`
and :func:`~cslqr_lib.analysis.bruteforce.exact_worst_case`). ``analysis/`` sits above ``sls/``
in the layers (docs/architecture.md), so the methods are defined here, on the facade's layer,
and attached to the class when this module is imported (:func:`attach`; the facade imports it
with ``cl.synthesize``, ``cl.SynthesisResult``, ``cl.safe_learning_loop``,
``cl.LearningHistory``); ``res.plot`` comes the same way from :mod:`cslqr_lib.plotting.results`
when ``cslqr_lib.plotting`` is imported.
"""
import dataclasses
from dataclasses import dataclass

import numpy as np

from .analysis.batch import worst_case_peaks
from .analysis.bruteforce import exact_worst_case
from .analysis.closed_loop import true_cost as closed_loop_cost
from .analysis.tube import Tube, worst_case_tube
from .model.systems import LinearSystem
from .sls.synthesis import SynthesisResult
from .validation import as_int, as_vector, check_type

MAX_HORIZON = 100_000


@dataclass(frozen=True)
class Margins:
    """Exact worst-case use of the constraints by a controller on one system.

    Attributes
    ----------
    state_ratio : float
        ``max_{k, j} (worst F_j x_k) / b_j`` over every admissible ``w`` (and ``eta``);
        ``<= 1``: no disturbance can violate ``X`` on this system; ``inf`` if unstable.
    input_ratio : float
        The same for ``u`` and ``U``.
    """

    state_ratio: float
    input_ratio: float

    @property
    def margin(self):
        """``1 - max(state_ratio, input_ratio)``: the smallest share of a constraint left
        (``>= 0``: safe; the loop's ``Evaluation.margin``)."""
        return 1.0 - max(self.state_ratio, self.input_ratio)

    def __repr__(self):
        return (f"Margins(margin = {self.margin:.4g}: state ratio {self.state_ratio:.4g}, "
                f"input ratio {self.input_ratio:.4g})")


def _system(system):
    check_type(system, "system", LinearSystem)
    return system


def _x0(self, x0):
    return self.problem.x0 if x0 is None else as_vector(x0, "x0", self.problem.n)


def true_cost(self, system):
    """The LQR cost ``J(A, B, K)`` (Section 2.1, H2 norm, not squared) of this controller on a
    given (e.g. the true) system, with the problem's ``Q``, ``R``.

    Parameters
    ----------
    system : LinearSystem
        The plant it runs on.

    Returns
    -------
    float
        ``J``; ``inf`` when the closed loop is unstable (compare with ``res.bound``, which
        bounds it for every system in the set designed against, (3.1)).
    """
    system = _system(system)
    return closed_loop_cost(self, system, self.problem.Q, self.problem.R)


def margins(self, system, x0=None):
    """The exact worst case of the constraints for this controller on a given system.

    Over *every* ``||w_k||_inf <= sigma_w`` and, for a learning controller, every excitation
    ``||eta_k||_inf <= sigma_eta``, over all times
    (:func:`~cslqr_lib.analysis.batch.worst_case_peaks`).

    Parameters
    ----------
    system : LinearSystem
        The plant (e.g. the true system).
    x0 : array_like, shape (n,), or None
        Initial state; default the problem's.

    Returns
    -------
    Margins
        ``margin >= 0`` means safe on ``system``.
    """
    system = _system(system)
    p = self.problem
    state, inp = worst_case_peaks(self, system, p.X, p.U, _x0(self, x0), p.sigma_w, self.sigma_eta)
    return Margins(state, inp)


def tube(self, system=None, horizon=None):
    """The worst-case tube of every state and input coordinate, ``k = 0..horizon``.

    Without ``system``: the certified tube of the design, (3.2) on the design model with the
    tightening ``c_tau`` (``res.c_tau``) and the disturbance bound designed for
    (:func:`~cslqr_lib.analysis.tube.worst_case_tube`; the input tube includes the excitation
    ``+-sigma_eta``): the constraints hold inside it for every system in the set. With
    ``system``: the exact tube of the closed loop on that system over every
    ``||w_k||_inf <= sigma_w`` (:func:`~cslqr_lib.analysis.bruteforce.exact_worst_case`,
    without excitation).

    Parameters
    ----------
    system : LinearSystem or None
        The plant for the exact tube, or ``None`` for the design's certified one.
    horizon : int or None
        Last time ``k``, ``>= 1``; default ``2 L``.

    Returns
    -------
    x : Tube
        Of the states (``F = I``, rows are coordinates).
    u : Tube
        Of the inputs.
    """
    horizon = 2 * self.L if horizon is None else as_int(horizon, "horizon", 1, MAX_HORIZON)
    p = self.problem
    if system is None:
        tx = worst_case_tube(self.phi_x, p.x0, self.sigma_w_eff, c_tau=self.c_tau,
                             horizon=horizon, tighten_k0=False)
        tu = worst_case_tube(self.phi_u, p.x0, self.sigma_w_eff, c_tau=self.c_tau,
                             horizon=horizon, tighten_k0=True)
        return tx, dataclasses.replace(tu, upper=tu.upper + self.sigma_eta,
                                       lower=tu.lower - self.sigma_eta)
    system = _system(system)
    out = []
    for signal, m in (("x", p.n), ("u", p.d)):
        w = exact_worst_case(system, self.controller(), p.x0, p.sigma_w, np.eye(m), T=horizon,
                             signal=signal)
        out.append(Tube(k=np.arange(horizon + 1), upper=w.upper, lower=w.lower, F=np.eye(m)))
    return tuple(out)


def attach():
    """Make :func:`true_cost`, :func:`margins` and :func:`tube` methods of
    :class:`~cslqr_lib.SynthesisResult` (done once, when this module is imported)."""
    for fn in (true_cost, margins, tube):
        setattr(SynthesisResult, fn.__name__, fn)


attach()
