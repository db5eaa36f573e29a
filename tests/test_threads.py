"""Designs computed in several threads at once (a threaded Dask worker, a notebook sweeping in
threads) are the designs computed one after another: each thread compiles its own programs
(sls/compiled.py), so no thread loads its numbers into a program another thread is solving."""
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import cslqr_lib as cl
from cslqr_lib.model import section6
from cslqr_lib.sls import compiled

EPS = [0.002, 0.005, 0.01, 0.015]


def _design(eps):
    prob = section6.problem(section6.estimate(eps, 0))
    unc = cl.Uncertainty.uniform(eps)
    return cl.smallest_tau(prob, unc, 10), cl.synthesize(prob, 10, uncertainty=unc).bound


def test_threads_get_the_sequential_designs():
    alone = [_design(e) for e in EPS]
    with ThreadPoolExecutor(max_workers=4) as pool:
        together = list(pool.map(_design, EPS + EPS))
    for (t0, b0), (t1, b1) in zip(alone + alone, together):
        assert abs(t1 - t0) <= 1e-6 * t0 and abs(b1 - b0) <= 1e-5 * b0


def test_each_thread_has_its_own_programs():
    before = compiled.compiled_programs()
    with ThreadPoolExecutor(max_workers=1) as pool:
        in_thread = pool.submit(lambda: (_design(0.005), compiled.compiled_programs())[1]).result()
    assert in_thread >= 1 and compiled.compiled_programs() == before


def test_a_limited_kind_keeps_only_its_newest_programs():
    built = [compiled.cached(("test-limit", i), lambda i=i: object(), limit=2) for i in range(4)]
    assert compiled.cached(("test-limit", 3), lambda: None, limit=2) is built[3]
    assert compiled.cached(("test-limit", 2), lambda: None, limit=2) is built[2]
    assert compiled.cached(("test-limit", 0), lambda: "rebuilt", limit=2) == "rebuilt"
