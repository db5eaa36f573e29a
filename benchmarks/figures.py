"""Wall time of ``python -m cslqr_lib figures``: paper scale and fast mode from a cold
cache, then each again from the warm cache (a benchmark, not a test).

    .venv/bin/python benchmarks/figures.py            # all four runs (a few minutes)
    .venv/bin/python benchmarks/figures.py --fast-only

Each run is a fresh process with its own temporary cache directory (``CSLQR_CACHE``),
so worker start-up, imports and compilation are included. Targets (issue 4): paper
scale <= 10 min on 2 cores, fast < 90 s, cached a few seconds.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def run(fast, cache, out):
    env = dict(os.environ, CSLQR_CACHE=str(cache), MPLBACKEND="Agg")
    env.pop("CSLQR_FAST", None)
    cmd = [sys.executable, "-m", "cslqr_lib", "figures", "--out", str(out)] + (["--fast"] if fast else [])
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if proc.returncode:
        sys.exit(proc.stderr)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("fig")]
    return seconds, lines


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--fast-only", action="store_true")
    args = p.parse_args()
    modes = [True] if args.fast_only else [False, True]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for fast in modes:
            cache, out = Path(tmp) / f"cache-{fast}", Path(tmp) / f"out-{fast}"
            for state in ("cold", "warm"):
                seconds, lines = run(fast, cache, out)
                label = f"{'fast' if fast else 'paper'} scale, {state} cache"
                rows.append((label, seconds))
                print(f"{label}: {seconds:.1f} s")
                for ln in lines:
                    print("   ", ln.split(" -> ")[0])
    print("\nsummary (wall time of the whole command, including start-up):")
    for label, seconds in rows:
        print(f"  {label:28s} {seconds:7.1f} s")


if __name__ == "__main__":
    main()
