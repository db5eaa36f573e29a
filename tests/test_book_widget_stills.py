"""Widget stills drawn for the page (docs/book_conventions.md, "Readable on the page"): the book
shows the PNG a widget drew at its default values, at the widget's own size, so every widget of
``cslqr_lib/notebook/*_widget.py`` draws at most two panels a row on a figure at most 9 in wide at
100 dpi (at most 900 px: the book's column is about 800 px, so the still is shown at nearly its
own size), with titles and axis labels of at least 10 pt and tick labels and legends of at least
9 pt.

Checked on the widgets themselves (built without solving anything) and on the stills that
executed notebooks hold (``CSLQR_NOTEBOOKS_EXECUTED``, as test_book_claims.py reads them, or the
book's last build; skipped without them). tests/browser/test_book.py checks the rendered pages.
"""
import base64
import io
import json
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
from test_book_claims import executed_dir  # noqa: E402
from test_notebook_widgets import CASES  # noqa: E402  (each widget notebook's widget, small)

MAX_WIDTH_IN, MAX_DPI = 9.0, 100
TEXT_PT, SMALL_PT = 10, 9
STATE = "application/vnd.jupyter.widget-state+json"


def _widgets():
    from cslqr_lib.notebook.loop_widget import SafeLearningWidget
    makers = {name: case[1] for name, case in CASES.items()}
    makers["loop"] = SafeLearningWidget
    return makers


@pytest.fixture(scope="module", params=sorted(_widgets()))
def built(request):
    """A widget with its axes and artists built and drawn once: without solving anything where
    its empty axes can be drawn, else at its default values."""
    make = _widgets()[request.param]
    w = make()
    w.build(w.fig)
    try:
        w.canvas.draw()
    except ValueError:                 # a log axis with no data yet: draw it at its defaults
        w = make()
        w.show()
        w.canvas.draw()
    return request.param, w


def test_at_most_two_panels_a_row_on_the_page(built):
    name, w = built
    width, _ = w.fig.get_size_inches()
    assert width <= MAX_WIDTH_IN + 1e-9 and w.fig.dpi <= MAX_DPI, \
        f"{name}: {width:g} in at {w.fig.dpi:g} dpi is {width * w.fig.dpi:.0f} px"
    rows = {}
    for ax in w.fig.axes:
        if ax.get_visible():
            y0, y1 = ax.get_position().y0, ax.get_position().y1
            key = next((k for k in rows if k[0] < y1 and y0 < k[1]), (y0, y1))
            rows.setdefault(key, []).append(ax)
    assert max(len(r) for r in rows.values()) <= 2, f"{name}: {[len(r) for r in rows.values()]} panels a row"


def test_text_at_page_size(built):
    """Every visible text of the widget's figure at the page's sizes (plotting.axes.small_text:
    titles and axis labels TEXT_PT, ticks, legends and the rest SMALL_PT)."""
    from cslqr_lib.plotting.axes import LEGEND_PT, TEXT_PT as PAGE_TEXT_PT, small_text
    assert (PAGE_TEXT_PT, LEGEND_PT) == (TEXT_PT, SMALL_PT)
    name, w = built
    small = small_text(w.fig)
    assert not small, f"{name}: text below the page's size: {sorted(set(small))[:6]}"


def _stills():
    folder = executed_dir()
    for path in sorted(folder.glob("*.ipynb")) if folder.is_dir() else []:
        nb = json.loads(path.read_text(encoding="utf-8"))
        state = nb.get("metadata", {}).get("widgets", {}).get(STATE, {}).get("state", {})
        for model in state.values():
            if model.get("model_name") != "OutputModel":
                continue
            for out in model.get("state", {}).get("outputs", []):
                png = out.get("data", {}).get("image/png")
                if png:
                    yield path.stem, base64.b64decode("".join(png))


def test_executed_stills_fit_the_column():
    from PIL import Image
    stills = list(_stills())
    if not stills:
        pytest.skip(f"no executed widget stills in {executed_dir()} (run make test or make book)")
    for stem, png in stills:
        width, height = Image.open(io.BytesIO(png)).size
        assert width <= MAX_WIDTH_IN * MAX_DPI, f"{stem}: a widget still {width} px wide"
        assert np.isfinite(height) and height <= 1.2 * MAX_WIDTH_IN * MAX_DPI, f"{stem}: {height} px tall"
