"""The statistical check of a stated coverage: does a bound stated at ``confidence`` (the
bootstrap bound of :func:`cslqr_lib.learning.bootstrap.bootstrap_estimate`, the data-driven
stand-in for the ``epsilon`` of Theorem 5.1 and (5.2)) cover the true error often enough?

**The data.** ``trials`` independent trials (independent data sets, and independent bootstrap
randomness), each *covered* when the true error lies inside the bound. The number covered is
then ``Binomial(trials, p)`` with ``p`` the bound's true coverage.

**The decision** (a one-sided non-inferiority test). With the stated level ``c`` and a
``margin`` ``m``, the check *passes* only when an exact one-sided binomial test rejects
``p <= c - m`` at level ``alpha``, i.e. when

``P(Binomial(trials, c - m) >= covered) <= alpha``,

and *fails* otherwise. Its two error rates:

* a bound whose true coverage is ``c - m`` or lower passes with probability at most ``alpha``
  (the test is exact; for ``p < c - m`` the probability is smaller still): the check fails,
  with probability at least ``1 - alpha``, whenever the coverage falls short of the stated
  level by more than the margin;
* a bound at its stated level (``p = c``) passes with probability
  :func:`pass_probability` ``(trials, c, c, m, alpha)``, the check's *power*;
  :func:`trials_needed` gives the smallest number of trials for a requested power. A check
  with fewer trials is still valid (a pass still means ``p > c - m`` at level ``alpha``) but
  fails correct bounds more often. Between ``c - m`` and ``c`` the pass probability rises from
  at most ``alpha`` to the power.

Defaults: ``m = 0.05``, ``alpha = 1e-3``, power 0.99. For ``c = 0.9`` that needs 1287 trials (a
pass needs at least 1133 covered, 88.0 %); for ``c = 0.95``, 807 trials (at least 752, 93.2 %).
The check this replaces (pass unless a binomial test shows coverage ``< c`` at ``1e-3``) passed
an observed 0.895 at ``n = 200`` and 0.80 at ``n = 30`` for ``c = 0.95``, and for ``c = 0.9``
passed a true coverage of 0.85 with probability 0.81 at ``n = 200`` and 0.99 at ``n = 30``.
"""
import numbers
from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..validation import as_positive_int

#: Default margin: coverage more than this below the stated level must fail.
MARGIN = 0.05
#: Default level of the exact test (the largest probability of passing a coverage ``c - m``).
ALPHA = 1e-3
#: Default power: the smallest probability of passing a bound at its stated level.
POWER = 0.99


def _level(value, name, low=0.0, high=1.0):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number in ({low:g}, {high:g}), got {value!r}")
    value = float(value)
    if not low < value < high:
        raise ValueError(f"{name} must lie strictly between {low:g} and {high:g}, got {value!r}")
    return value


def _check_levels(confidence, margin, alpha):
    confidence = _level(confidence, "confidence")
    margin = _level(margin, "margin", 0.0, confidence)
    alpha = _level(alpha, "alpha", 0.0, 0.5)
    return confidence, margin, alpha


def critical_count(trials, level, alpha):
    """The smallest number covered that the exact test accepts: the smallest ``k`` with
    ``P(Binomial(trials, level) >= k) <= alpha`` (module docstring; ``level = c - m``).

    Parameters
    ----------
    trials : int or ndarray of int, shape (K,)
        Numbers of trials.
    level : float
        The coverage to reject, ``c - m``, in (0, 1).
    alpha : float
        Level of the test, in (0, 0.5).

    Returns
    -------
    int or ndarray of int, shape (K,)
        ``k``; ``trials + 1`` when even all trials covered would not pass.
    """
    n = np.asarray(trials, dtype=np.int64)
    k = np.asarray(stats.binom.isf(alpha, n, level), dtype=np.int64) + 1
    # isf works in floating point: move k to the exact boundary on the integer grid.
    k = np.where(stats.binom.sf(k - 1, n, level) > alpha, k + 1, k)
    k = np.where((k > 0) & (stats.binom.sf(k - 2, n, level) <= alpha), k - 1, k)
    k = np.minimum(k, n + 1)
    return int(k) if k.ndim == 0 else k


def pass_probability(trials, true_coverage, confidence, margin=MARGIN, alpha=ALPHA):
    """The probability that :func:`coverage_check` passes a bound of a given true coverage.

    Parameters
    ----------
    trials : int
        Number of independent trials.
    true_coverage : float
        The bound's true coverage ``p``, in (0, 1).
    confidence : float
        The stated level ``c``.
    margin : float
        The margin ``m``, in (0, c).
    alpha : float
        Level of the exact test.

    Returns
    -------
    float
        ``P(Binomial(trials, p) >= k)`` with ``k`` the :func:`critical_count` of
        ``c - m``: the power for ``p = c``, at most ``alpha`` for ``p <= c - m``.

    Raises
    ------
    TypeError, ValueError
        For arguments of the wrong type or out of range, naming the argument.
    """
    trials = as_positive_int(trials, "trials")
    p = _level(true_coverage, "true_coverage")
    c, m, alpha = _check_levels(confidence, margin, alpha)
    k = critical_count(trials, c - m, alpha)
    return float(stats.binom.sf(k - 1, trials, p))


