"""Theorem 3.1 at scale: robust and learning controllers synthesised on estimates, each checked
on true systems of its uncertainty set with the exact infinite-horizon worst case over every
admissible disturbance (and excitation), and a simulation under the disturbance that attains it.

The settings are ``safety_grid.py``'s (beside this script): five plants (the double integrator of
Section 6, the tests' 3-state plant, random 3x1, 4x2 and 4x4 plants), eps in 0.002, 0.005, 0.01,
five constraint cases (wide boxes from rest and from two displaced ``x0``, a tight state box from
rest and displaced), robust (3.6) and learning (``sigma_eta = 0.1``) controllers: 150 settings,
each one synthesis and 100 true systems (25 in ``--fast``, on 12 settings). Half or more of the
true systems have every row of ``Delta_A`` and ``Delta_B`` at a common absolute row sum with a
norm at its bound (both norms, every row at ``eps_inf``, where the shape allows):
:mod:`cslqr_lib.analysis.boundary` says exactly what "boundary" means. Checks and definitions
(normalised margin ``1 - max worst F_j x_k / b_j`` over state and input rows; unsafe = unstable
or margin < 0) are in :mod:`cslqr_lib.analysis.safety`.

Runs through the project's sweep: local processes (``--jobs``), or a Dask cluster
(``--dask ADDRESS``, ``--dask local``); every finished setting is checkpointed under
``.cache/cslqr/sweeps/`` so a killed run resumes (``--refresh`` recomputes).
Exit status 1 when a true system is unsafe, a simulation refutes a certificate, an error falls
outside its budget, or the paper-scale run checks fewer than 10,000 systems.

    .venv/bin/python benchmarks/safety.py                  # paper scale, 10,800 true systems
    .venv/bin/python benchmarks/safety.py --fast           # 225 true systems
    .venv/bin/python benchmarks/safety.py --dask tcp://scheduler:8786
"""
import argparse
import contextlib
import datetime
import subprocess
import sys
import time
from pathlib import Path

from cslqr_lib.__main__ import UsageError, dask_backend
from cslqr_lib.analysis import safety

import safety_grid                      # benchmarks/: this script's grid and report
from safety_report import summarise
from cslqr_lib.runtime.sweep import ignore_checkpoints, shutdown_workers

PAPER_MINIMUM = 10000


def _commit():
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, cwd=Path(__file__).resolve().parent, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _positive(text):
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive integer")
    return value


def _jobs(text):
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value == 0 or value < -1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of workers; give N >= 1 or -1")
    return value


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", action="store_true", help="12 settings x 25 systems")
    ap.add_argument("--systems", type=_positive, metavar="N",
                    help="true systems per setting (default 100, or 25 with --fast)")
    ap.add_argument("--jobs", type=_jobs, metavar="N", help="workers (default: every core)")
    ap.add_argument("--dask", metavar="ADDRESS", help="a scheduler address, or 'local'")
    ap.add_argument("--dask-timeout", type=float, default=10.0, metavar="SECONDS")
    ap.add_argument("--refresh", action="store_true", help="ignore (and overwrite) checkpoints")
    ap.add_argument("--no-checkpoint", action="store_true", help="keep no checkpoints")
    ap.add_argument("--markdown", action="store_true", help="also print the README table")
    args = ap.parse_args(argv)
    if args.fast:
        n = args.systems or safety_grid.FAST_SYSTEMS
        settings, name = safety_grid.fast_settings(n), f"safety-fast-{n}"
    else:
        n = args.systems or safety_grid.PAPER_SYSTEMS
        settings, name = safety_grid.paper_settings(n), f"safety-paper-{n}"
    started = datetime.datetime.now().astimezone()
    print(f"{len(settings)} settings x {n} true systems, commit {_commit()}, "
          f"{started:%Y-%m-%d %H:%M %Z}", flush=True)
    t0 = time.perf_counter()
    try:
        with contextlib.ExitStack() as stack:
            if args.dask:
                stack.enter_context(dask_backend(args.dask, args.dask_timeout, args.jobs))
            if args.refresh:
                stack.enter_context(ignore_checkpoints())
            results = safety.run(settings, n_jobs=None if args.dask else args.jobs,
                                 checkpoint=None if args.no_checkpoint else name)
    except UsageError as exc:
        print(f"safety.py: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("safety.py: interrupted; finished settings are checkpointed, run the same command "
              "again to resume", file=sys.stderr)
        return 130
    finally:
        shutdown_workers()
    wall = time.perf_counter() - t0
    summary = summarise(results)
    print(summary.table(wall))
    if summary.skipped:
        print(f"\nskipped settings ({len(summary.skipped)}):")
        for line in summary.skipped:
            print(f"  {line[:150]}")
    if args.markdown:
        print("\n" + summary.markdown())
    t = summary.total
    problems = []
    if t.unsafe or t.refuted or t.systems != t.in_budget:
        problems.append(f"{t.unsafe} unsafe, {t.refuted} refuted, "
                        f"{t.systems - t.in_budget} outside the budget")
    if not args.fast and args.systems is None and t.systems < PAPER_MINIMUM:
        problems.append(f"only {t.systems} true systems checked (at least {PAPER_MINIMUM})")
    if 2 * t.on_boundary < t.systems:
        problems.append(f"only {t.on_boundary} of {t.systems} on the boundary")
    for p in problems:
        print(f"FAIL: {p}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
