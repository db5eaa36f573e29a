"""Build the companion book: ``python docs/build_book.py [--out DIR]`` (``make book`` runs it).

Stages the sources in ``<out>_src/`` (copies keeping the repository's layout: ``index.md`` is
docs/index.md, the reader's landing page; README.md (the developer's page), ``REPRODUCTION.md``,
``docs/``, ``notebooks/``, ``figures/`` keep their paths), then runs Sphinx with
``-W --keep-going`` (any warning fails the build, after all of them are reported) into ``DIR``
(default ``_build/book``). The notebooks are executed at paper scale, or in fast mode under
``CSLQR_FAST=1``; each scale has its own doctrees (``<out>.doctrees-<scale>/``) and its own
jupyter-cache (``_build/.jupyter_cache-<scale>-<key>/``, keyed by the library's sources and the
pins), so a rebuild with nothing changed executes nothing, and a change of library re-executes.
``--executed DIR`` renders notebooks executed elsewhere (nbmake under ``make test``, or a
paper-scale run) without running anything: their outputs, grafted onto the current prose,
captions and alt texts of ``notebooks/`` (the code cells must be the same).

Exit status: Sphinx's (0 when the build is warning-free). Prints the elapsed time and the page
to open.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))

from cslqr_book.keys import book_key, scale  # noqa: E402

# What the book is made of: staged path -> repository path (a file, or a folder copied whole).
SOURCES = {"index.md": "docs/index.md", "README.md": "README.md",
           "REPRODUCTION.md": "REPRODUCTION.md", "docs": "docs",
           "notebooks": "notebooks", "figures": "figures",
           "benchmarks/README.md": "benchmarks/README.md",
           "benchmarks/scaling.png": "benchmarks/scaling.png",
           "benchmarks/sls_mpc.png": "benchmarks/sls_mpc.png"}   # images of benchmarks/README.md
OPTIONAL = {"benchmarks/README.md", "benchmarks/scaling.png", "benchmarks/sls_mpc.png"}  # staged when they exist
MANAGED = {"api", "_static_book"}  # written by the cslqr_book extension itself
SKIP = {"_ext", "__pycache__", ".ipynb_checkpoints"}
STAGED_ELSEWHERE = {Path("docs/index.md")}  # the landing page: staged as index.md only


def _wanted(executed=None):
    """{staged relative path: repository file} for every file the book is made of (the notebooks
    from ``executed`` instead of ``notebooks/`` when given)."""
    files = {}
    for name, target in SOURCES.items():
        real = executed if (name == "notebooks" and executed) else REPO / target
        if real.is_file():
            files[Path(name)] = real
        elif real.is_dir():
            for path in real.rglob("*"):
                rel = path.relative_to(real)
                hidden = any(part.startswith(".") for part in rel.parts)  # .pytest_cache/ ...
                if (path.is_file() and not hidden and not SKIP & set(rel.parts)
                        and path.suffix != ".py" and Path(name) / rel not in STAGED_ELSEWHERE):
                    files[Path(name) / rel] = path
        elif target not in OPTIONAL:
            raise SystemExit(f"build_book: {real} is missing; the book needs it")
    return files


def graft(ours, theirs):
    """The text of the repository's notebook ``ours`` (its Markdown, captions, alt texts, tags)
    with the outputs of its executed copy ``theirs`` (the same code cells, ``check_executed``):
    each code cell's outputs and execution count, and the notebook's widget state (the stills).
    So an execution made before a change of prose (a paper-scale run takes an hour) is rendered
    with the current prose.

    Parameters
    ----------
    ours, theirs : pathlib.Path
        The notebook in ``notebooks/`` and its executed copy.

    Returns
    -------
    str
        The grafted notebook (nbformat JSON, as the repository writes it).
    """
    mine, run = (json.loads(p.read_text(encoding="utf-8")) for p in (ours, theirs))
    executed = [c for c in run["cells"] if c["cell_type"] == "code"]
    for cell, done in zip((c for c in mine["cells"] if c["cell_type"] == "code"), executed):
        cell["outputs"], cell["execution_count"] = done.get("outputs", []), done.get("execution_count")
    if "widgets" in run.get("metadata", {}):
        mine["metadata"]["widgets"] = run["metadata"]["widgets"]
    return json.dumps(mine, indent=1, ensure_ascii=False) + "\n"


def stage(src, executed=None):
    """Copy the book's sources into ``src`` (copies, not links: MyST resolves links on real
    paths). Only files whose size or time changed are copied, with their times, so Sphinx
    re-reads only what changed; staged files whose source is gone are removed. With
    ``executed``, a notebook is staged as :func:`graft` of ``notebooks/`` and its executed copy
    (written only when its text changed)."""
    wanted = _wanted(executed)
    for rel, real in wanted.items():
        dst = src / rel
        if executed and rel.parts[0] == "notebooks" and rel.suffix == ".ipynb" \
                and (REPO / rel).is_file():
            text = graft(REPO / rel, real)
            if not (dst.is_file() and dst.read_text(encoding="utf-8") == text):
                dst.parent.mkdir(parents=True, exist_ok=True)
                dst.write_text(text, encoding="utf-8")
            continue
        st = real.stat()
        if dst.is_file() and (dst.stat().st_size, dst.stat().st_mtime_ns) == (st.st_size,
                                                                             st.st_mtime_ns):
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(real, dst)
    for path in sorted(src.rglob("*"), reverse=True):
        rel = path.relative_to(src)
        if rel.parts[0] in MANAGED:
            continue
        if path.is_file() and rel not in wanted:
            path.unlink()
        elif path.is_dir() and not any(path.iterdir()):
            path.rmdir()


def prune_caches(keep):
    """Remove this scale's jupyter-caches of other library versions (they can never match)."""
    for old in (REPO / "_build").glob(f".jupyter_cache-{scale()}-*"):
        if old.name != keep and old.is_dir():
            shutil.rmtree(old)


