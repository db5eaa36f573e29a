"""analysis/conservatism.py: the largest eps at which a controller stays safe on sampled
boundary true systems (exact worst cases), the other side of how conservative Theorem 3.1 is."""
import pytest

import cslqr_lib as cl
from cslqr_lib.analysis import conservatism
from cslqr_lib.model import plants


@pytest.fixture(scope="module")
def nominal():
    prob = plants.double_integrator_plant().problem()
    return prob, cl.synthesize(prob, 6)


def test_search_brackets_a_sign_change_of_the_margin(nominal):
    prob, res = nominal
    tol = conservatism.largest_sampled_safe_eps(res, prob, 0.02, count=3, rng=0, grow=4.0,
                                                steps=1, max_eps=0.5)
    assert 0.02 <= tol.eps_safe < tol.eps_unsafe <= 0.5
    margins = dict(tol.margins)
    assert margins[tol.eps_safe] >= 0 > margins[tol.eps_unsafe]
    assert "boundary samples" in repr(tol)


def test_bad_grow_is_named(nominal):
    prob, res = nominal
    with pytest.raises(ValueError, match="grow"):
        conservatism.largest_sampled_safe_eps(res, prob, 0.01, grow=1.0)
