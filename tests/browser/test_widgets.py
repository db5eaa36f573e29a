"""Each widget notebook, driven in JupyterLab: Run All (of its widget's cells, tagged
``widget``: notebook_slice.py) draws the figure, each slider redraws it, an infeasible eps prints
a clear message instead of a traceback.

The conventions the notebooks follow are in README.md beside this file; fixtures in conftest.py.
Tests of one notebook share one Lab tab (opened and Run-All'ed once), each leaving it feasible.
"""
import re

import pytest

pytestmark = pytest.mark.browser

# Sliders exercised (by their description, the paper's symbol) and the key that moves each
# towards feasibility: less uncertainty, less noise, a longer FIR horizon. At a bound, the other.
SLIDERS = {"eps": "ArrowLeft", "L": "ArrowRight", "sigma_eta": "ArrowLeft"}
OPPOSITE = {"ArrowLeft": "ArrowRight", "ArrowRight": "ArrowLeft"}


def readout(slider):
    return slider.locator(".widget-readout").inner_text().strip()


def shows(text, value):
    """Whether readout `text` is `value` rounded for display (e.g. '0.10' for 0.1, '1.0e-3')."""
    mantissa, _, exponent = text.lower().partition("e")
    last_place = 10.0 ** (int(exponent or 0) - len(mantissa.partition(".")[2]))
    return abs(float(text) - value) <= 0.51 * last_place


def figures(nb, description):
    """The images in the widget Output beside that slider (the convention: exactly one)."""
    images = nb.plot(description)
    return [images.nth(i).get_attribute("src") for i in range(images.count())]


# After Run All or a redraw the kernel is idle and the page settled: plain asserts, no retries.
def test_run_all_draws_one_figure(lab_notebook):
    nb = lab_notebook
    assert nb.errors() == []
    present = [d for d in SLIDERS if nb.slider(d) is not None]
    assert present, f"{nb.path.name}: no slider described as one of {list(SLIDERS)}"
    assert len(figures(nb, present[0])) == 1
    # ... and no stale static copy below the widget (the inline backend shows pyplot figures).
    assert nb.cell_images(present[0]).count() == 1, "more than one image in the widget's cell"
    nb.screenshot(nb.path.stem)


@pytest.mark.parametrize("description", SLIDERS)
def test_slider_redraws_figure(lab_notebook, description):
    nb = lab_notebook
    slider = nb.slider(description)
    if slider is None:
        pytest.skip(f"{nb.path.name} has no {description!r} slider")
    old_figures, old_text = figures(nb, description), readout(slider)
    assert len(old_figures) == 1, f"{len(old_figures)} figures before moving {description}"

    handle = slider.locator(".noUi-handle[role=slider]")
    with nb.redraw(description):
        handle.press(SLIDERS[description])  # the readout follows synchronously in the page
        if readout(slider) == old_text:     # already at that bound
            handle.press(OPPOSITE[SLIDERS[description]])
        # aria-valuetext is the slider's exact value (aria-valuenow is rounded to 0.1)
        new_value = float(handle.get_attribute("aria-valuetext"))
        assert not shows(old_text, new_value), f"{description} did not move from {old_text}"

    assert nb.errors() == []
    new_figures = figures(nb, description)
    said = nb.widget_output(description).inner_text()
    assert len(new_figures) == 1, f"{len(new_figures)} figures after moving {description}: {said!r}"
    assert new_figures != old_figures, "the figure did not change"
    assert shows(readout(slider), new_value), f"readout {readout(slider)!r}, slider at {new_value}"


def test_infeasible_eps_says_so(lab_notebook):
    nb = lab_notebook
    value = nb.metadata.get("cslqr", {}).get("infeasible_eps")
    if value is None:
        pytest.skip(f"{nb.path.name} declares no metadata cslqr.infeasible_eps")
    slider = nb.slider("eps")
    assert slider is not None, f"{nb.path.name} declares infeasible_eps but has no eps slider"

    box, old_text = slider.locator(".widget-readout"), readout(slider)
    with nb.redraw("eps"):
        box.fill(str(value))
        box.press("Enter")

    nb.screenshot(f"{nb.path.stem}-infeasible")
    assert nb.errors() == []
    text = nb.widget_output("eps").inner_text()
    assert re.search(r"^\s*Infeasible", text, re.MULTILINE), f"no 'Infeasible...' line in {text!r}"
    assert "Traceback" not in text
    assert shows(readout(slider), value), f"eps readout {readout(slider)!r}, wanted {value}"

    with nb.redraw("eps"):  # back to the feasible value, so test order does not matter
        box.fill(old_text)
        box.press("Enter")
    assert nb.errors() == [] and len(figures(nb, "eps")) == 1
