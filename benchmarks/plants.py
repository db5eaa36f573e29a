"""Where the certificate of Theorem 3.1 exists on the plant library (issue 17).

For every plant of :mod:`cslqr_lib.model.plants` (its own boxes, noise, weights and reference
``x0``): the largest uniform model error with a certified design of (3.6)
(:func:`cslqr_lib.largest_certifiable_eps`: the certified end, the proven-infeasible end, the
family that binds there), the smallest L1 term :func:`cslqr_lib.smallest_tau` at the reference
``eps = 0.01``, the time; the quadrotor at ``L = 20`` (its design synthesised again at the
certified eps, with the time printed); and a map of the largest certifiable eps of one plant
over ``L``, ``sigma_w`` and ``||x0||``.

    .venv/bin/python benchmarks/plants.py                      # table, quadrotor, map
    .venv/bin/python benchmarks/plants.py --part table --plants cart_pole,graph_laplacian
    .venv/bin/python benchmarks/plants.py --part map --plant double_integrator

Prints markdown tables (copied by hand into benchmarks/README.md).
"""
import argparse
import time
import warnings

import numpy as np

import cslqr_lib as cl
from cslqr_lib.model import plants

EPS_REF = 0.01
L_TABLE = 15
L_QUAD = 20
TABLE_PLANTS = ("double_integrator", "graph_laplacian", "cart_pole", "cessna_citation",
                "thermal_network")
MAP_L = (5, 8, 10, 15, 20, 30)
MAP_SIGMA = (0.02, 0.05, 0.1, 0.2)
MAP_X0 = (0.0, 1.0, 2.0, 4.0)


def row(name, L, rtol=0.04, max_probes=16):
    """One line of the table: plant ``name`` at FIR length ``L``.

    Returns
    -------
    (str, CertifiableEps)
    """
    p = plants.plant(name)
    prob = p.problem()
    tau_ref = cl.smallest_tau(prob, cl.Uncertainty.uniform(EPS_REF), L)
    start = time.perf_counter()
    r = cl.largest_certifiable_eps(prob, L, rtol=rtol, max_probes=max_probes)
    seconds = time.perf_counter() - start
    status = "yes" if r.proven else ("unsettled " + ", ".join(f"{u:.3g}" for u in r.unsettled)
                                     if r.unsettled else "bracket wider")
    line = (f"| {name} | {p.n} | {p.d} | {L} | {r.eps:.3g} | {r.eps_infeasible:.3g} | {status} | "
            f"{r.family} | {r.eps_l1:.3g} | {tau_ref:.3g} | {len(r.probes)} | {seconds:.0f} |")
    return line, r


HEADER = ("| plant | n | d | L | largest certified eps | proven infeasible at | proven | binding "
          "family there | L1 edge (smallest_tau = 1) | smallest_tau at eps = 0.01 | syntheses "
          "| seconds |\n|---|---|---|---|---|---|---|---|---|---|---|---|")


def table(names, L):
    print(HEADER, flush=True)
    for name in names:
        print(row(name, L)[0], flush=True)


def quadrotor():
    print(HEADER, flush=True)
    line, r = row("quadrotor", L_QUAD, rtol=0.1, max_probes=10)
    print(line, flush=True)
    print("probes: " + ", ".join(f"{e:.3g} {o} {s:.0f}s" for e, o, s in r.probes), flush=True)
    if r.design is not None:
        prob = plants.quadrotor().problem()
        start = time.perf_counter()
        res = cl.synthesize(prob, L_QUAD, uncertainty=cl.Uncertainty.uniform(r.eps))
        print(f"quadrotor synthesised at eps = {r.eps:.4g}, L = {L_QUAD}: "
              f"{time.perf_counter() - start:.1f} s, tau = {res.tau:.4g}, gamma = "
              f"{res.gamma:.4g}, bound J/(1-gamma) = {res.bound:.5g}, {res.n_solves} solves",
              flush=True)


def certmap(name):
    """The largest certifiable eps of plant ``name`` over L, sigma_w and ||x0|| (one factor at
    a time, the others at the plant's own values and L = 15)."""
    p = plants.plant(name)
    direction = p.x0 / max(np.max(np.abs(p.x0)), 1e-300) if np.any(p.x0) else np.eye(p.n)[0]
    print(f"map of {name}: one factor at a time (others: L = {L_TABLE}, sigma_w = "
          f"{p.sigma_w:g}, x0 = {p.x0})\n\n| factor | value | largest certified eps | proven "
          "infeasible at | binding family | seconds |\n|---|---|---|---|---|---|", flush=True)
    cases = ([("L", L, p.problem(), L) for L in MAP_L]
             + [("sigma_w", s, p.problem(sigma_w=s), L_TABLE) for s in MAP_SIGMA]
             + [("x0_inf", a, p.problem(x0=a * direction), L_TABLE) for a in MAP_X0])
    for factor, value, prob, L in cases:
        start = time.perf_counter()
        r = cl.largest_certifiable_eps(prob, L)
        flag = "" if r.proven else " (not proven)"
        print(f"| {factor} | {value:g} | {r.eps:.3g}{flag} | {r.eps_infeasible:.3g} | "
              f"{r.family} | {time.perf_counter() - start:.0f} |", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("all", "table", "quadrotor", "map"), default="all")
    ap.add_argument("--plants", default=",".join(TABLE_PLANTS))
    ap.add_argument("--plant", default="double_integrator", help="the plant of the map")
    ap.add_argument("--L", type=int, default=L_TABLE)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", RuntimeWarning)
    if args.part in ("all", "table"):
        table(args.plants.split(","), args.L)
    if args.part in ("all", "quadrotor"):
        quadrotor()
    if args.part in ("all", "map"):
        certmap(args.plant)


if __name__ == "__main__":
    main()
