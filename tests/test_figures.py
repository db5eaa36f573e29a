"""The reproduced figures of Section 6: numbers in the figure data and the files written.
(The cache, the sweeps and the command line are tested in ``test_runtime.py``,
``test_faults.py`` and ``test_cli.py``.)

The panels are computed once per session in fast mode through the on-disk cache
(``.cache/cslqr`` unless ``CSLQR_CACHE`` is set), so the notebook run that follows in
``make test`` and later runs load them.
"""
import csv
import math

import matplotlib
import numpy as np
import pytest

import cslqr_lib as cl
from cslqr_lib import figures
from cslqr_lib.figures import fig2c, style
from cslqr_lib.model import section6 as setting

matplotlib.use("Agg")


@pytest.fixture(scope="session")
def panels():
    return {name: figures.panel_data(name, fast=True)[0] for name in figures.PANELS}


def _inside(data):
    """Every plotted state and input of a trajectory panel, NaN padding removed."""
    for i in range(len(data["x0"])):
        m = int(data["steps"][i])
        yield data["x"][i, :m + 1], data["u"][i, :m]


@pytest.mark.parametrize("name", ["fig1a", "fig1b"])
def test_trajectories_satisfy_the_constraints(panels, name):
    d = panels[name]
    assert len(d["x0"]) >= 2
    for x, u in _inside(d):
        assert np.all(np.isfinite(x)) and np.all(np.isfinite(u))
        assert np.abs(x).max() <= setting.R_X
        assert np.abs(u).max() <= setting.R_U


def test_fig1a_paper_setting_is_infeasible_and_eps_is_the_largest(panels):
    d = panels["fig1a"]
    # docs/errata.md: smallest tau is 12 eps (printed) and ~14 eps (sound) on the double integrator
    assert float(d["tau_min_true_printed"]) == pytest.approx(1.2, abs=1e-6)
    assert 1.40 <= float(d["tau_min_true_sound"]) <= 1.46
    assert float(d["tau_min_sound"]) >= 1                 # our estimate, sound bound
    assert str(d["verdict_sound"]).startswith("infeasible")
    assert str(d["verdict_printed"]).startswith("infeasible")
    eps_fig, eps_max = float(d["eps_fig"]), float(d["eps_max_sound"])
    assert 0 < eps_max - eps_fig < 1e-4                     # rounded down, 4 decimals
    assert float(d["eps_max_printed"]) > eps_max             # the printed bound is looser
    # feasible just below eps_max, infeasible just above (sigma_eta = 0.5 at x0 = 0)
    from cslqr_lib.figures.design import DesignSettings, excitation_at
    s = DesignSettings()
    assert excitation_at(eps_max, s) >= 0.5 > excitation_at(eps_max + 2 * s.eps_tol, s)


def test_fig1a_warm_start_hands_over_inside_the_box(panels):
    d = panels["fig1a"]
    r_T = float(d["r_T"])
    for i, x0 in enumerate(d["x0"]):
        sw = int(d["switch"][i])
        if np.abs(x0).max() > r_T:
            assert sw == int(d["H"])
            assert np.abs(d["x"][i, sw]).max() <= r_T                     # simulated
            assert d["warm_x_bound"][i, -1] <= r_T                         # certified
            assert np.all(np.abs(d["x"][i, :sw + 1]).max(axis=1) <= d["warm_x_bound"][i] + 1e-9)
        else:
            assert sw == 0
    assert np.any(d["switch"] > 0) and np.any(d["switch"] == 0)


def test_fig1b_starts_large(panels):
    d = panels["fig1b"]
    assert np.all(d["switch"] == 0)
    assert np.abs(d["x0"]).max(axis=1).min() >= 5.0          # larger than Fig. 1a's hand-over box
    assert np.all(d["largest_multiple"] >= 1.0)
    assert np.all(d["gamma"] < 1) and np.all(d["tau"] < 1)


def test_fig2a_error_falls_like_inverse_sqrt_T(panels):
    d = panels["fig2a"]
    assert d["errors"].shape == (int(d["trials"]), len(d["T"]))
    assert np.all(np.diff(d["median"]) < 0)
    assert np.all(d["q25"] <= d["median"]) and np.all(d["median"] <= d["q75"])
    fit = d["T"] >= int(d["T_fit"])
    slope = np.polyfit(np.log(d["T"][fit]), np.log(d["median"][fit]), 1)[0]
    assert slope == pytest.approx(float(d["slope"]))
    assert abs(slope + 0.5) <= 0.12
    assert d["max_abs_x"].max() <= setting.R_X and d["max_abs_u"].max() <= setting.R_U


