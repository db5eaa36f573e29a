"""Model errors on (and inside) the boundary of the error budget, for checking Theorem 3.1 at
scale (:mod:`cslqr_lib.analysis.safety`).

The budget of Section 1 is the set of errors ``(Delta_A, Delta_B)`` with
``||Delta_A||_2 <= eps_A_2``, ``||Delta_A||_inf <= eps_A_inf`` and the same for ``Delta_B``
(``||.||_inf`` is the largest absolute row sum). It is the product of one convex set per matrix.

What "on the boundary" means here (:func:`classify`, per matrix ``D`` with bounds
``eps_2``, ``eps_inf``, relative tolerance ``rtol``):

* ``D`` is *at its bound* when ``||D||_2 = eps_2`` or ``||D||_inf = eps_inf``;
* an error is *on the boundary* when **both** ``Delta_A`` and ``Delta_B`` are at their bounds
  (the boundary of the product set only needs one; this is the stronger statement);
* ``D`` has *every row at the bound* when each row's absolute sum equals ``eps_inf`` (the
  inf-norm bound met by every row, not only the largest), and *both norms at the bound* when
  also ``||D||_2 = eps_2``.

Families of :func:`sample_errors` (a batch is at least half ``"rows"``):

``"rows"`` (:func:`rows_error`)
    ``D = c S o W``: a random sign matrix ``S``, a row-stochastic ``W >= 0`` and ``c > 0``, so
    every row's absolute sum is exactly ``c``. ``W`` is chosen on a path from a spread-out
    assignment (one entry per row, columns used in turn) through a random row-stochastic matrix
    towards a concentrated one (every row on one column), where ``||S o W||_2`` is convex along
    each segment: bisection stops where ``c ||S o W||_2 = eps_2`` with ``c = eps_inf``. Then
    every row is at ``eps_inf`` and the 2-norm at ``eps_2``: both norms at the bound, every row.
    When the structure does not allow it (the start already has ``eps_inf ||S o W||_2 > eps_2``,
    e.g. ``B`` of the double integrator, one column: every row at ``eps_inf`` would give
    ``||D||_2 = sqrt(2) eps_inf``), ``c = eps_2 / ||S o W||_2``: the 2-norm is at its bound and
    every row has the same absolute sum, the largest this ``W`` allows.
``"sampled"``
    :func:`cslqr_lib.sample_in_uncertainty`: uniform random entries scaled until one of the two
    norms reaches its bound.
``"vertex"``
    One entry ``+-min(eps_2, eps_inf)`` per matrix (:func:`cslqr_lib.analysis.model_errors.vertex_errors`):
    both norms at the bound when ``eps_2 = eps_inf``, one row only.
``"interior"``
    A ``"rows"`` or ``"sampled"`` error with each matrix scaled by its own uniform factor in
    ``[0, 1)``: inside the budget.
"""
import math

import numpy as np

from ..model.systems import LinearSystem, Uncertainty, sample_in_uncertainty
from ..validation import as_nonneg, as_positive_int, as_rng, check_type
from .model_errors import in_budget, vertex_errors

FAMILIES = ("rows", "sampled", "vertex", "interior")
MIX = {"rows": 0.5, "sampled": 0.25, "vertex": 0.125, "interior": 0.125}
RTOL = 1e-9            # relative tolerance of "equal to its bound" in classify()
BISECTIONS = 60


def _spectral(S, W):
    return float(np.linalg.norm(S * W, 2))


def _largest_within(S, W0, W1, target):
    """Largest ``t`` in [0, 1] with ``||S o (W0 + t (W1 - W0))||_2 <= target`` (convex in t),
    given that ``t = 0`` meets it; returns the matrix ``W`` there."""
    if _spectral(S, W1) <= target:
        return W1
    lo, hi = 0.0, 1.0
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        if _spectral(S, W0 + mid * (W1 - W0)) <= target:
            lo = mid
        else:
            hi = mid
    return W0 + lo * (W1 - W0)


def rows_error(shape, eps_2, eps_inf, rng):
    """A model error of the ``"rows"`` family (module docstring): every row's absolute sum
    equal, at ``eps_inf`` with ``||D||_2 = eps_2`` where the structure allows.

    Parameters
    ----------
    shape : tuple of 2 int
        ``(rows, columns)``: ``(n, n)`` for ``Delta_A``, ``(n, d)`` for ``Delta_B``.
    eps_2 : float
        Bound on the spectral norm.
    eps_inf : float
        Bound on every row's absolute sum (the inf-norm).
    rng : numpy.random.Generator
        Randomness.

    Returns
    -------
    numpy.ndarray, shape ``shape``
        With ``||D||_2 <= eps_2`` and every absolute row sum equal and ``<= eps_inf``.
    """
    r, c = (as_positive_int(int(s), "shape") for s in shape)
    eps_2, eps_inf = as_nonneg(eps_2, "eps_2"), as_nonneg(eps_inf, "eps_inf")
    if min(eps_2, eps_inf) == 0.0:
        return np.zeros((r, c))
    S = rng.choice([-1.0, 1.0], size=(r, c))
    cols = rng.permutation(c)
    P = np.zeros((r, c))
    P[np.arange(r), cols[np.arange(r) % c]] = 1.0                 # spread-out start
    U = np.full((r, c), 1.0 / c)                                   # uniform start
    if _spectral(S, U) < _spectral(S, P):
        P = U
    R = rng.dirichlet(np.ones(c), size=r)                          # random row-stochastic
    C = np.zeros((r, c))
    C[:, rng.integers(c)] = 1.0                                    # concentrated: norm sqrt(r)
    target = eps_2 / eps_inf
    M = P + rng.uniform() * (R - P)
    if _spectral(S, M) > target and _spectral(S, P) <= target:
        M = _largest_within(S, P, M, target)
    if _spectral(S, M) > target:                                   # rows cannot all reach eps_inf
        return (eps_2 / _spectral(S, M)) * S * M
    return eps_inf * S * _largest_within(S, M, C, target)


