"""Infeasibility is proven or not claimed: every ``InfeasibleError`` the library constructs
states its proof (a solver's certificate, a linear program's bound, a cover of the tau window by
proven-empty relaxations, or arithmetic). ``tests/conftest.py`` checks the same at run time for
every error the tests provoke."""
import ast
from pathlib import Path

import pytest

import cslqr_lib as cl

PACKAGE = Path(cl.__file__).resolve().parent


def _constructions():
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
                if name == "InfeasibleError":
                    yield f"{path.relative_to(PACKAGE)}:{node.lineno}", node


SITES = dict(_constructions())


def test_there_are_sites_to_check():
    assert len(SITES) >= 10


@pytest.mark.parametrize("site", sorted(SITES))
def test_every_infeasible_error_states_its_proof(site):
    node = SITES[site]
    assert any(k.arg == "proof" for k in node.keywords) or len(node.args) >= 3, \
        f"{site}: InfeasibleError(...) without proof="


def test_the_solver_certificate_is_a_proof():
    from cslqr_lib.sls.solver import ProvenInfeasible
    exc = ProvenInfeasible("CLARABEL: infeasible")
    assert isinstance(exc, cl.InfeasibleError) and "certificate" in exc.proof