def test_fig2b_grows_with_r_x_and_shrinks_with_eps(panels):
    d = panels["fig2b"]
    sig, ok = d["sigma_eta_max"], d["feasible"]
    assert np.all(np.isnan(sig[~ok])) and np.all(sig[ok] >= 0)
    for i in range(len(d["eps"])):                            # along r_x
        row = sig[i, ok[i]]
        assert np.all(np.diff(row) >= -1e-6)
        assert np.all(np.diff(ok[i].astype(int)) >= 0)       # once feasible, stays feasible
    for j in range(len(d["r_x"])):                            # along eps
        col = sig[ok[:, j], j]
        assert np.all(np.diff(col) <= 1e-6)
        assert np.all(np.diff(ok[:, j].astype(int)) <= 0)
    assert np.all(sig[:, -1] > sig[:, ok.argmax(axis=1)].diagonal())     # strictly more room


def test_fig2b_point_agrees_with_synthesize(panels):
    d = panels["fig2b"]
    i, j = len(d["eps"]) - 1, len(d["r_x"]) - 2
    eps, r_x, sig, tau = d["eps"][i], d["r_x"][j], d["sigma_eta_max"][i, j], d["tau"][i, j]
    prob = setting.problem(setting.estimate(eps, 0), r_x=r_x)
    unc = setting.uncertainty(eps)
    cl.synthesize(prob, setting.L, uncertainty=unc, tau=float(tau) * (1 + 1e-9), sigma_eta=0.999 * sig)
    with pytest.raises(cl.InfeasibleError):
        cl.synthesize(prob, setting.L, uncertainty=unc, tau=float(tau), sigma_eta=1.02 * sig)


def test_fig2c_gap_is_infinite_where_42_is_infeasible(panels):
    d = panels["fig2c"]
    eps = d["eps"]
    for b in fig2c.BOUNDS:
        M, z = d[f"M_{b}"], d[f"zeta_inf_{b}"]
        t = float(d[f"transition_{b}"])
        assert np.all(np.isinf(M[z >= 0.5]))                       # (4.2) undefined
        assert np.all(np.isinf(M[eps > t])) and np.all(np.isfinite(M[eps < t]))
        assert np.all(M[np.isfinite(M)] >= 0) and np.all(M[np.isfinite(M)] < 1e-4)   # ~optimal
        assert np.all(np.diff(z) > 0)
        # independently: (4.2) feasible just below the transition, infeasible just above
        prob = setting.problem(setting.true_system())
        below = cl.robustness_gap(prob, setting.uncertainty(t), L=int(d["L"]), paper_l1=(b == "printed"))
        above = cl.robustness_gap(prob, setting.uncertainty(t + 2e-3), L=int(d["L"]),
                                  paper_l1=(b == "printed"))
        assert math.isfinite(below) and math.isinf(above)
    # the paper reports the transition between eps = 0.03 and 0.05 (printed bound)
    assert 0.03 <= float(d["transition_printed"]) <= 0.05
    assert float(d["transition_sound"]) < float(d["transition_printed"])


@pytest.mark.parametrize("name", figures.PANELS)
def test_figures_are_readable(panels, name):
    fig, axes = figures.plot_panel(name, panels[name])
    axes = np.atleast_1d(axes)
    for ax in axes:
        assert ax.get_xlabel() and ax.get_ylabel()
        assert ax.get_legend() is not None
    texts = " ".join(" ".join(t.get_text().split()) for t in fig.texts)   # wrapped lines joined
    assert "Q=R=I" in texts and "not stated in the paper" in texts
    title = (fig._suptitle.get_text() if fig._suptitle else "") + axes[0].get_title()
    assert title.startswith("Fig. " + name[3:5])
    matplotlib.pyplot.close(fig)


def test_written_files(panels, tmp_path):
    paths = figures.write_panel("fig2a", panels["fig2a"], tmp_path)
    png, npz, csv_path = paths
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with np.load(npz) as f:
        assert np.allclose(f["median"], panels["fig2a"]["median"])
    rows = list(csv.reader(open(csv_path)))
    assert rows[0] == ["T", "median", "q25", "q75"]
    assert len(rows) == 1 + len(panels["fig2a"]["T"])
    assert float(rows[1][1]) == pytest.approx(panels["fig2a"]["median"][0], rel=1e-8)


def test_caption_wraps_between_formulas_within_the_width():
    text = setting.CAPTION + r"; a formula with spaces $x_0=(-6, 0)$ and $|x_0|_\infty > r_T$ stays whole"
    for width in (20, 40, 80, 400):
        lines = style.wrap(text, width).split("\n")
        assert " ".join(lines) == " ".join(text.split())             # only spaces became breaks
        assert all(line.count("$") % 2 == 0 for line in lines)       # no formula split
        longest = max(style.shown_length(w) for w in style.words(text))
        assert all(style.shown_length(line) <= max(width, longest) for line in lines)
        assert all(style.shown_length(a + " " + style.words(b)[0]) > width
                   for a, b in zip(lines, lines[1:]))                 # each line as full as fits
    assert "$x_0=(-6, 0)$" in style.words(text)
    assert style.shown_length(r"$|x|_\infty\leq 8$") == 7                  # |x|∞≤8
