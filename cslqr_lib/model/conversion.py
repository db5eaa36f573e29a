"""Plants as python-control writes them: a ``control.StateSpace`` to the discrete ``(A, B)`` of
eq. (1.1), sampled by zero-order hold when it is continuous, and back
(:meth:`cslqr_lib.LinearSystem.from_control` and ``LinearSystem.to_statespace`` are the public
entry points)."""
import numpy as np
from scipy.linalg import expm

from ..validation import as_matrix, as_positive, describe

#: Relative tolerance for "the same sample time" and for ``C = I``, ``D = 0``.
RTOL = 1e-12


def zero_order_hold(A_c, B_c, dt):
    """Exact discretisation of ``dx/dt = A_c x + B_c u`` with ``u`` held over each sample.

    ``[[A, B], [0, I]] = expm([[A_c, B_c], [0, 0]] dt)``, i.e. ``A = e^{A_c dt}`` and
    ``B = int_0^dt e^{A_c s} ds B_c`` (Van Loan's block-exponential).

    Parameters
    ----------
    A_c : numpy.ndarray, shape (n, n)
        Continuous state matrix.
    B_c : numpy.ndarray, shape (n, d)
        Continuous input matrix.
    dt : float
        Sample time, ``> 0``.

    Returns
    -------
    A : numpy.ndarray, shape (n, n)
    B : numpy.ndarray, shape (n, d)
    """
    n, d = B_c.shape
    M = np.zeros((n + d, n + d))
    M[:n, :n], M[:n, n:] = A_c, B_c
    E = expm(M * dt)
    return E[:n, :n], E[:n, n:]


def _timebase(sys_dt, dt):
    """``(continuous, sample time or None)`` from python-control's ``sys.dt`` and our ``dt``."""
    if sys_dt is None:
        raise ValueError("sys has an unspecified timebase (sys.dt is None); build it with "
                         "control.ss(A, B, C, D, dt=h) for a discrete plant or dt=0 for a "
                         "continuous one")
    if sys_dt is True:                          # discrete, sample time unspecified
        return False, dt
    sys_dt = float(sys_dt)
    if sys_dt == 0:
        if dt is None:
            raise ValueError("sys is continuous (sys.dt = 0): pass the sample time dt > 0 "
                             "(e.g. dt=0.05) to discretise it by zero-order hold")
        return True, dt
    if dt is not None and abs(dt - sys_dt) > RTOL * sys_dt:
        raise ValueError(f"sys is discrete with sample time sys.dt = {sys_dt:g} but dt = {dt:g} "
                         "was given; omit dt, or resample the plant first (e.g. "
                         "control.sample_system(control.d2c(sys), dt))")
    return False, sys_dt


def from_statespace(sys, dt=None):
    """``(A, B, dt)`` of the discrete plant (1.1) of a python-control ``StateSpace``.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous (``sys.dt == 0``: sampled by :func:`zero_order_hold` at ``dt``) or discrete.
    dt : float or None
        Sample time, ``> 0`` (see :meth:`cslqr_lib.LinearSystem.from_control`).

    Returns
    -------
    A : numpy.ndarray, shape (n, n)
    B : numpy.ndarray, shape (n, d)
    dt : float or None
        The sample time (``None`` for a discrete ``sys`` with ``dt=True`` and no ``dt``).

    Raises
    ------
    TypeError, ValueError
        As :meth:`cslqr_lib.LinearSystem.from_control`.
    """
    import control                              # optional at import time of the library
    if isinstance(sys, control.TransferFunction):
        raise TypeError("sys must be a control.StateSpace, got a TransferFunction; convert it "
                        "with control.ss(sys) (the state is then that realisation's, so choose "
                        "the boxes X for its coordinates)")
    if not isinstance(sys, control.StateSpace):
        raise TypeError(f"sys must be a control.StateSpace (e.g. control.ss(A, B, C, D, dt)), "
                        f"got {describe(sys)}")
    dt = None if dt is None else as_positive(dt, "dt")
    A, B = as_matrix(sys.A, "sys.A"), as_matrix(sys.B, "sys.B")
    n, d = B.shape
    C = as_matrix(sys.C, "sys.C")
    D = as_matrix(sys.D, "sys.D") if np.size(sys.D) else np.zeros((C.shape[0], d))
    scale = max(1.0, float(np.abs(C).max()))
    if C.shape != (n, n) or np.abs(C - np.eye(n)).max() > RTOL * scale or \
            np.abs(D).max() > RTOL * scale:
        raise ValueError(f"sys.C must be the {n} x {n} identity and sys.D zero (got C of shape "
                         f"{C.shape}): the method is state feedback on the measured state and "
                         "uses only A and B; pass control.ss(sys.A, sys.B, numpy.eye(n), 0, "
                         "dt=sys.dt)")
    continuous, dt = _timebase(sys.dt, dt)
    if continuous:
        A, B = zero_order_hold(A, B, dt)
    return A, B, dt


def to_statespace(A, B, dt=None):
    """The discrete plant ``(A, B)`` of (1.1) as ``control.ss(A, B, I, 0, dt)``, signals named.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
        State matrix.
    B : numpy.ndarray, shape (n, d)
        Input matrix.
    dt : float or None
        Sample time (``None``: python-control's ``True``, discrete with unspecified sample time).

    Returns
    -------
    control.StateSpace
        Inputs ``u[0..d-1]``, states and outputs ``x[0..n-1]``.
    """
    import control
    n, d = B.shape
    names = [f"x[{i}]" for i in range(n)]
    return control.ss(A, B, np.eye(n), np.zeros((n, d)), dt=True if dt is None else dt,
                      inputs=[f"u[{i}]" for i in range(d)], outputs=names, states=names,
                      name="plant")