def _sampled(estimate, uncertainty, rng):
    true = sample_in_uncertainty(estimate, uncertainty, rng=rng)
    return true.A - estimate.A, true.B - estimate.B


def sample_errors(estimate, uncertainty, count, rng, mix=None):
    """A batch of model errors in the budget, by family (module docstring).

    Parameters
    ----------
    estimate : LinearSystem
        The centre of the uncertainty set (the design model).
    uncertainty : Uncertainty
        The budget.
    count : int
        How many errors.
    rng : numpy.random.Generator, int or None
        Randomness (the batch is a function of it).
    mix : dict or None
        Fraction per family (keys from ``FAMILIES``); default ``MIX``. The ``"rows"`` count is
        rounded up, the others down, any remainder going to ``"sampled"``.

    Returns
    -------
    list of (str, numpy.ndarray, numpy.ndarray)
        ``(family, Delta_A (n, n), Delta_B (n, d))``, families in the order of ``FAMILIES``.

    Raises
    ------
    TypeError
        When ``estimate`` or ``uncertainty`` has the wrong type.
    ValueError
        When ``count`` is not a positive int or ``mix`` names an unknown family or has negative
        fractions.
    """
    check_type(estimate, "estimate", LinearSystem)
    check_type(uncertainty, "uncertainty", Uncertainty)
    count = as_positive_int(count, "count")
    mix = dict(MIX if mix is None else mix)
    unknown = sorted(set(mix) - set(FAMILIES))
    if unknown or any(not (isinstance(v, (int, float)) and v >= 0) for v in mix.values()):
        raise ValueError(f"mix = {mix!r}: give fractions >= 0 for families among {FAMILIES}")
    total = sum(mix.values()) or 1.0
    counts = {f: math.floor(count * mix.get(f, 0.0) / total) for f in FAMILIES}
    counts["rows"] = min(count, math.ceil(count * mix.get("rows", 0.0) / total))
    counts["sampled"] += count - sum(counts.values())
    rng = as_rng(rng)
    n, d = estimate.n, estimate.d
    u = uncertainty
    vertices = vertex_errors(n, d, u)
    out = []
    for family in FAMILIES:
        for i in range(counts[family]):
            if family == "rows":
                dA, dB = rows_error((n, n), u.eps_A_2, u.eps_A_inf, rng), rows_error(
                    (n, d), u.eps_B_2, u.eps_B_inf, rng)
            elif family == "sampled":
                dA, dB = _sampled(estimate, u, rng)
            elif family == "vertex":
                dA, dB = vertices[rng.integers(len(vertices))]
            else:
                if i % 2 == 0:
                    dA = rows_error((n, n), u.eps_A_2, u.eps_A_inf, rng)
                    dB = rows_error((n, d), u.eps_B_2, u.eps_B_inf, rng)
                else:
                    dA, dB = _sampled(estimate, u, rng)
                dA, dB = rng.uniform() * dA, rng.uniform() * dB
            out.append((family, dA, dB))
    return out


def _at(value, bound, rtol):
    return abs(value - bound) <= rtol * max(bound, 1e-300)


def matrix_position(D, eps_2, eps_inf, rtol=RTOL):
    """Where one error matrix sits relative to its bounds (module docstring).

    Parameters
    ----------
    D : numpy.ndarray, shape (rows, columns)
        ``Delta_A`` or ``Delta_B``.
    eps_2 : float
        Its spectral-norm bound.
    eps_inf : float
        Its inf-norm (row-sum) bound.
    rtol : float
        Relative tolerance of "equal".

    Returns
    -------
    dict
        ``two_at`` (``||D||_2 = eps_2``), ``inf_at`` (``||D||_inf = eps_inf``), ``at_bound``
        (either), ``every_row`` (every absolute row sum ``= eps_inf``), ``both`` (``two_at``
        and ``inf_at``), all bool.
    """
    D = np.asarray(D, float)
    two = float(np.linalg.norm(D, 2))
    rows = np.abs(D).sum(axis=1)
    two_at, inf_at = _at(two, eps_2, rtol), _at(float(rows.max()), eps_inf, rtol)
    return dict(two_at=two_at, inf_at=inf_at, at_bound=two_at or inf_at,
                every_row=bool(all(_at(float(s), eps_inf, rtol) for s in rows)),
                both=two_at and inf_at)


def classify(Delta_A, Delta_B, uncertainty, rtol=RTOL):
    """In the budget, on its boundary, and how (module docstring).

    Parameters
    ----------
    Delta_A : numpy.ndarray, shape (n, n)
        Error of ``A``.
    Delta_B : numpy.ndarray, shape (n, d)
        Error of ``B``.
    uncertainty : Uncertainty
        The budget.
    rtol : float
        Relative tolerance of "equal to its bound" (and of :func:`in_budget`).

    Returns
    -------
    dict
        ``in_budget``, ``on_boundary`` (both matrices at their bounds) and, per matrix,
        ``A_every_row``, ``A_both``, ``B_every_row``, ``B_both`` (bool).
    """
    u = uncertainty
    a = matrix_position(Delta_A, u.eps_A_2, u.eps_A_inf, rtol)
    b = matrix_position(Delta_B, u.eps_B_2, u.eps_B_inf, rtol)
    return dict(in_budget=bool(in_budget(Delta_A, Delta_B, u, rtol=rtol)),
                on_boundary=a["at_bound"] and b["at_bound"],
                A_every_row=a["every_row"], A_both=a["both"],
                B_every_row=b["every_row"], B_both=b["both"])
