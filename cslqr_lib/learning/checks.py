"""The checks of the bootstrap's arguments, shared by
:func:`cslqr_lib.learning.bootstrap.bootstrap_estimate` and
:func:`cslqr_lib.learning.schedule.bootstrap_schedule`."""
import math
import numbers

from ..validation import MAX_REPLICATES, as_positive_int


def check_bootstrap_args(confidence, n_boot, min_excitation):
    """``confidence``, ``n_boot`` and ``min_excitation`` checked (module docstring).

    Parameters
    ----------
    confidence : float
        In (0, 1).
    n_boot : int
        Replicates; at least ``max(20, 2 / (1 - confidence))``.
    min_excitation : float
        In [0, 1).

    Returns
    -------
    (float, int)
        ``confidence`` and ``n_boot``.

    Raises
    ------
    TypeError, ValueError
        Naming the argument, its value and the fix.
    """
    if isinstance(confidence, bool) or not isinstance(confidence, numbers.Real):
        raise TypeError(f"confidence must be a number in (0, 1), got {confidence!r}")
    confidence = float(confidence)
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie strictly between 0 and 1 (e.g. 0.95), got "
                         f"{confidence!r}")
    n_boot = as_positive_int(n_boot, "n_boot", MAX_REPLICATES)
    need = max(20, math.ceil(2 / (1 - confidence) - 1e-9))
    if n_boot < need:
        raise ValueError(f"n_boot = {n_boot} replicates cannot resolve the {confidence:g} "
                         f"quantile (at least two replicates must lie above it): use "
                         f"n_boot >= {need}")
    if isinstance(min_excitation, bool) or not isinstance(min_excitation, numbers.Real) \
            or not 0 <= min_excitation < 1:
        raise ValueError(f"min_excitation must be a number in [0, 1), got {min_excitation!r}")
    return confidence, n_boot
