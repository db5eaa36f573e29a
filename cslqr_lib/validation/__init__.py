"""Input checks shared by the public functions (in the style of scikit-learn's ``check_*``
helpers): every public entry point runs its arguments through these before any work, so that the
same kind of bad value fails the same way everywhere.

A failure is a ``TypeError`` when the value is of the wrong kind (a string for a number, a
complex array, ``"no"`` for a flag) and a ``ValueError`` when it is of the right kind but unusable
(NaN, out of range, wrong shape); either way the message names the argument, the value it got and
what to pass instead. Each helper returns the value converted (a float copy of an array, a
Python ``float``/``int``/``bool``, a ``numpy.random.Generator``, an upper-case solver name).

The helpers live in three modules: :mod:`~cslqr_lib.validation.arrays` (matrices, vectors, FIR
taps), :mod:`~cslqr_lib.validation.scalars` (numbers, integers, flags, choices) and
:mod:`~cslqr_lib.validation.objects` (classes, ``rng``, solver names); all are importable from
here.
"""
from .arrays import as_matrix, as_real_array, as_taps, as_vector, check_finite
from .objects import as_rng, as_solver, check_type
from .scalars import (MAX_DIM, MAX_EPISODES, MAX_FIR_LENGTH, MAX_REPLICATES, MAX_STEPS, as_bool,
                      as_choice, as_int, as_nonneg, as_positive, as_positive_int, as_real,
                      as_unit_interval, describe)

__all__ = ["MAX_DIM", "MAX_EPISODES", "MAX_FIR_LENGTH", "MAX_REPLICATES", "MAX_STEPS", "as_bool", "as_choice", "as_int", "as_matrix",
           "as_nonneg", "as_positive", "as_positive_int", "as_real", "as_real_array", "as_rng",
           "as_solver", "as_taps", "as_unit_interval", "as_vector", "check_finite", "check_type",
           "describe"]