def trials_needed(confidence, margin=MARGIN, alpha=ALPHA, power=POWER, max_trials=100_000):
    """The smallest number of trials for which :func:`coverage_check` passes a bound at its
    stated level with probability at least ``power`` (module docstring).

    Parameters
    ----------
    confidence : float
        The stated level ``c``, in (0, 1).
    margin : float
        The margin ``m``, in (0, c).
    alpha : float
        Level of the exact test, in (0, 0.5).
    power : float
        Requested pass probability at ``p = c``, in (0, 1).
    max_trials : int
        Largest number of trials searched.

    Returns
    -------
    int
        E.g. 1287 for ``c = 0.9`` and 807 for ``c = 0.95`` (defaults). The exact power is not
        monotone in the number of trials (the critical count is an integer), so a few more
        trials can have a slightly smaller power.

    Raises
    ------
    TypeError, ValueError
        Bad arguments, or no number up to ``max_trials`` reaches the power.
    """
    c, m, alpha = _check_levels(confidence, margin, alpha)
    power = _level(power, "power")
    max_trials = as_positive_int(max_trials, "max_trials")
    for start in range(1, max_trials + 1, 4096):
        n = np.arange(start, min(start + 4096, max_trials + 1))
        ok = stats.binom.sf(critical_count(n, c - m, alpha) - 1, n, c) >= power
        if ok.any():
            return int(n[np.argmax(ok)])
    raise ValueError(f"no number of trials up to max_trials = {max_trials} passes a coverage of "
                     f"{c:g} with probability {power:g} at margin {m:g}, alpha = {alpha:g}: "
                     "use a larger margin, alpha or max_trials")


@dataclass(frozen=True)
class CoverageCheck:
    """The outcome of :func:`coverage_check`.

    Attributes
    ----------
    covered : int
        Trials whose true error lay inside the bound.
    trials : int
        Independent trials.
    confidence : float
        The stated level ``c``.
    margin : float
        The margin ``m``.
    alpha : float
        Level of the exact test.
    critical : int
        The smallest ``covered`` that passes (:func:`critical_count` of ``c - m``).
    p_value : float
        ``P(Binomial(trials, c - m) >= covered)``: the exact one-sided p-value of
        "coverage ``<= c - m``".
    power : float
        The probability of passing a bound whose true coverage is ``c``.
    """

    covered: int
    trials: int
    confidence: float
    margin: float
    alpha: float
    critical: int
    p_value: float
    power: float

    @property
    def coverage(self):
        """The observed coverage ``covered / trials``."""
        return self.covered / self.trials

    @property
    def passed(self):
        """Whether the test rejects "coverage ``<= c - m``" at ``alpha``."""
        return self.p_value <= self.alpha

    def summary(self):
        """One line: the observed coverage, the decision and its operating characteristics.

        Returns
        -------
        str
        """
        verdict = "passed" if self.passed else "FAILED"
        return (f"coverage {self.coverage:.3f} ({self.covered}/{self.trials}) at stated "
                f"{self.confidence:g}: {verdict} (needs >= {self.critical} to show coverage > "
                f"{self.confidence - self.margin:g} at alpha = {self.alpha:g}, p = "
                f"{self.p_value:.3g}; power at the stated level {self.power:.3f})")


def coverage_check(covered, trials, confidence, margin=MARGIN, alpha=ALPHA):
    """Check that a bound stated at ``confidence`` covers in at least a fraction
    ``confidence - margin`` of independent trials: an exact one-sided binomial
    (non-inferiority) test (module docstring: the decision and its error rates).

    Parameters
    ----------
    covered : int or array_like of bool, shape (trials,)
        The number of trials covered, or one covered flag per trial.
    trials : int or None
        Number of trials; None when ``covered`` is the array of flags.
    confidence : float
        The stated level ``c``, in (0, 1).
    margin : float
        The margin ``m``, in (0, c).
    alpha : float
        Level of the test, in (0, 0.5): the largest probability that a bound of coverage
        ``c - m`` passes.

    Returns
    -------
    CoverageCheck
        ``passed`` says the decision; ``summary()`` a line for messages.

    Raises
    ------
    TypeError, ValueError
        For arguments of the wrong type or out of range (``covered > trials``, flags given
        with a different ``trials``), naming the argument.
    """
    if isinstance(covered, (np.ndarray, list, tuple)):
        flags = np.asarray(covered)
        if flags.dtype != bool or flags.ndim != 1 or flags.size == 0:
            raise TypeError(f"covered must be a count or a non-empty 1-D array of bool flags, "
                            f"got an array of dtype {flags.dtype} and shape {flags.shape}")
        if trials is not None and trials != flags.size:
            raise ValueError(f"trials = {trials!r} but covered has {flags.size} flags: pass "
                             "trials=None with an array of flags")
        covered, trials = int(flags.sum()), flags.size
    trials = as_positive_int(trials, "trials")
    if isinstance(covered, bool) or not isinstance(covered, numbers.Integral):
        raise TypeError(f"covered must be an int (or an array of bool flags), got {covered!r}")
    if not 0 <= covered <= trials:
        raise ValueError(f"covered must lie in [0, trials = {trials}], got {covered}")
    c, m, alpha = _check_levels(confidence, margin, alpha)
    k = critical_count(trials, c - m, alpha)
    p_value = float(stats.binom.sf(int(covered) - 1, trials, c - m))
    return CoverageCheck(covered=int(covered), trials=trials, confidence=c, margin=m,
                         alpha=alpha, critical=k, p_value=p_value,
                         power=float(stats.binom.sf(k - 1, trials, c)))
