"""Scalar checks: bounded real numbers, bounded integers, flags and choices;
:mod:`cslqr_lib.validation` states the conventions."""
import numbers

import numpy as np

# Size bounds, checked before any work (beyond them memory or time runs out first).
#: Largest FIR length any synthesis accepts (the program grows linearly in ``L``).
MAX_FIR_LENGTH = 2000
#: Largest dimension of a generated set (e.g. :meth:`cslqr_lib.Polytope.box`).
MAX_DIM = 1000
#: Most steps of one simulated episode that the library generates itself.
MAX_STEPS = 10 ** 6
#: Most learning episodes of one run.
MAX_EPISODES = 1000
#: Most bootstrap replicates.
MAX_REPLICATES = 10 ** 5


def describe(value):
    """A short description of ``value`` for an error message: an array's shape and dtype, or a
    shortened ``repr`` and the type.

    Parameters
    ----------
    value : object
        Anything.

    Returns
    -------
    str
    """
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    text = repr(value)
    return (text if len(text) <= 60 else text[:57] + "...") + f" ({type(value).__name__})"


def _interval(low, high, low_open, high_open):
    if high == np.inf:
        return f"{'>' if low_open else '>='} {low:g}"
    return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


def _number(value, name, kind, what):
    """The type check of :func:`as_real` and :func:`as_int`: an instance of ``kind``
    (``numbers.Real`` or ``numbers.Integral``) that is not a bool."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, kind):
        raise TypeError(f"{name} must be {what}, got {describe(value)}")


def _inside(value, low, high, low_open=False, high_open=False):
    """The range test of :func:`as_real` and :func:`as_int` (``None`` ends are unbounded)."""
    low = -np.inf if low is None else low
    high = np.inf if high is None else high
    return not (value < low or value > high or (low_open and value == low)
                or (high_open and value == high))


def as_real(value, name, low=-np.inf, high=np.inf, low_open=False, high_open=False, hint=""):
    """A finite real number in a given interval (tolerances, budgets, levels).

    Parameters
    ----------
    value : float
        The number (a ``bool`` or a complex number is refused).
    name : str
        The argument's name, used in error messages.
    low, high : float, optional
        The interval's ends.
    low_open, high_open : bool, optional
        Whether the ends are excluded.
    hint : str, optional
        Appended to the range message (e.g. why the bound is there).

    Returns
    -------
    float
        ``value`` as a Python float.

    Raises
    ------
    TypeError
        If ``value`` is not a real number.
    ValueError
        If it is NaN, infinite or outside the interval (the message states the interval).
    """
    _number(value, name, numbers.Real, "a real number")
    value = float(value)
    where = _interval(low, high, low_open, high_open)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be a finite number {where}, got {value!r}")
    if not _inside(value, low, high, low_open, high_open):
        raise ValueError(f"{name} must be a finite number {where}, got {value!r}{hint}")
    return value


def as_nonneg(value, name):
    """A finite real number >= 0 (:func:`as_real` on ``[0, inf)``).

    Parameters
    ----------
    value : float
        The number.
    name : str
        The argument's name, used in error messages.

    Returns
    -------
    float
        ``value`` as a float.
    """
    return as_real(value, name, 0.0)


def as_positive(value, name):
    """A finite real number > 0 (:func:`as_real` on ``(0, inf)``).

    Parameters
    ----------
    value : float
        The number.
    name : str
        The argument's name, used in error messages.

    Returns
    -------
    float
        ``value`` as a float.
    """
    return as_real(value, name, 0.0, low_open=True)


def as_unit_interval(value, name):
    """A number in [0, 1) such as gamma or tau (:func:`as_real`).

    Parameters
    ----------
    value : float
        The number.
    name : str
        The argument's name, used in error messages.

    Returns
    -------
    float
        ``value`` as a float.
    """
    return as_real(value, name, 0.0, 1.0, high_open=True,
                   hint="; the small-gain argument needs it below 1")


def as_int(value, name, low=None, high=None, hint=""):
    """A Python or numpy integer in ``[low, high]`` (sizes, lengths, counts).

    Parameters
    ----------
    value : int
        The integer (a ``bool`` or a float such as ``5.0`` is refused).
    name : str
        The argument's name, used in error messages.
    low, high : int or None, optional
        Bounds (``None``: unbounded on that side).
    hint : str, optional
        Appended to the range message (e.g. why the bound is there).

    Returns
    -------
    int
        ``value`` as a Python int.

    Raises
    ------
    TypeError
        If ``value`` is not an integer.
    ValueError
        If it lies outside the bounds (the message states them).
    """
    if low == 1:
        what = "a positive integer" + ("" if high is None else f" <= {high}")
    elif high is None or low is None:
        what = "an integer" + ("" if low is None else f" >= {low}") + \
            ("" if high is None else f" <= {high}")
    else:
        what = f"an integer in [{low}, {high}]"
    _number(value, name, numbers.Integral, what)
    if not _inside(value, low, high):
        raise ValueError(f"{name} must be {what}, got {value!r}{hint}")
    return int(value)


def as_positive_int(value, name, high=None):
    """An integer >= 1 (FIR lengths, horizons), optionally ``<= high``.

    Parameters
    ----------
    value : int
        The integer.
    name : str
        The argument's name, used in error messages.
    high : int or None, optional
        Upper bound.

    Returns
    -------
    int
        ``value`` as a Python int.
    """
    return as_int(value, name, 1, high)


def as_bool(value, name):
    """A flag: ``True``/``False`` or a ``numpy.bool_``; anything else (``"no"``, 0, None) is refused.

    Parameters
    ----------
    value : bool
        The flag.
    name : str
        The argument's name, used in error messages.

    Returns
    -------
    bool

    Raises
    ------
    TypeError
        If ``value`` is not a boolean (a string such as ``"no"`` would count as true).
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise TypeError(f"{name} must be True or False, got {describe(value)}")


def as_choice(value, name, choices):
    """One of a few strings or integers (``method``, ``factor``, ``start_k``).

    Parameters
    ----------
    value : str or int
        The choice (a ``bool`` or a float is refused).
    name : str
        The argument's name, used in error messages.
    choices : tuple of (str or int)
        The allowed values.

    Returns
    -------
    str or int
        ``value`` (an int as a Python int).

    Raises
    ------
    ValueError
        If ``value`` is not one of ``choices``.
    """
    ok = isinstance(value, (str, numbers.Integral)) and not isinstance(value, (bool, np.bool_))
    if not ok or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}, "
                         f"got {describe(value)}")
    return value if isinstance(value, str) else int(value)
