"""The cells the browser tests run (notebook_slice.py): every widget notebook tags its widget's
cells, and those cells alone define every name they use. No browser needed."""
import re

import pytest

from notebook_slice import MARKER, REPO, load, missing_names, tagged, widget_notebooks, widget_slice

REAL = [p for p in widget_notebooks() if p.parent == REPO / "notebooks"]


def test_every_widget_notebook_is_found():
    assert len(REAL) >= 6, [p.name for p in REAL]


@pytest.mark.parametrize("path", REAL, ids=lambda p: p.stem)
def test_widget_cells_are_tagged_and_self_contained(path):
    nb = load(path)
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    shown = [c for c in code if re.search(MARKER, "".join(c["source"]))
             or re.search(r"\bwidget\.show\(\)", "".join(c["source"]))]
    assert shown and all(tagged(c) for c in shown), "the widget's import and show() cells are tagged"
    assert tagged(code[0]), "the set-up cell is tagged"
    assert missing_names(nb) == []
    kept = [c for c in widget_slice(nb)["cells"] if c["cell_type"] == "code"]
    assert len(kept) < len(code)


def test_a_slice_missing_its_set_up_cell_is_caught():
    nb = load(REAL[0])
    first = next(c for c in nb["cells"] if c["cell_type"] == "code")
    first["metadata"]["tags"].remove("widget")
    assert missing_names(nb) != []
