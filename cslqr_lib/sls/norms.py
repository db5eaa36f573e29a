"""System norms of FIR maps ``G(z) = sum_{k=1}^L G_k z^-k``.

Taps are arrays of shape (L, p, m) with ``taps[0] = G_1`` (the paper's
``Phi(1)``). The H2 and L1 norms are exact; :func:`hinf_norm` returns a
*certified upper bound* on the H-infinity norm (Section 1.2 defines all three).

Arguments are checked once, where they enter: each public function validates its taps
(:func:`cslqr_lib.validation.as_taps`) and then works through the module's underscore functions,
which take taps already checked (a finite float array of shape (L, p, m)) and never check them
again, so one :func:`hinf_bounds` call checks its taps once however many frequency chunks it
evaluates.
"""
import warnings

import numpy as np

from ..validation import as_int, as_real, as_taps

#: The range of ``rtol`` :func:`hinf_bounds` accepts (below it the branch and bound needs
#: millions of frequencies; at 1 the bracket is a factor of 2).
RTOL_RANGE = (1e-9, 1.0)
#: Most frequencies :func:`hinf_bounds` evaluates in one refinement round.
MAX_CELLS = 2 ** 21
#: Largest initial grid :func:`hinf_bounds` accepts.
MAX_GRID = 2 ** 20 + 1


def _finite(value, taps):
    """``value`` as a float, or the library's ValueError when it overflowed."""
    if not np.isfinite(value):
        raise ValueError(f"taps are too large for floating point (the norm overflows; largest "
                         f"entry {np.abs(taps).max():.3g}); rescale them")
    return float(value)


def h2_norm(taps):
    """``||G||_H2 = sqrt(sum_k ||G_k||_F^2)`` (Section 1.2). Exact.

    Parameters
    ----------
    taps : array_like, shape (L, p, m)
        ``taps[k-1] = G_k``.

    Returns
    -------
    float

    Raises
    ------
    TypeError, ValueError
        For complex, non-finite or non-numeric taps, or a norm that overflows.
    """
    taps = as_taps(taps)
    with np.errstate(over="ignore"):
        return _finite(np.sqrt(np.sum(taps ** 2)), taps)


def l1_norm(taps):
    """``||G||_L1``: the l_inf -> l_inf gain, i.e. the largest row sum of ``|[G_L, ..., G_1]|``.

    Eq. 3.3 for FIR maps. Exact.

    Parameters
    ----------
    taps : array_like, shape (L, p, m)
        ``taps[k-1] = G_k``.

    Returns
    -------
    float

    Raises
    ------
    TypeError, ValueError
        For complex, non-finite or non-numeric taps, or a norm that overflows.
    """
    taps = as_taps(taps)
    with np.errstate(over="ignore"):
        return _finite(np.max(np.abs(taps).sum(axis=(0, 2))), taps)


def freq_response(taps, omegas):
    """``G(e^{j w})`` for each ``w`` in ``omegas``.

    Parameters
    ----------
    taps : array_like, shape (L, p, m)
        ``taps[k-1] = G_k``.
    omegas : array_like, shape (K,)
        Frequencies.

    Returns
    -------
    numpy.ndarray, shape (K, p, m), complex
    """
    return _freq_response(as_taps(taps), omegas)


def _freq_response(taps, omegas):
    """:func:`freq_response` of checked taps (module docstring)."""
    k = np.arange(1, taps.shape[0] + 1)
    E = np.exp(-1j * np.outer(np.asarray(omegas, dtype=float), k))
    return np.einsum("wk,kpm->wpm", E, taps)


def _sigma_max(G):
    return np.linalg.norm(G, ord=2, axis=(1, 2))


def sigma_on_grid(taps, n_grid):
    """``sigma_max(G(e^{jw}))`` on ``n_grid`` equispaced points of ``[0, pi]`` (FFT; real taps
    make ``[0, pi]`` enough).

    Parameters
    ----------
    taps : array_like, shape (L, p, m)
        ``taps[k-1] = G_k``.
    n_grid : int
        Number of grid points.

    Returns
    -------
    omegas : numpy.ndarray, shape (n_grid,)
    sigma : numpy.ndarray, shape (n_grid,)
        A lower bound on the norm at each point (not a certificate).
    """
    return _sigma_on_grid(as_taps(taps), n_grid)


def _sigma_on_grid(taps, n_grid):
    """:func:`sigma_on_grid` of checked taps (module docstring)."""
    M = 2 * (n_grid - 1)
    padded = np.zeros((M,) + taps.shape[1:])
    padded[1:taps.shape[0] + 1] = taps
    Gf = np.fft.fft(padded, axis=0)[:n_grid]   # sum_k G_k exp(-2 pi i m k / M)
    return np.pi * np.arange(n_grid) / (n_grid - 1), _sigma_max(Gf)


def _check_bracket_args(taps, rtol, n_grid, max_iter):
    taps = as_taps(taps)
    rtol = as_real(rtol, "rtol", *RTOL_RANGE, hint=" (the relative width of the bracket; "
                   "below 1e-9 the branch and bound would need millions of frequencies)")
    if n_grid is not None:
        low = (taps.shape[0] + 2) // 2 + 1
        n_grid = as_int(n_grid, "n_grid", low, MAX_GRID,
                        hint=f" (the FFT of L = {taps.shape[0]} taps needs n_grid >= {low})")
    return taps, rtol, n_grid, as_int(max_iter, "max_iter", 0, 1000)


