"""Every public function documents each of its parameters and says what it implements."""
import inspect

import pytest

import cslqr_lib as cl

PUBLIC = [getattr(cl, name) for name in cl.__all__ if callable(getattr(cl, name))]


@pytest.mark.parametrize("obj", PUBLIC, ids=lambda o: o.__name__)
def test_parameters_documented(obj):
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{obj.__name__} has no docstring"
    target = obj.__init__ if inspect.isclass(obj) and "__init__" in vars(obj) else obj
    try:
        params = inspect.signature(target).parameters
    except (TypeError, ValueError):
        return
    undocumented = [p for p in params if p not in ("self", "cls") and not p.startswith("_")
                    and p not in doc + (inspect.getdoc(target) or "")]
    assert not undocumented, f"{obj.__name__}: parameters not documented: {undocumented}"
