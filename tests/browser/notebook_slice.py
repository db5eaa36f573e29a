"""Which notebooks the browser tests open, and which of their cells they run.

A widget notebook's widget needs only a few of its cells: the set-up cell, the cells computing
what the widget is built from, and the cell displaying it. Those cells carry the tag ``widget``.
The browser tests open the notebook with every other code cell removed (markdown kept) and Run
All of that: the front end is what they test, and the full notebook runs top to bottom under
nbmake in the same ``make test``. A notebook with no ``widget`` tag (the toy fixtures) runs whole.
``missing_names`` checks statically that the tagged cells define every name they use, so a slice
cannot silently depend on a cell left out.
"""
import ast
import builtins
import copy
import json
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO / "docs" / "_ext"))
# a notebook importing a widget class is a widget notebook (the book's rule, the same regex)
from cslqr_book.contents import WIDGET_MARKER as MARKER  # noqa: E402
TAG = "widget"


def widget_notebooks():
    """The toy fixtures, then every notebooks/*.ipynb whose source matches MARKER."""
    real = [p for p in sorted((REPO / "notebooks").glob("*.ipynb"))
            if re.search(MARKER, p.read_text(encoding="utf-8"))]
    return sorted((HERE / "fixtures").glob("*.ipynb")) + real


def tagged(cell):
    return TAG in cell.get("metadata", {}).get("tags", [])


def widget_slice(nb):
    """The notebook (nbformat dict) with every untagged code cell removed, if any is tagged."""
    if not any(tagged(c) for c in nb["cells"] if c["cell_type"] == "code"):
        return nb
    out = copy.deepcopy(nb)
    out["cells"] = [c for c in nb["cells"] if c["cell_type"] != "code" or tagged(c)]
    return out


def _names(tree):
    """(names bound anywhere in the cell, names read anywhere in it)."""
    bound, read = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            (bound if isinstance(node.ctx, (ast.Store, ast.Del)) else read).add(node.id)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            bound |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            bound.add(node.name)
            bound |= {a.arg for a in ast.walk(node.args) if isinstance(a, ast.arg)}
        elif isinstance(node, ast.Lambda):
            bound |= {a.arg for a in ast.walk(node.args) if isinstance(a, ast.arg)}
    return bound, read


def missing_names(nb):
    """Names a kept code cell reads that no kept cell up to it binds (nor a builtin)."""
    known, missing = set(dir(builtins)), []
    for cell in widget_slice(nb)["cells"]:
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        bound, read = _names(ast.parse(source))
        known |= bound
        missing += sorted(read - known)
    return missing


def load(path):
    return json.loads(Path(path).read_text(encoding="utf-8"))
