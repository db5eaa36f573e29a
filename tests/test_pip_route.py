"""The README's route without make, run as written in a copy of the repository: a fresh venv,
``pip install -e ".[lab,test]"`` (pyproject's lower bounds, not the pins), then JupyterLab and
pytest from that environment.

It needs the package index (pip resolves the lower bounds itself; CI reaches the registries)
and takes about a minute with pip's cache warm. The copy holds the tracked files only, so the
repository's own ``.venv`` and build products are never touched. The server itself is tested by
``test_make_lab.py``; here ``jupyter lab --version`` shows the command exists in that environment,
and one pytest run collects every test (each file imports) and runs a slice, which shows every
test dependency installed.
"""
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text(encoding="utf-8")
# What runs there: the README's own snippet and the engine against the independent LMI reference
# (collection of every test file already shows every test dependency importable).
SLICE = ["test_readme_own_plant", "test_cutting_planes_match_exact_lmi"]   # -k names


def _readme_commands():
    """The pip route as the README gives it (the backticked commands of its paragraph)."""
    para = README[README.index("Without make, pip alone does it"):]
    para = para[:para.index("\n\n")]
    return re.findall(r"`([^`]+)`", para)


def test_readme_gives_the_route_this_test_runs():
    cmds = _readme_commands()
    assert 'python3.11 -m venv .venv && .venv/bin/pip install -e ".[lab,test]"' in cmds
    assert ".venv/bin/jupyter lab notebooks/" in cmds
    assert "CSLQR_FAST=1 .venv/bin/python -m pytest tests" in cmds


@pytest.fixture(scope="module")
def copy(tmp_path_factory):
    python = shutil.which("python3.11")
    if python is None:
        pytest.skip("python3.11 is not on PATH (the README's route needs it)")
    files = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True,
                           check=True).stdout.decode().split("\0")
    dest = tmp_path_factory.mktemp("pip-route") / "cslqr"
    for rel in filter(None, files):
        src = REPO / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("VIRTUAL_ENV", "PYTHONPATH"))}
    # The README's command with two flags that change nothing the environment can do: --quiet,
    # and --no-compile (no .pyc written at install; Python compiles what it imports on first
    # use instead). Precompiling every module of the ~150 packages was a third of the
    # install's CPU time, about 35 s here.
    proc = subprocess.run(["bash", "-c", 'python3.11 -m venv .venv && .venv/bin/pip install '
                           '--quiet --no-compile -e ".[lab,test]"'], cwd=dest, env=env,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, f"the README's pip route failed:\n{proc.stdout}\n{proc.stderr}"
    return dest, env


def test_jupyter_lab_is_installed(copy):
    dest, env = copy
    out = subprocess.run([".venv/bin/jupyter", "lab", "--version"], cwd=dest, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and re.match(r"4\.", out.stdout.strip()), out


def test_pytest_runs_from_that_environment(copy):
    """One pytest run there: it collects every test file (each imports), runs the slice and
    deselects the rest, so a missing test dependency fails collection."""
    dest, env = copy
    env = dict(env, CSLQR_FAST="1", MPLBACKEND="Agg")
    run = subprocess.run([".venv/bin/python", "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "tests", "-k", " or ".join(SLICE)], cwd=dest, env=env,
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    ran = re.search(r"(\d+) passed", run.stdout)
    assert ran and int(ran.group(1)) >= 3 and "deselected" in run.stdout, run.stdout[-2000:]


def test_the_package_is_the_copy(copy):
    dest, env = copy
    out = subprocess.run([str(dest / ".venv/bin/python"), "-c",
                          "import cslqr_lib; print(cslqr_lib.__file__)"], cwd="/", env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert Path(out.stdout.strip()).is_relative_to(dest)    # editable: the copy, not elsewhere
