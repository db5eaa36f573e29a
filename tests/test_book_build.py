"""docs/build_book.py's ``--executed``: notebooks executed before a change of prose (a paper-scale
run, nbmake's copies) are rendered with their outputs and the current prose, captions and alt
texts of notebooks/. Checked on two small notebooks, without building anything."""
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "docs"))
import build_book  # noqa: E402


def _nb(markdown, alt, outputs, widgets=None):
    meta = {"widgets": widgets} if widgets else {}
    return {"nbformat": 4, "nbformat_minor": 5, "metadata": meta, "cells": [
        {"cell_type": "markdown", "id": "m1", "metadata": {}, "source": [markdown]},
        {"cell_type": "code", "id": "c1", "execution_count": 3 if outputs else None,
         "metadata": {"mystnb": {"image": {"alt": alt}}}, "outputs": outputs,
         "source": ["print(1)"]}]}


def test_graft_keeps_the_prose_and_takes_the_outputs(tmp_path):
    out = [{"output_type": "stream", "name": "stdout", "text": "1\n"}]
    state = {"application/vnd.jupyter.widget-state+json": {"state": {"m": {}}}}
    ours, theirs = tmp_path / "ours.ipynb", tmp_path / "theirs.ipynb"
    ours.write_text(json.dumps(_nb("new prose", "new alt text", [])), encoding="utf-8")
    theirs.write_text(json.dumps(_nb("old prose", "old alt text", out, state)), encoding="utf-8")
    nb = json.loads(build_book.graft(ours, theirs))
    md, code = nb["cells"]
    assert md["source"] == ["new prose"]
    assert code["metadata"]["mystnb"]["image"]["alt"] == "new alt text"
    assert code["outputs"] == out and code["execution_count"] == 3
    assert nb["metadata"]["widgets"] == state


def test_hidden_files_of_an_executed_folder_are_not_staged(tmp_path):
    """nbmake run with the executed folder as its rootdir leaves .pytest_cache/README.md there;
    staged, it is a page outside every toctree and fails the -W build."""
    (tmp_path / ".pytest_cache").mkdir()
    (tmp_path / ".pytest_cache" / "README.md").write_text("cache", encoding="utf-8")
    (tmp_path / "00_overview.ipynb").write_text("{}", encoding="utf-8")
    staged = {str(p) for p in build_book._wanted(tmp_path)}
    assert "notebooks/00_overview.ipynb" in staged
    assert not any(".pytest_cache" in p for p in staged)
