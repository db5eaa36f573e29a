"""Where the certificate of Theorem 3.1 exists on the plant library (issue 17).

For every plant of :mod:`cslqr_lib.model.plants` (its own boxes, noise, weights and reference
``x0``): the largest uniform model error with a certified design of (3.6)
(:func:`cslqr_lib.largest_certifiable_eps`: the certified end, the proven-infeasible end, the
family that binds there), the smallest L1 term :func:`cslqr_lib.smallest_tau` at the reference
``eps = 0.01``, the time; the quadrotor at ``L = 20`` (the bracket's design, synthesised by
:func:`cslqr_lib.synthesize` at the certified eps, with that synthesis's time printed); a map of the largest certifiable eps of one plant
over ``L``, ``sigma_w`` and ``||x0||``; and how conservative the certificate is: the largest eps
at which the certified design (and the nominal one) stays safe on sampled boundary systems
(:mod:`cslqr_lib.analysis.conservatism`); and what scaling the coordinates to unit boxes does to
the certifiable eps (:class:`cslqr_lib.Scaling`).

    .venv/bin/python benchmarks/plants.py                      # table, quadrotor, map
    .venv/bin/python benchmarks/plants.py --part table --plants cart_pole,graph_laplacian
    .venv/bin/python benchmarks/plants.py --part map --plant double_integrator
    .venv/bin/python benchmarks/plants.py --part scaling --plants double_integrator,cart_pole
    .venv/bin/python benchmarks/plants.py --part done-when     # 0.95 eps certified, 1.05 eps not
    .venv/bin/python benchmarks/plants.py --part optimum       # J* under every design's cost
    .venv/bin/python benchmarks/plants.py --part probes --plants double_integrator,graph_laplacian
                                                    # feasibility probes against full syntheses

Prints markdown tables (copied by hand into benchmarks/README.md).
"""
import argparse
import time
import warnings

import cslqr_lib as cl
import cslqr_lib.sls.solver as sls_solver
from cslqr_lib.model import plants
from cslqr_lib.notebook import own_plant

L_TABLE = 15
L_QUAD = 20
TABLE_PLANTS = ("double_integrator", "graph_laplacian", "cart_pole", "thermal_network",
                "cessna_citation")
MAP_L = (5, 8, 10, 15, 20, 30)
MAP_SIGMA = (0.02, 0.05, 0.1, 0.2)
MAP_X0 = (0.0, 1.0, 2.0, 4.0)


def _progress(name):
    """A ``progress`` callback printing each probe as it ends, with the CPU seconds so far."""
    cpu = time.process_time()

    def show(entry):
        eps, outcome, seconds = entry
        print(f"  {name}: {outcome} at eps = {eps:.4g}, {seconds:.1f} s wall "
              f"(cpu so far {time.process_time() - cpu:.0f} s)", flush=True)
    return show


def _row(name, L, **kw):
    """One line of the table, printed with its CPU seconds, the probes and the final synthesis."""
    cpu = time.process_time()
    line = own_plant.row(name, L, progress=_progress(name), **kw)
    r = line.result
    print(line.markdown() + f" cpu {time.process_time() - cpu:.0f} s; final synthesize "
          f"{r.optimise_seconds:.0f} s", flush=True)
    return line


def table(names, L):
    print(own_plant.HEADER, flush=True)
    for name in names:
        _row(name, L)


def quadrotor():
    print(own_plant.HEADER, flush=True)
    r = _row("quadrotor", L_QUAD, rtol=0.1, max_probes=10).result
    print("probes: " + ", ".join(f"{e:.3g} {o} {s:.0f}s" for e, o, s in r.probes), flush=True)
    if r.design is not None:    # the bracket's own final synthesize at its certified eps
        res = r.design
        print(f"quadrotor synthesised at eps = {r.eps:.4g}, L = {L_QUAD} "
              f"({'optimised by synthesize' if r.optimised else 'the probe design: synthesize failed'}"
              f"): {r.optimise_seconds:.1f} s wall, tau = {res.tau:.4g}, gamma = {res.gamma:.4g}, "
              f"bound J/(1-gamma) = {res.bound:.5g}, {res.n_solves} solves", flush=True)


class SolveCounter:
    """Counts the conic solves (calls of :func:`cslqr_lib.sls.solver.solve`, every one the
    library makes: cut rounds, relaxations, near-infeasibility checks, the linear programs)
    while active."""

    def __init__(self):
        self.count = 0

    def __enter__(self):
        self.original = sls_solver.solve

        def counted(*args, **kwargs):
            self.count += 1
            return self.original(*args, **kwargs)
        sls_solver.solve = counted
        return self

    def __exit__(self, *exc):
        sls_solver.solve = self.original


def probes(names, L):
    """Per plant: largest_certifiable_eps with every probe a full synthesize (the earlier
    behaviour, ``optimise_probes=True``) against the feasibility probes and one optimising
    synthesis at the certified end: the bracket, probes, conic solves, wall and CPU seconds."""
    print("| plant | L | probes | certified eps | proven infeasible at | proven | probes | solves "
          "| wall s | cpu s | design bound |\n|---|---|---|---|---|---|---|---|---|---|---|",
          flush=True)
    for name in names:
        prob = plants.plant(name).problem()
        for label, full in (("full synthesize", True), ("feasibility + 1 synthesize", False)):
            wall, cpu = time.perf_counter(), time.process_time()
            with SolveCounter() as n:
                r = cl.largest_certifiable_eps(prob, L, optimise_probes=full)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            bound = f"{r.design.bound:.6g}" if r.design is not None else "-"
            print(f"| {name} | {L} | {label} | {r.eps:.5g} | {r.eps_infeasible:.5g} | "
                  f"{'yes' if r.proven else 'no'} | {len(r.probes)} | {n.count} | {wall:.1f} | "
                  f"{cpu:.1f} | {bound} |", flush=True)
            print("  probes: " + ", ".join(f"{e:.4g} {o} {s:.1f}s" for e, o, s in r.probes)
                  + (f"; final synthesize {r.optimise_seconds:.1f}s" if not full else ""),
                  flush=True)


