"""The command line, called as a subprocess (``python -m cslqr_lib``) for every case.

Every user mistake gives exactly one line on stderr naming the argument and the fix,
exit status 2 and no traceback, before any work starts (no panel file is written).
The mistakes are started together and collected once, to spend the interpreter
start-ups in parallel.
"""
import os
import subprocess
import sys

import pytest

ENV = dict(os.environ, CSLQR_FAST="1", MPLBACKEND="Agg")
CLI = [sys.executable, "-m", "cslqr_lib"]

# name -> (arguments after `figures`, extra environment, words the line must contain)
MISTAKES = {
    "unwritable --out": (["--out", "/proc/nope"], {}, ["--out", "/proc/nope", "cannot create",
                                                        "writ"]),
    "file as --out": (["--out", "{file}"], {}, ["--out", "is a file, not a folder"]),
    "below a file --out": (["--out", "{file}/sub"], {}, ["--out", "cannot create"]),
    "empty --out": (["--out", ""], {}, ["--out", "empty"]),
    "--jobs 0": (["--jobs", "0"], {}, ["--jobs", "below 1", "at least 1"]),
    "--jobs -3": (["--jobs", "-3"], {}, ["--jobs", "below 1"]),
    "--jobs two": (["--jobs", "two"], {}, ["--jobs", "not a whole number"]),
    "unknown panel": (["--only", "fig9"], {}, ["--only", "invalid choice", "'fig9'", "fig1a",
                                               "fig2c"]),
    "unreachable --dask": (["--dask", "tcp://127.0.0.1:1", "--dask-timeout", "1.5"], {},
                           ["--dask", "tcp://127.0.0.1:1", "within 1.5 s", "--dask-timeout"]),
    "bad --dask address": (["--dask", "nonsense://x", "--dask-timeout", "1"], {},
                           ["--dask", "not a scheduler address", "tcp://"]),
    "--dask-timeout 0": (["--dask", "local", "--dask-timeout", "0"], {},
                         ["--dask-timeout", "positive number of seconds"]),
    "--dask-timeout alone": (["--dask-timeout", "5"], {}, ["--dask-timeout", "--dask"]),
    "bad CSLQR_JOBS": ([], {"CSLQR_JOBS": "0"}, ["CSLQR_JOBS", "int >= 1"]),
    "unwritable CSLQR_CACHE": ([], {"CSLQR_CACHE": "/proc/nope/cache"}, ["CSLQR_CACHE",
                                                                        "writ"]),
}


@pytest.fixture(scope="module")
def mistakes(tmp_path_factory):
    base = tmp_path_factory.mktemp("cli")
    afile = base / "a_file.txt"
    afile.write_text("not a folder")
    results, running = {}, []

    def collect(name, proc, out):
        stdout, stderr = proc.communicate(timeout=300)
        results[name] = (proc.returncode, stdout, stderr, out)

    for name, (args, env, _) in MISTAKES.items():
        out = base / name.replace(" ", "_").replace("/", "_")
        argv = [a.replace("{file}", str(afile)) for a in args]
        if "--out" not in argv:
            argv += ["--out", str(out)]
        if len(running) == 4:                       # a few at a time on a small machine
            collect(*running.pop(0))
        running.append((name, subprocess.Popen(CLI + ["figures"] + argv, env=dict(ENV, **env),
                                                stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                                text=True), out))
    for item in running:
        collect(*item)
    return results


@pytest.mark.parametrize("name", MISTAKES)
def test_user_mistake_gives_one_line_and_status_2(mistakes, name):
    status, stdout, stderr, out = mistakes[name]
    assert status == 2, (stdout, stderr)
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    line = lines[0]
    assert "error:" in line
    for word in MISTAKES[name][2]:
        assert word in line, (word, line)
    if out.is_dir():
        assert not list(out.glob("*.png"))                          # no work started


def test_help_states_the_default_dask_timeout():
    out = subprocess.run(CLI + ["figures", "--help"], capture_output=True, text=True, env=ENV,
                         timeout=120)
    assert out.returncode == 0
    assert "--dask-timeout SECONDS" in out.stdout and "(default: 10)" in out.stdout
    assert "--jobs N" in out.stdout and ">= 1" in out.stdout


def test_missing_command_is_one_line():
    out = subprocess.run(CLI, capture_output=True, text=True, env=ENV, timeout=120)
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "figures" in out.stderr and "Traceback" not in out.stderr


def test_cli_writes_every_requested_panel_and_then_loads_them(tmp_path):
    """The default cache: in ``make test`` notebook 06 has filled it already, so the first run
    may load rather than compute; either way every requested file is written, and a second run
    loads every panel from the cache (the panels are computed under Dask below, with
    ``--refresh``)."""
    args = CLI + ["figures", "--fast", "--out", str(tmp_path), "--only", "fig2b", "fig2c"]
    first = subprocess.run(args + ["--jobs", "2"], capture_output=True, text=True, env=ENV,
                           timeout=900)
    assert first.returncode == 0, first.stderr
    for name in ("fig2b", "fig2c"):
        assert f"{name}: " in first.stdout
        for ext in ("png", "npz", "csv"):
            assert (tmp_path / f"{name}.{ext}").stat().st_size > 0
    assert "total" in first.stdout and "cache: " in first.stdout
    (tmp_path / "fig2b.png").unlink()
    again = subprocess.run(args, capture_output=True, text=True, env=ENV, timeout=300)
    assert again.returncode == 0, again.stderr
    assert "fig2b: cached" in again.stdout and "fig2c: cached" in again.stdout
    assert (tmp_path / "fig2b.png").stat().st_size > 0


def test_cli_on_a_local_dask_cluster(tmp_path):
    pytest.importorskip("distributed")
    out = subprocess.run(CLI + ["figures", "--fast", "--out", str(tmp_path), "--only", "fig2c",
                                "--dask", "local", "--jobs", "1", "--refresh"],
                         capture_output=True, text=True, env=ENV, timeout=600)
    assert out.returncode == 0, out.stderr
    # --refresh: computed on the cluster, not loaded from the cache an earlier run filled
    assert "dask: <Client" in out.stdout and "fig2c: computed" in out.stdout
    assert (tmp_path / "fig2c.csv").stat().st_size > 0


def test_cli_on_a_running_scheduler_without_then_with_a_worker(tmp_path):
    distributed = pytest.importorskip("distributed")
    args = CLI + ["figures", "--fast", "--out", str(tmp_path), "--only", "fig2c", "--dask"]
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp://",
                                  dashboard_address=None, scheduler_port=0) as cluster:
        address = cluster.scheduler_address
        idle = subprocess.run(args + [address, "--dask-timeout", "1"], capture_output=True,
                              text=True, env=ENV, timeout=300)
        assert idle.returncode == 2 and len(idle.stderr.strip().splitlines()) == 1, idle.stderr
        assert "--dask" in idle.stderr and "no workers" in idle.stderr
        cluster.scale(1)
        ready = subprocess.run(args + [address, "--refresh"], capture_output=True, text=True,
                               env=ENV, timeout=600)
    assert ready.returncode == 0, ready.stderr
    assert f"dask: <Client: '{address}'" in ready.stdout and "fig2c: computed" in ready.stdout
