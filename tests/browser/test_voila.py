"""The Voila dashboard (`make app`): a widget notebook renders as an app, with its figure, and a
slider move redraws it.

One notebook, the fastest widget notebook (about 10 s to render under CSLQR_FAST=1), and one slider
move keep this under a minute; tests/browser/test_widgets.py covers every notebook and slider in
JupyterLab. Fixtures (`voila_app`, the VoilaPage page object) are in conftest.py; Voila's pitfalls
(streamed page, HEAD probe, per-cell timeout, kernels that live until the server stops) are
handled there.
"""
from pathlib import Path

import pytest

from test_widgets import figures, readout, shows

pytestmark = pytest.mark.browser

# The fastest widget notebook; its L slider moves one step up (a longer FIR horizon stays feasible).
NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "01_sls_parametrisation.ipynb"
SLIDER, KEY = "L", "ArrowRight"


@pytest.fixture(scope="module")
def app(voila_app):
    assert NOTEBOOK.is_file(), f"{NOTEBOOK} is gone: point NOTEBOOK at the fastest widget notebook"
    page = voila_app(NOTEBOOK)
    yield page
    page.screenshot(f"voila-{NOTEBOOK.stem}-final")


def test_voila_renders_one_figure(app):
    assert app.errors() == []
    assert app.slider(SLIDER) is not None, f"Voila shows no {SLIDER!r} slider"
    assert len(figures(app, SLIDER)) == 1
    app.screenshot(f"voila-{app.path.stem}")


def test_voila_slider_redraws_figure(app):
    slider = app.slider(SLIDER)
    old_figures, old_text = figures(app, SLIDER), readout(slider)
    assert len(old_figures) == 1

    handle = slider.locator(".noUi-handle[role=slider]")
    with app.redraw(SLIDER):
        handle.press(KEY)
        new_value = float(handle.get_attribute("aria-valuetext"))
        assert not shows(old_text, new_value), f"{SLIDER} did not move from {old_text}"

    assert app.errors() == []
    new_figures = figures(app, SLIDER)
    said = app.widget_output(SLIDER).inner_text()
    assert len(new_figures) == 1, f"{len(new_figures)} figures after moving {SLIDER}: {said!r}"
    assert new_figures != old_figures, "the figure did not change"
    assert shows(readout(slider), new_value), f"readout {readout(slider)!r}, slider at {new_value}"
