"""Each widget notebook, driven in JupyterLab: Run All draws the figure, each slider redraws it,
an infeasible eps prints a clear message instead of a traceback.

The conventions the notebooks follow are in README.md beside this file; fixtures in conftest.py.
Tests of one notebook share one Lab tab and run in the order written here.
"""
import math

import pytest

pytestmark = pytest.mark.browser

# Sliders exercised (by their description, the paper's symbol) and the key that moves each
# towards feasibility: less uncertainty, less noise, a longer FIR horizon. At a bound, the other.
SLIDERS = {"eps": "ArrowLeft", "L": "ArrowRight", "sigma_eta": "ArrowLeft"}
OPPOSITE = {"ArrowLeft": "ArrowRight", "ArrowRight": "ArrowLeft"}


def readout(slider):
    return slider.locator(".widget-readout").inner_text().strip()


def shows(text, value):
    """Whether readout `text` is `value` rounded for display (e.g. '0.10' for 0.1)."""
    digits = len(text.lower().split("e")[0].partition(".")[2])
    return math.isclose(float(text), value, rel_tol=10.0 ** -digits, abs_tol=0.51 * 10.0 ** -digits)


def test_run_all_draws_one_figure(lab_notebook):
    nb = lab_notebook
    assert nb.errors() == []
    present = [s for s in map(nb.slider, SLIDERS) if s is not None]
    assert present, f"{nb.path.name}: no slider described as one of {list(SLIDERS)}"
    nb.expect(nb.plot(present[0])).to_have_count(1)
    nb.screenshot(nb.path.stem)


@pytest.mark.parametrize("description", SLIDERS)
def test_slider_redraws_figure(lab_notebook, description):
    nb = lab_notebook
    slider = nb.slider(description)
    if slider is None:
        pytest.skip(f"{nb.path.name} has no {description!r} slider")
    plot = nb.plot(slider)
    nb.expect(plot).to_have_count(1)
    old_src, old_text = plot.get_attribute("src"), readout(slider)

    handle = slider.locator(".noUi-handle[role=slider]")
    handle.press(SLIDERS[description])  # the readout follows synchronously in the page
    if readout(slider) == old_text:     # already at that bound
        handle.press(OPPOSITE[SLIDERS[description]])
    # aria-valuetext is the slider's exact value (aria-valuenow is rounded to 0.1).
    new_value = float(handle.get_attribute("aria-valuetext"))
    assert not shows(old_text, new_value), f"{description} did not move from {old_text}"

    nb.expect(plot).not_to_have_attribute("src", old_src)  # the kernel redrew ...
    nb.wait_idle()                                          # ... and finished
    nb.expect(plot).to_have_count(1)                        # replaced, not duplicated
    assert shows(readout(slider), new_value), (readout(slider), new_value)
    assert nb.errors() == []


def test_infeasible_eps_says_so(lab_notebook):
    nb = lab_notebook
    value = nb.metadata.get("cslqr", {}).get("infeasible_eps")
    if value is None:
        pytest.skip(f"{nb.path.name} declares no metadata cslqr.infeasible_eps")
    slider = nb.slider("eps")
    assert slider is not None, f"{nb.path.name} declares infeasible_eps but has no eps slider"

    box = slider.locator(".widget-readout")
    box.fill(str(value))
    box.press("Enter")
    output = nb.widget_output(slider)
    nb.expect(output).to_contain_text("Infeasible")
    nb.wait_idle()
    assert shows(readout(slider), value), f"eps readout {readout(slider)!r}, wanted {value}"
    assert "Traceback" not in output.inner_text()
    assert nb.errors() == []