def check_executed(folder):
    """``folder`` if it holds every notebook of ``notebooks/``, executed, with the same code cells
    (so a stale or partial copy cannot stand in for the notebooks); otherwise exit with why."""
    for nb in sorted((REPO / "notebooks").glob("*.ipynb")):
        copy = folder / nb.name
        if not copy.is_file():
            raise SystemExit(f"build_book: --executed {folder} has no {nb.name}")
        ours, theirs = (json.loads(p.read_text(encoding="utf-8")) for p in (nb, copy))

        def code(book):
            return ["".join(c["source"]) for c in book["cells"] if c["cell_type"] == "code"]
        if code(ours) != code(theirs):
            raise SystemExit(f"build_book: {copy} is not an executed copy of {nb} (its code "
                             "differs); execute the current notebooks again")
        if not any(c.get("outputs") for c in theirs["cells"] if c["cell_type"] == "code"):
            raise SystemExit(f"build_book: {copy} has no outputs; execute it first")
    return folder


# Every kernel ipykernel 7 starts over TCP prints this once; it says nothing about the book.
KERNEL_NOISE = "Kernel is running over TCP without encryption"


def run_filtered(cmd):
    """Run ``cmd`` (kernels inherit its stderr), copying its stderr without KERNEL_NOISE."""
    proc = subprocess.Popen(cmd, cwd=REPO, stderr=subprocess.PIPE, text=True, bufsize=1)
    for line in proc.stderr:
        if KERNEL_NOISE not in line:
            sys.stderr.write(line)
    return proc.wait()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "_build" / "book",
                        help="output folder (default: _build/book)")
    parser.add_argument("-j", "--jobs", default="1",
                        help="Sphinx parallel jobs (notebooks execute in parallel; default 1)")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="only warnings and the result (Sphinx -q)")
    parser.add_argument("--executed", type=Path, default=None,
                        help="a folder of the notebooks already executed (e.g. by nbmake "
                             "--overwrite, as make test does): their outputs are rendered with "
                             "the prose of notebooks/, nothing is run again")
    args = parser.parse_args(argv)
    out = args.out.resolve()
    src = out.parent / f"{out.name}_src"
    doctrees = out.parent / f".{out.name}.doctrees-{scale()}"
    executed = None if args.executed is None else check_executed(args.executed.resolve())
    stage(src, executed)
    if executed is None:
        prune_caches(f".jupyter_cache-{scale()}-{book_key()}")
    os.environ["CSLQR_BOOK_EXECUTED"] = "1" if executed else ""   # read by conf.py
    cmd = [sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going",
           "-j", str(args.jobs), "-c", str(DOCS), "-d", str(doctrees), str(src), str(out)]
    if args.quiet:
        cmd.append("-q")
    start = time.perf_counter()
    status = run_filtered(cmd)
    elapsed = time.perf_counter() - start
    if status == 0:
        print(f"book ({scale()} scale) built in {elapsed:.0f} s: open {out / 'index.html'}")
    else:
        print(f"book ({scale()} scale) FAILED after {elapsed:.0f} s (Sphinx exit {status}); "
              f"notebook tracebacks, if any, are in {out / 'reports'}", file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
