"""Checks of objects: an argument's class, the randomness ``rng`` and a cvxpy solver name;
:mod:`cslqr_lib.validation` states the conventions."""
import numbers

import numpy as np

from .scalars import describe


def check_type(value, name, kind, allow_none=False, hint=""):
    """Refuse a value that is not an instance of ``kind`` (``None`` too, unless allowed).

    Parameters
    ----------
    value : object
        The argument.
    name : str
        The argument's name, used in error messages.
    kind : type
        The class required.
    allow_none : bool, optional
        Whether ``None`` is accepted.
    hint : str, optional
        Put after the class name in the message (e.g. what the argument is for).

    Returns
    -------
    object
        ``value`` itself.

    Raises
    ------
    TypeError
        ``"<name> must be a <kind>[ or None]<hint>, got <type>"``.
    """
    if isinstance(value, kind) or (allow_none and value is None):
        return value
    article = "an" if kind.__name__[0] in "AEIOU" else "a"
    raise TypeError(f"{name} must be {article} {kind.__name__}{' or None' if allow_none else ''}"
                    f"{hint}, got {type(value).__name__}")


def as_rng(value, name="rng"):
    """Randomness: ``None`` (fresh entropy), an int seed >= 0, or a ``numpy.random.Generator``.

    Parameters
    ----------
    value : None, int or numpy.random.Generator
        The seed or generator (a generator is returned itself, so its stream continues).
    name : str, optional
        The argument's name, used in error messages.

    Returns
    -------
    numpy.random.Generator

    Raises
    ------
    TypeError
        For any other type (a float, a string, a ``RandomState``, a bool).
    ValueError
        For a negative seed.
    """
    if value is None or isinstance(value, np.random.Generator):
        return np.random.default_rng(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be None, an int seed >= 0 or a numpy.random.Generator "
                        f"(np.random.default_rng(seed)), got {describe(value)}")
    if value < 0:
        raise ValueError(f"{name} must be an int seed >= 0, got {value!r}")
    return np.random.default_rng(int(value))


def as_solver(value, name="solver", usable=None):
    """A cvxpy solver name, upper-cased and checked against the installed solvers.

    Parameters
    ----------
    value : str or None
        The name in any case (``"clarabel"``), or ``None`` (the library's fallback chain).
    name : str, optional
        The argument's name, used in error messages.
    usable : sequence of str or None, optional
        The solvers the caller can use (e.g. those that take the H-infinity cuts); ``None``
        for any installed solver.

    Returns
    -------
    str or None
        The upper-case name, or ``None``.

    Raises
    ------
    TypeError
        If ``value`` is not a string or ``None``.
    ValueError
        If the solver is unknown or not installed (listing the installed ones), or installed
        but not in ``usable`` (listing those).
    """
    if value is None:
        return None
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a cvxpy solver name (str) or None, got {describe(value)}")
    import cvxpy
    installed = cvxpy.installed_solvers()
    upper = value.strip().upper()
    if upper not in installed:
        raise ValueError(f"{name} = {value!r} is not an installed cvxpy solver; installed: "
                         f"{', '.join(installed)} (or {name}=None for the default chain)")
    if usable is not None and upper not in usable:
        ok = [s for s in usable if s in installed]
        raise ValueError(f"{name} = {value!r} is installed but cannot solve these programs; use "
                         f"one of {', '.join(ok)} (or {name}=None for the default chain)")
    return upper