def _sigma_at(taps, omegas):
    """``sigma_max(G(e^{jw}))`` at ``omegas``, in chunks that keep the memory bounded."""
    size = max(256, 2 ** 22 // (taps.shape[0] + taps.shape[1] * taps.shape[2]))
    return np.concatenate([_sigma_max(_freq_response(taps, omegas[i:i + size]))
                           for i in range(0, len(omegas), size)])


def hinf_bounds(taps, rtol=1e-4, n_grid=None, max_iter=60):
    """Certified bracket ``lower <= ||G||_Hinf <= upper`` with ``upper <= lower (1 + rtol)``.

    Branch and bound on ``[0, pi]``: ``w -> sigma_max(G(e^{jw}))`` is Lipschitz
    with constant ``sum_k k ||G_k||_2``, so a cell of radius ``r`` around a
    sample ``sigma`` cannot exceed ``sigma + Lip r``. Cells that could still beat
    the best sample by more than ``rtol`` are split in eight until none is left.

    Parameters
    ----------
    taps : array_like, shape (L, p, m)
        ``taps[k-1] = G_k``, real and finite.
    rtol : float
        Target relative width of the bracket, in ``[1e-9, 1]`` (:data:`RTOL_RANGE`).
    n_grid : int or None
        Initial FFT grid on ``[0, pi]``, in ``[(L + 2) // 2 + 1, MAX_GRID]`` (default
        ``max(257, 16 L + 1)``).
    max_iter : int
        Refinement rounds, in ``[0, 1000]``, before returning the (looser) honest bracket.

    Returns
    -------
    lower, upper : float
        The bracket.
    omega : float
        A frequency where ``lower`` is attained.

    Raises
    ------
    TypeError, ValueError
        For complex, non-finite or non-numeric taps, or an argument out of its range.

    Warns
    -----
    RuntimeWarning
        When a round would evaluate more than :data:`MAX_CELLS` frequencies: the (looser)
        honest bracket reached so far is returned.
    """
    taps, rtol, n_grid, max_iter = _check_bracket_args(taps, rtol, n_grid, max_iter)
    L = taps.shape[0]
    with np.errstate(over="ignore", invalid="ignore"):
        lip = float(sum((k + 1) * np.linalg.norm(taps[k], 2) for k in range(L)))
    if lip == 0.0:
        return 0.0, 0.0, 0.0
    _finite(lip, taps)                       # sum_k k ||G_k||_2 bounds every value below
    n_grid = n_grid or max(257, 16 * L + 1)
    omegas, sig = _sigma_on_grid(taps, n_grid)
    radius = np.pi / (n_grid - 1) / 2
    best = int(np.argmax(sig))
    lower, w_best = float(sig[best]), float(omegas[best])
    centers, values = omegas, sig
    for _ in range(max_iter):
        open_ = values + lip * radius > lower * (1 + rtol) + 1e-15
        if not open_.any():
            return lower, lower * (1 + rtol) if lower > 0 else lip * radius, w_best
        c = centers[open_]
        if 8 * len(c) > MAX_CELLS:
            warnings.warn(f"hinf_bounds: refining to rtol = {rtol:g} would evaluate "
                          f"{8 * len(c)} frequencies in one round (more than {MAX_CELLS}); "
                          "the looser honest bracket is returned: use a larger rtol",
                          RuntimeWarning, stacklevel=2)
            break
        offs = (2 * np.arange(8) - 7) / 8 * radius
        centers = np.clip((c[:, None] + offs[None, :]).ravel(), 0.0, np.pi)
        radius /= 8
        values = _sigma_at(taps, centers)
        i = int(np.argmax(values))
        if values[i] > lower:
            lower, w_best = float(values[i]), float(centers[i])
    # Did not close the gap: return the honest (looser) bound.
    # cells closed in earlier rounds were below lower (1 + rtol); the open ones are bounded here
    upper = float(max(lower * (1 + rtol), np.max(values + lip * radius)))
    return lower, upper, w_best


def hinf_norm(taps, rtol=1e-4):
    """Certified upper bound on ``||G||_Hinf``, within ``rtol`` of the true norm.

    ``||G||_Hinf = sup_w sigma_max(G(e^{jw}))`` (Section 1.2). A frequency grid
    alone gives only a lower bound; see :func:`hinf_bounds` for the certificate.

    Parameters
    ----------
    taps : array_like, shape (L, p, m)
        ``taps[k-1] = G_k``.
    rtol : float
        Relative accuracy, in ``[1e-9, 1]`` (:func:`hinf_bounds`).

    Returns
    -------
    float
        The upper end of :func:`hinf_bounds`.
    """
    return hinf_bounds(taps, rtol=rtol)[1]


def stack_taps(phi_x, phi_u, scale_x=1.0, scale_u=1.0):
    """Taps of ``[scale_x Phi_x; scale_u Phi_u]`` (the map whose norms (3.3) bounds).

    Parameters
    ----------
    phi_x : array_like, shape (L, n, n)
    phi_u : array_like, shape (L, d, n)
    scale_x, scale_u : float
        Weights, e.g. ``eps_A_2`` and ``eps_B_2``.

    Returns
    -------
    numpy.ndarray, shape (L, n + d, n)
    """
    return np.concatenate([scale_x * np.asarray(phi_x), scale_u * np.asarray(phi_u)], axis=1)
