"""Plotting helpers draw what they are given and return (fig, ax)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import cslqr_lib as cl  # noqa: E402
from cslqr_lib.analysis import tube  # noqa: E402
from cslqr_lib.theory import landscape as ls
from cslqr_lib.plotting import responses as plotting


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def taps():
    rng = np.random.default_rng(0)
    phi_x = rng.standard_normal((6, 2, 2))
    phi_x[0] = np.eye(2)
    return phi_x, rng.standard_normal((6, 1, 2))


def test_plot_responses_one_line_per_entry(taps):
    fig, ax = plotting.plot_responses(*taps)
    assert len(ax.get_lines()) == 4 + 2 + 1           # entries of Phi_x, Phi_u, the zero line
    assert np.allclose(ax.get_lines()[0].get_ydata(), taps[0][:, 0, 0])


def test_plot_tube_on_given_axes(taps):
    fig0, ax0 = plt.subplots()
    tb = tube.worst_case_tube(taps[0], np.array([1.0, 0.0]), 0.1, horizon=10)
    X = cl.Polytope.box(2, 3.0)
    fig, ax = plotting.plot_tube(tb, 1, polytope=X, ax=ax0)
    assert ax is ax0 and fig is fig0
    ys = sorted(float(line.get_ydata()[0]) for line in ax.get_lines()[2:])
    assert ys == [-3.0, 3.0]                           # the two constraint lines
    assert np.allclose(ax.get_lines()[0].get_ydata(), tb.upper[:, 1])


def test_plot_trajectories_and_phase(di_prob):
    res = cl.synthesize(di_prob, L=6)
    w = np.random.default_rng(0).uniform(-0.1, 0.1, (20, 2))
    trajs = [cl.simulate(di_prob.system, res.controller(), np.array([1.0, 0.0]), w)] * 3
    fig, ax = plotting.plot_trajectories(trajs, coordinate=0, polytope=di_prob.X, label="sim")
    assert len(ax.get_lines()) == 3 + 2
    assert ax.get_legend_handles_labels()[1] == ["sim"]
    fig, ax = plotting.plot_trajectories(trajs, signal="u", polytope=di_prob.U)
    assert np.allclose(ax.get_lines()[0].get_ydata(), trajs[0].u[:, 0])
    fig, ax = plotting.plot_phase(trajs, X=di_prob.X)
    assert len(ax.get_lines()) == 3 * 2 + 4


def test_plot_landscape_marks_optimum():
    g, t = np.array([0.2, 0.5, 0.8]), np.array([0.3, 0.6])
    obj = np.array([[np.inf, 5.0, 6.0], [4.0, 3.0, 7.0]])
    st = np.array([[ls.INFEASIBLE, ls.OK, ls.OK], [ls.OK, ls.OK, ls.OK]], dtype=object)
    land = ls.Landscape(g, t, obj, st, np.array([5.0, 3.0]), np.array([0.5, 0.5]), (0.5, 0.6, 3.0))
    fig, ax = plotting.plot_landscape(land)
    star = [line for line in ax.get_lines() if line.get_marker() == "*"][0]
    assert star.get_xdata()[0] == 0.5 and star.get_ydata()[0] == 0.6


def test_plot_curves_with_reference():
    fig, ax = plotting.plot_curves([1, 2, 3], {"a": [1, 2, 3], "b": [3, 2, 1]}, hline=(1.0, "ref"),
                                   logy=True)
    assert [l.get_label() for l in ax.get_lines()] == ["a", "b", "ref"]
    assert ax.get_yscale() == "log"


def test_plot_robust_panel_fits_the_tube(taps):
    rob = tube.worst_case_tube(taps[0], np.zeros(2), 0.1, c_tau=0.3, horizon=12)
    nom = tube.worst_case_tube(taps[0], np.zeros(2), 0.1, horizon=12)
    X = cl.Polytope.box(2, 100.0)
    fig, ax = plotting.plot_robust_panel(rob, nom, 0, polytope=X)
    top = 1.3 * np.abs(rob.upper[:, 0]).max()
    assert ax.get_ylim() == pytest.approx((-top, top))
    assert "off scale" in ax.get_title()


# ----------------------------------------------------------------------------- notebook plots
def test_plot_gain_set_marks_the_gains(di_prob):
    from cslqr_lib.notebook.parametrisation import nonconvexity_demo
    demo = nonconvexity_demo(di_prob, grid=21)
    fig, ax = plotting.plot_gain_set(demo)
    marks = [tuple(np.ravel(line.get_xydata())) for line in ax.get_lines()]
    assert (4.0, -2.0) in marks and (0.0, 2.0) in marks and (2.0, 0.0) in marks
    assert "1" in ax.get_title()


def test_plot_feasibility_and_cost_curves():
    from cslqr_lib.notebook.tightening import FeasibilityCurves
    eps = np.array([0.01, 0.05])
    curves = FeasibilityCurves(eps, np.array([0.2, 0.9]), np.array([0.3, 1.2]), np.array([0.1, 0.5]),
                               {"L1 printed": 0.06, "L1 sound": 0.04, "H-inf": 0.08})
    fig, ax = plotting.plot_feasibility(curves)
    vlines = [line.get_xdata()[0] for line in ax.get_lines() if line.get_linestyle() == ":"]
    assert sorted(vlines) == [0.04, 0.06, 0.08]
    assert np.allclose(ax.get_lines()[1].get_ydata(), [0.3, 1.2])


def test_plot_small_ball_panels():
    from cslqr_lib.plotting.bounds import plot_small_ball_panels
    from cslqr_lib.notebook.sample_complexity import small_ball_c1
    c1 = small_ball_c1(thetas=(0.1, 0.5), n_samples=2000)
    fig, axes = plot_small_ball_panels(c1)
    assert len(axes) == 2 and "theta = 0.5" in axes[1].get_title()


def _bounds_figures():
    """Every plot of cslqr_lib.plotting.bounds (notebooks 04, 05, 07) on small stand-ins of its
    inputs, drawn on its own new figure (the notebooks' default)."""
    from types import SimpleNamespace as NS
    from cslqr_lib.notebook.sample_complexity import small_ball_c1
    from cslqr_lib.plotting import bounds
    rng = np.random.default_rng(0)
    bound = lambda v, ok: NS(terms={"formula": v}, applies=ok, value=v)   # noqa: E731
    outcome = NS(subopt_lqr=0.05, feasible=True, thm_a5={"sound": bound(3.0, False)})
    evs = [NS(eps=e, thm41=bound(40 * e, e < 0.01), thm41_zeta=bound(20 * e, e < 0.01),
              subopt=lambda lqr=True, e=e: np.array([e, 2 * e]), outcomes=[outcome])
           for e in (0.001, 0.005, 0.02)]
    Ts = np.array([100, 300, 1000])
    result = NS(Ts=Ts, sigma_eta=0.1, slope=lambda: -0.5,
                quartiles=lambda: (0.8 / np.sqrt(Ts), 1 / np.sqrt(Ts), 1.2 / np.sqrt(Ts)))
    cell = lambda w, a: NS(winner=w, switch=NS(additive_preferred=a))      # noqa: E731
    grid = [[cell("sls", False), cell("additive", True)], [None, cell("tie", True)]]
    x, u = rng.standard_normal((3, 11, 2)), rng.standard_normal((3, 10, 1))
    return {
        "suboptimality": bounds.plot_suboptimality({30: evs, 15: evs})[0],
        "outcome bars": bounds.plot_outcome_bars(evs[0])[0],
        "estimation": bounds.plot_estimation(result, bound=2 / np.sqrt(Ts))[0],
        "ratio scaling": bounds.plot_ratio_scaling([0.5, 1, 2], {"a": [1, 2, 4], "b": [2, 3, 5]})[0],
        "learning trajectories": bounds.plot_learning_trajectories(x, 8.0)[0],
        "constraint use": bounds.plot_constraint_use(x, u, 8.0, 4.0, worst=(0.3, 0.2))[0],
        "small ball": bounds.plot_small_ball([0, 1], [0.9, 1.0], 0.2, exact=[0.9, 1.0])[0],
        "reduction map": bounds.plot_reduction_map(grid, [2.0, 8.0], [0.0, 0.8])[0],
        "small ball panels": bounds.plot_small_ball_panels(
            small_ball_c1(thetas=(0.1, 0.5, 0.9), n_samples=2000))[0],
    }


def test_bounds_plots_text_at_page_size():
    """docs/book_conventions.md, "Readable on the page": titles and axis labels of at least
    10 pt, every other text (ticks, legends, the reduction map's letters) of at least 9 pt, and
    at most two panels a row on at most 9 in: the figures of notebooks 04, 05 and 07."""
    from cslqr_lib.plotting.axes import LEGEND_PT, PAGE_WIDTH, small_text
    for name, fig in _bounds_figures().items():
        assert not small_text(fig), f"plot {name}: text below the page's size: {small_text(fig)[:4]}"
        assert fig.get_size_inches()[0] <= PAGE_WIDTH + 1e-9, f"plot {name}: {fig.get_size_inches()} in"
        rows = {}
        for ax in fig.axes:
            rows.setdefault(round(ax.get_position().y1, 3), []).append(ax)
        assert max(map(len, rows.values())) <= 2, f"plot {name}: {[len(r) for r in rows.values()]} panels a row"
    fig, ax = plt.subplots()
    ax.legend(handles=ax.plot([0, 1], label="x"), fontsize=LEGEND_PT - 1)
    assert small_text(fig) == [f"'x' at {LEGEND_PT - 1:g} pt (at least {LEGEND_PT})"]  # the check can fail


# ----------------------------------------------------------------------------- live artists
def test_live_band_and_lines_move_in_place():
    from cslqr_lib.plotting.live import LiveBand, LiveLines
    fig, ax = plt.subplots()
    band, lines = LiveBand(ax), LiveLines(ax, 3, label="l", color="C1")
    n_artists = len(ax.get_children())
    band.set([0, 1, 2], [-1, -2, -3], [1, 2, 3])
    assert np.allclose(band.patch.get_xy()[:6, 1], [-1, -2, -3, 3, 2, 1])   # (closed: + first point)
    lines.set([([0, 1], [5, 6]), ([0, 1], [7, 8])])
    assert len(lines.data()) == 2 and np.allclose(lines.data()[1][1], [7, 8])
    lines.set([([0, 1], [1, 1])])
    assert len(lines.data()) == 1
    assert len(ax.get_children()) == n_artists            # nothing added
    assert ax.get_legend_handles_labels()[1] == ["l"]


def test_live_responses_and_bars(taps):
    from cslqr_lib.plotting.live import LiveBars, LiveResponses, finite_range
    fig, (ax1, ax2) = plt.subplots(1, 2)
    r = LiveResponses(ax1, 2, 1)
    r.set(*taps, title="J = 1")
    assert np.allclose(r.lines[5].get_ydata(), taps[1][:, 0, 1]) and r.title.get_text() == "J = 1"
    lo, hi = ax1.get_ylim()
    assert lo <= min(taps[0].min(), taps[1].min()) and hi >= max(taps[0].max(), taps[1].max())
    bars = LiveBars(ax2, ["a", "b", "c"], ["C0", "C3", "C3"])
    bars.set([0.1, np.inf, 2.0], [True, False, False])
    h = bars.heights()
    assert h[0] == 0.1 and np.isnan(h[1]) and h[2] == 2.0
    assert bars.bars[2].get_hatch() == "//" and bars.bars[0].get_hatch() is None
    assert finite_range([np.nan, 1.0, 3.0], pad=0.5) == (0.0, 4.0)
    assert finite_range([np.inf]) is None
    assert finite_range([0.0, 1e-3, 1e-1], log=True, pad=0.0) == (1e-3, 1e-1)


@pytest.mark.parametrize("module", ["plotting.live", "plotting.responses", "notebook.widgets", "notebook.memo",
                                    "notebook.response_widget", "notebook.robust_widget",
                                    "notebook.fir_widget", "notebook.bounds_widget",
                                    "notebook.learning_widget", "notebook.parametrisation",
                                    "notebook.tightening", "notebook.fir_reduction",
                                    "notebook.suboptimality_report", "notebook.estimation_report",
                                    "notebook.sample_complexity"])
def test_public_functions_document_parameters(module):
    import importlib
    import inspect
    mod = importlib.import_module(f"cslqr_lib.{module}")
    for name, obj in vars(mod).items():
        if name.startswith("_") or not callable(obj) or getattr(obj, "__module__", None) != mod.__name__:
            continue
        doc = inspect.getdoc(obj) or ""
        assert doc, f"{module}.{name} has no docstring"
        target = obj.__init__ if inspect.isclass(obj) and "__init__" in vars(obj) else obj
        params = inspect.signature(target).parameters
        missing = [p for p in params if p not in ("self", "cls") and not p.startswith("_")
                   and p not in doc + (inspect.getdoc(target) or "")]
        assert not missing, f"{module}.{name}: parameters not documented: {missing}"


def test_sticky_ceil_keeps_a_limit_while_it_covers_the_data_within_the_ladder_step():
    """Every answer covers the data and stays below the ladder's largest step ratio times them
    (2.5 on 1-2-5, 4/3 on the fine ladder); a current limit in that range is kept."""
    from cslqr_lib.plotting.limits import COARSE, LADDER, nice_ceil, sticky_ceil
    for ladder, r in ((COARSE, 2.5), (LADDER, 4 / 3)):
        for x in np.geomspace(0.013, 77.0, 400):
            for current in (None, nice_ceil(x, ladder), 2 * x, 0.9 * x, 3 * x):
                top = sticky_ceil(x, current, ladder)
                assert x * (1 - 1e-12) <= top < r * x * (1 + 1e-12)
                if current is not None and x <= current < r * x:
                    assert top == current
    assert sticky_ceil(0.9, 2.0, COARSE) == 2.0 and sticky_ceil(0.7, 2.0, COARSE) == 1.0