def done_when(names, L):
    """Issue 17's done-when on each plant at paper scale: the bracket, then synthesize at 0.95
    and 1.05 times the returned eps (CPU seconds printed beside the wall time)."""
    print(own_plant.DONE_HEADER, flush=True)
    for name in names:
        cpu = time.process_time()
        line = own_plant.done_when(name, L)
        print(line.markdown() + f" cpu {time.process_time() - cpu:.0f} s", flush=True)
        print("  probes: " + ", ".join(f"{e:.3g} {o} {s:.0f}s" for e, o, s in line.result.probes),
              flush=True)


#: 0.95 times the certified eps of `--part done-when` at L = 15 (benchmarks/README.md): the
#: robust design of `--part optimum`; a plant without an entry certifies nowhere at L = 15 or
#: has not been measured.
EPS_DESIGN = {"double_integrator": 0.95 * 0.01416, "graph_laplacian": 0.95 * 0.1601}


def optimum(names, L):
    """Per plant: J* (constrained_optimum, L doubled from 30) against the true cost of (3.6) at
    EPS_DESIGN, at eps = 1e-9 and 0, the exact-FIR nominal design and the LQR where it is safe."""
    print(own_plant.OPTIMUM_HEADER, flush=True)
    for name in names:
        start, cpu = time.perf_counter(), time.process_time()
        line = own_plant.optimum_check(name, L, EPS_DESIGN.get(name))
        print(line.markdown() + f" {time.perf_counter() - start:.0f} s (cpu "
              f"{time.process_time() - cpu:.0f} s); bracket history {line.star.history}",
              flush=True)


def certmap(name):
    """The largest certifiable eps of plant ``name`` over L, sigma_w and ||x0||_inf (one factor
    at a time, the others at the plant's own values and L = 15)."""
    p = plants.plant(name)
    print(f"map of {name}: one factor at a time (others: L = {L_TABLE}, sigma_w = "
          f"{p.sigma_w:g}, x0 = {p.x0})\n\n| factor | value | largest certified eps | proven "
          "infeasible at | binding family |\n|---|---|---|---|---|", flush=True)
    for factor, values in (("L", MAP_L), ("sigma_w", MAP_SIGMA), ("x0", MAP_X0)):
        for value, r in own_plant.certmap(name, factor, values, L=L_TABLE):
            flag = "" if r.proven else " (not proven)"
            print(f"| {factor} | {value:g} | {r.eps:.3g}{flag} | {r.eps_infeasible:.3g} | "
                  f"{r.family} |", flush=True)


def conservatism(names, L, count=20):
    """Per plant: the certified eps against the largest eps at which the certified design and
    the nominal one stay safe on ``count`` sampled boundary systems (exact worst cases), and
    against the largest eps of the additive reduction (B.1) of Appendix B."""
    print(own_plant.CONSERVATISM_HEADER, flush=True)
    for name in names:
        start = time.perf_counter()
        line = own_plant.conservatism(name, L, count=count)
        print(line.markdown() + f" {time.perf_counter() - start:.0f} s", flush=True)


def scaling(names, L):
    """Per plant: the largest certifiable eps in the user's units, in scaled coordinates for
    the user's budget (sound: the same true systems), and for a budget stated in scaled units
    (other true systems); the cart-pole from x0 = 0 (from its reference x0 nothing certifies)."""
    print("| plant | x0 | s (state scales) | t (input scales) | kappa(S) | user's units | scaled, "
          "user's budget | scaled, budget in scaled units |\n|---|---|---|---|---|---|---|---|",
          flush=True)
    for name in names:
        p = plants.plant(name)
        x0 = [0.0] * p.n if name == "cart_pole" else None
        out = own_plant.scaled(name, L, x0=x0)
        sc = out["scaling"]
        cells = [f"{r.eps:.3g} (infeasible {r.eps_infeasible:.3g})" for r in
                 (out["user"], out["scaled, user's budget"], out["scaled, scaled budget"])]
        print(f"| {name} | {'0' if x0 else 'reference'} | {sc.s.round(3).tolist()} | "
              f"{sc.t.round(3).tolist()} | {sc.kappa:.3g} | " + " | ".join(cells) + " |",
              flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("all", "table", "quadrotor", "map", "conservatism",
                                           "scaling", "done-when", "optimum", "probes"),
                    default="all")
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
    if args.part in ("all", "conservatism"):
        conservatism(args.plants.split(","), args.L)
    if args.part in ("all", "scaling"):
        scaling(args.plants.split(","), args.L)
    if args.part in ("all", "done-when"):
        done_when(args.plants.split(","), args.L)
    if args.part in ("all", "optimum"):
        optimum(args.plants.split(","), args.L)
    if args.part == "probes":
        probes(args.plants.split(","), args.L)


if __name__ == "__main__":
    main()
