"""Array checks: real, finite, of the expected number of axes and shape (matrices, vectors, FIR
taps); :mod:`cslqr_lib.validation` states the conventions."""
import numpy as np


def as_real_array(value, name, what="a numeric array"):
    """Return ``value`` as a float array; complex and non-numeric input is refused.

    Parameters
    ----------
    value : array_like
        Any shape.
    name : str
        The argument's name, used in error messages.
    what : str, optional
        What the argument should be, for the messages (e.g. ``"a 2-D numeric array"``).

    Returns
    -------
    numpy.ndarray
        A float copy of ``value``, same shape.

    Raises
    ------
    TypeError
        If ``value`` is ``None``, a string, complex, ragged or not numeric.
    """
    if value is None or isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be {what}, got {type(value).__name__}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:          # ragged nested sequences
        raise TypeError(f"{name} must be {what}: {exc}") from None
    if arr.dtype.kind == "c":
        raise TypeError(f"{name} must be real, got complex entries (dtype {arr.dtype}); "
                        f"pass {name}.real if the imaginary parts are meant to be zero")
    try:
        return np.array(arr, dtype=float)
    except (TypeError, ValueError) as exc:          # strings, objects, complex objects
        raise TypeError(f"{name} must be {what}: {exc}") from None


def check_finite(arr, name):
    """Refuse NaN and inf entries.

    Parameters
    ----------
    arr : numpy.ndarray
        Any shape, float.
    name : str
        The argument's name, used in error messages.

    Returns
    -------
    numpy.ndarray
        ``arr`` itself.

    Raises
    ------
    ValueError
        Naming how many entries are not finite and the first of them.
    """
    bad = ~np.isfinite(arr)
    if bad.any():
        first = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name} contains {int(bad.sum())} NaN or inf entries (the first at "
                         f"index {first if len(first) != 1 else first[0]}); pass finite numbers")
    return arr


def _fits(shape, got):
    return len(shape) == len(got) and all(w is None or w == g for w, g in zip(shape, got))


def _check_shape(arr, name, shape):
    if shape is not None and any(w is not None and w != g for w, g in zip(shape, arr.shape)):
        want = tuple("*" if s is None else s for s in shape)
        hint = ""
        if arr.ndim == 2 and len(shape) == 2 and _fits(shape, arr.shape[::-1]):
            # python-control lays signals out (n, T); this library one row per time step.
            hint = f"; transposed? pass shape {arr.shape[::-1]} ({name}.T)"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}{hint}".replace("'", ""))


def as_matrix(value, name, shape=None):
    """Return ``value`` as a finite real 2-D float array, optionally of ``shape``.

    Parameters
    ----------
    value : array_like, shape (p, m)
        The matrix.
    name : str
        The argument's name, used in error messages.
    shape : tuple of (int or None), optional
        Required shape; an entry ``None`` allows any size along that axis.

    Returns
    -------
    numpy.ndarray, shape (p, m)
        A float copy of ``value``.

    Raises
    ------
    TypeError
        If ``value`` is not numeric, is complex, a string or ``None``.
    ValueError
        If it is not 2-D, is empty, has NaN or inf entries, or has the wrong shape.
    """
    arr = as_real_array(value, name, "a 2-D numeric array")
    if arr.ndim != 2:
        raise ValueError(f"{name} must be 2-D, got an array of shape {arr.shape}; "
                         "use np.atleast_2d or reshape it")
    if arr.size == 0:
        raise ValueError(f"{name} is empty (shape {arr.shape})")
    check_finite(arr, name)
    _check_shape(arr, name, shape)
    return arr


def as_vector(value, name, size=None):
    """Return ``value`` as a finite real 1-D float array (a row or column is flattened).

    Parameters
    ----------
    value : array_like, shape (m,), (m, 1) or (1, m)
        The vector.
    name : str
        The argument's name, used in error messages.
    size : int or None, optional
        Required number of entries.

    Returns
    -------
    numpy.ndarray, shape (m,)
        A float copy of ``value``.

    Raises
    ------
    TypeError
        If ``value`` is not numeric or is complex.
    ValueError
        If it is not a vector, has NaN or inf entries, or has the wrong size.
    """
    arr = as_real_array(value, name, "a 1-D numeric array")
    if arr.ndim == 2 and 1 in arr.shape:
        arr = arr.ravel()
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a vector, got an array of shape {arr.shape}")
    check_finite(arr, name)
    if size is not None and arr.size != size:
        raise ValueError(f"{name} must have {size} entries, got {arr.size}")
    return arr


def as_taps(value, name="taps", shape=None):
    """FIR taps as a finite real array of shape (L, p, m); index 0 is the z^-1 tap.

    Parameters
    ----------
    value : array_like, shape (L, p, m) or (p, m)
        The taps; a single 2-D tap is read as ``L = 1``.
    name : str, optional
        The argument's name, used in error messages.
    shape : tuple of (int or None), optional
        Required shape ``(L, p, m)``; ``None`` entries are free.

    Returns
    -------
    numpy.ndarray, shape (L, p, m)
        A float copy of the taps.

    Raises
    ------
    TypeError
        If ``value`` is not numeric or is complex.
    ValueError
        If it does not have 3 axes, is empty, has NaN or inf entries or the wrong shape.
    """
    arr = as_real_array(value, name, "a numeric array of shape (L, p, m)")
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3:
        raise ValueError(f"{name} must have shape (L, p, m), got {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty (shape {arr.shape}); pass at least one tap")
    check_finite(arr, name)
    _check_shape(arr, name, shape)
    return arr
