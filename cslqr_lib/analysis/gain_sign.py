"""The sign convention of a static gain: this library's feedback is ``u = +K x`` (eq. 5.1);
``control.dlqr`` and most textbooks write ``u = -K x``. A gain of the other convention passed in
gives a closed loop ``A - B K`` instead of ``A + B K``; :func:`warn_if_negated` catches the
obvious case."""
import warnings

import numpy as np


def spectral_radius(M):
    """``max |lambda_i(M)|``.

    Parameters
    ----------
    M : numpy.ndarray, shape (n, n)
        A square matrix.

    Returns
    -------
    float
    """
    return float(np.max(np.abs(np.linalg.eigvals(M)))) if M.size else 0.0


def warn_if_negated(K, system, name="controller", stacklevel=3):
    """Warn when ``A + B K`` is unstable but ``A - B K`` is stable: ``K`` is most likely a gain
    for ``u = -K x`` (e.g. from ``control.dlqr``) passed where ``u = +K x`` is meant.

    Parameters
    ----------
    K : numpy.ndarray, shape (d, n)
        The static gain as given.
    system : LinearSystem
        The plant.
    name : str
        The argument's name, for the message.
    stacklevel : int
        Of the warning (``warnings.warn``).

    Returns
    -------
    bool
        Whether it warned.

    Warns
    -----
    UserWarning
        Naming both spectral radii and the fix (pass ``-K``).
    """
    plus = spectral_radius(system.A + system.B @ K)
    minus = spectral_radius(system.A - system.B @ K)
    if plus >= 1 and minus < 1:
        warnings.warn(f"{name}: the closed loop A + B K is unstable (spectral radius {plus:.4g}) "
                      f"but A - B K is stable ({minus:.4g}); this library's feedback is u = +K x, "
                      f"so a gain from control.dlqr (u = -K x) must be passed as -K",
                      UserWarning, stacklevel=stacklevel)
        return True
    return False
