"""Math in the API reference: the summaries the API index shows for the public names
(``cslqr_lib.__all__``, docs/_ext/cslqr_book/api.py) write formulas with the ``:math:`` role,
which the book typesets, not as ASCII (``||G||_H2``, ``sqrt(2)``, ``<=``). Checked on the
docstrings, without building anything; tests/browser/test_book.py checks that every formula of
every page, the API pages included, is typeset."""
import inspect
import re
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "docs" / "_ext"))
from cslqr_book.api import public_api  # noqa: E402

# ASCII math a reader would have to decode: a norm's bars, sqrt(...), a comparison, a
# subscript spelled _inf / _H2 / _L1, inside a literal or not.
ASCII_MATH = re.compile(r"\|\||\bsqrt\(|\s<=\s|\s>=\s|_(?:inf|H2|Hinf|L1)\b|\bargmin\b")


def _summary(obj):
    doc = inspect.getdoc(obj) or ""
    return " ".join(doc.split("\n\n")[0].split())


def _public():
    import cslqr_lib
    return [(name, getattr(cslqr_lib, name)) for name, _ in public_api()]


@pytest.mark.parametrize("name,obj", _public(), ids=lambda v: v if isinstance(v, str) else "")
def test_summary_math_is_typeset(name, obj):
    summary = _summary(obj)
    outside = re.sub(r":math:`[^`]*`", "", summary)
    assert not ASCII_MATH.search(outside), f"{name}: ASCII math in the API summary {summary!r}"
    for formula in re.findall(r":math:`([^`]*)`", summary):
        assert formula.count("{") == formula.count("}"), f"{name}: unbalanced braces in {formula!r}"


def test_the_norms_and_programs_summaries_use_math():
    """The formulas of the top-level functions are typeset in their summaries."""
    import cslqr_lib as cl
    for obj in (cl.h2_norm, cl.l1_norm, cl.hinf_norm, cl.least_squares, cl.Uncertainty,
                cl.ConstrainedLQR, cl.LinearSystem, cl.worst_case_values, cl.ConstrainedOptimum,
                cl.constrained_optimum):
        assert ":math:`" in _summary(obj), obj.__name__
