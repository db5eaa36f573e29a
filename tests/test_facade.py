"""The public facade ``import cslqr_lib as cl``: every public name resolves (imported on first
use from ``cslqr_lib._EXPORTS``), importing the package loads neither cvxpy nor the engine, and
the cache keys still see every module the facade re-exports."""
import subprocess
import sys

import pytest

import cslqr_lib as cl
from cslqr_lib.runtime import codedeps


def test_every_public_name_resolves_to_its_module():
    for name in cl.__all__:
        obj = getattr(cl, name)
        assert obj.__module__ == "cslqr_lib" + cl._EXPORTS[name], name
    assert set(cl.__all__) <= set(dir(cl))


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'synthesise'"):
        cl.synthesise


def test_import_is_light():
    code = "import sys, cslqr_lib; print(sorted(m for m in ('cvxpy', 'scipy', 'control') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "[]", out


def test_cache_keys_cover_the_reexported_modules():
    deps = set(codedeps.dependencies(["cslqr_lib"]))
    assert {"cslqr_lib" + m for m in cl._EXPORTS.values()} <= deps
    assert "cslqr_lib.sls.program" in deps            # ... and what those modules import
