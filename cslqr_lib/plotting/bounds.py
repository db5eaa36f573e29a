"""Plots for the bounds, estimation and additive-reduction notebooks (04, 05, 07).

Each ``plot_*(..., ax=None)`` draws on ``ax`` (a new figure if None) and
returns ``(fig, ax)``; the numbers come from :mod:`cslqr_lib.suboptimality`,
:mod:`cslqr_lib.estimation`, :mod:`cslqr_lib.bounds` and :mod:`cslqr_lib.additive`.
"""
import math

import matplotlib.pyplot as plt
import numpy as np
from .axes import LEGEND_PT, TEXT_PT, figure_axes, panel_grid


def _applies_line(ax, x, y, applies, **kw):
    """Solid where the result applies, dotted where only the formula is shown."""
    x, y, applies = np.asarray(x), np.asarray(y, dtype=float), np.asarray(applies, dtype=bool)
    label = kw.pop("label", None)
    ax.plot(x, np.where(applies, y, np.nan), "-", label=label, **kw)
    ax.plot(x, y, ":", alpha=0.7, **kw)


def plot_suboptimality(sweeps, ax=None, lqr=True):
    """Actual suboptimality (median over estimates, bar from min to max) against eps for each
    FIR length, with Theorem 4.1's right-hand side (printed and zeta forms).

    Parameters
    ----------
    sweeps : dict
        ``L -> list of EpsEvaluation`` (from ``Experiment.sweep``).
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    lqr : bool
        Measure against the LQR lower bound on ``J_star`` (conservative) instead of ``J_star(L_gap)``.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax)
    first = next(iter(sweeps.values()))
    eps = [ev.eps for ev in first]
    _applies_line(ax, eps, [ev.thm41.terms["formula"] for ev in first],
                  [ev.thm41.applies for ev in first], color="C3", label="Thm 4.1 (printed)")
    _applies_line(ax, eps, [ev.thm41_zeta.terms["formula"] for ev in first],
                  [ev.thm41_zeta.applies for ev in first], color="C1", label=r"Thm 4.1 ($\zeta_2$ form)")
    for i, (L, evs) in enumerate(sweeps.items()):
        e, med, lo, hi = [], [], [], []
        for ev in evs:
            s = ev.subopt(lqr)
            s = s[np.isfinite(s)]
            if s.size:
                e.append(ev.eps)
                med.append(np.median(s))
                lo.append(s.min())
                hi.append(s.max())
        med, lo, hi = map(np.asarray, (med, lo, hi))
        ax.errorbar(e, med, yerr=[med - lo, hi - med], fmt="o-", color=("C0", "C2", "C4", "C5")[i % 4],
                    ms=4, capsize=2, label=f"actual, L = {L}")
    ax.set(xscale="log", yscale="log", xlabel=r"$\epsilon$ (all four budgets)",
           ylabel="relative suboptimality")
    ax.legend(fontsize=LEGEND_PT)
    ax.set_title("solid: hypotheses hold; dotted: formula only", fontsize=TEXT_PT)
    return fig, ax


def plot_outcome_bars(evaluation, ax=None):
    """The numbers at one eps: actual suboptimality of each estimate and the right-hand sides
    (hatched bars: the result's hypotheses fail there, the formula is shown anyway).

    Parameters
    ----------
    evaluation : EpsEvaluation
        One ``eps`` (from ``Experiment.evaluate``).
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax)
    names, vals, ok = [], [], []
    for i, o in enumerate(evaluation.outcomes):
        names.append(f"actual #{i + 1}")
        vals.append(o.subopt_lqr)
        ok.append(o.feasible)
    for name, b in (("Thm 4.1", evaluation.thm41), ("Thm 4.1 zeta", evaluation.thm41_zeta)):
        names.append(name)
        vals.append(b.terms["formula"])
        ok.append(b.applies)
    o = evaluation.outcomes[0]
    for key, label in (("sound", "Thm A.5"), ("sound_direct", "A.5 direct tail")):
        if key in o.thm_a5:
            names.append(label)
            vals.append(o.thm_a5[key].terms["formula"])
            ok.append(o.thm_a5[key].applies)
    vals = np.array([v if math.isfinite(v) else np.nan for v in vals])
    colors = ["C0" if n.startswith("actual") else "C3" for n in names]
    bars = ax.bar(range(len(vals)), np.nan_to_num(vals, nan=0.0), color=colors)
    for bar, good in zip(bars, ok):
        if not good:
            bar.set_hatch("//")
            bar.set_alpha(0.45)
    ax.set_xticks(range(len(vals)), names, rotation=30, ha="right", fontsize=LEGEND_PT)
    ax.set(yscale="log", ylabel="relative suboptimality")
    return fig, ax


def plot_estimation(result, ax=None, bound=None, label=None, color="C0"):
    """Median and quartiles of the least-squares error against T, with a ``T^-1/2`` guide through
    the first median and optionally a Theorem 5.1 curve ``bound`` (array over ``result.Ts``).

    Parameters
    ----------
    result : EstimationResult
        Errors of (5.2) per trial and ``T``.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    bound : array_like or None
        Theorem 5.1's right-hand side over ``result.Ts``.
    label : str or None
        Legend text of the median.
    color : colour
        Colour of the median and quartiles.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax)
    q25, med, q75 = result.quartiles()
    Ts = result.Ts
    ax.fill_between(Ts, q25, q75, color=color, alpha=0.25)
    ax.plot(Ts, med, "o-", color=color, ms=3,
            label=label or rf"median, $\sigma_\eta$={result.sigma_eta:g} (slope {result.slope():.2f})")
    ax.plot(Ts, med[0] * np.sqrt(Ts[0] / Ts), "k--", lw=0.8, label=r"$T^{-1/2}$")
    if bound is not None:
        ax.plot(Ts, bound, "-", color="C3", lw=1, label="Thm 5.1 (constant 1)")
    ax.set(xscale="log", yscale="log", xlabel="T",
           ylabel=r"$\max(\|\hat A - A_\star\|_2, \|\hat B - B_\star\|_2)$")
    ax.legend(fontsize=LEGEND_PT)
    return fig, ax


def plot_ratio_scaling(ratios, medians, ax=None, labels=None):
    """Median error against ``sigma_w / sigma_eta`` for one or more controllers (dict or list),
    with a slope-1 guide (Theorem 5.1's ``sigma_w / sigma_eta`` factor).

    Parameters
    ----------
    ratios : array_like, shape (m,)
        Values of ``sigma_w / sigma_eta``.
    medians : dict or list
        Controller name -> median errors over ``ratios`` (or a list of such arrays).
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    labels : list of str or None
        Names when ``medians`` is a list.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax)
    ratios = np.asarray(ratios, dtype=float)
    items = medians.items() if isinstance(medians, dict) else enumerate(medians)
    for i, (name, m) in enumerate(items):
        m = np.asarray(m, dtype=float)
        ax.plot(ratios, m, "o-", ms=4, color=f"C{i}", label=str(name))
    ref = np.asarray(list(medians.values())[0] if isinstance(medians, dict) else medians[0])
    k = int(np.argmin(np.abs(ratios - 1.0)))
    ax.plot(ratios, ref[k] * ratios / ratios[k], "k--", lw=0.8, label=r"$\propto \sigma_w/\sigma_\eta$")
    ax.axvline(1.0, color="0.6", lw=0.8)
    ax.set(xscale="log", yscale="log", xlabel=r"$\sigma_w / \sigma_\eta$", ylabel="median error")
    ax.legend(fontsize=LEGEND_PT)
    return fig, ax


def plot_learning_trajectories(x, r_x, ax=None, max_lines=30):
    """Phase portraits of learning trajectories ``x`` (N, T + 1, 2) inside the box ``|x|_inf <= r_x``.

    Parameters
    ----------
    x : numpy.ndarray, shape (N, T + 1, 2)
        States of the trajectories.
    r_x : float
        Radius of the state box.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    max_lines : int
        Trajectories drawn.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax)
    for traj in np.asarray(x)[:max_lines]:
        ax.plot(traj[:, 0], traj[:, 1], lw=0.5, alpha=0.6)
    ax.plot([-r_x, r_x, r_x, -r_x, -r_x], [-r_x, -r_x, r_x, r_x, -r_x], "k-", lw=1.2,
            label="state constraint")
    ax.set(xlabel="position", ylabel="velocity", aspect="equal")
    ax.legend(fontsize=LEGEND_PT, loc="upper right")
    return fig, ax


def plot_constraint_use(x, u, r_x, r_u, ax=None, worst=None, max_lines=20):
    """How much of the box constraints trajectories use: ``max_i |x_k,i| / r_x`` and
    ``|u_k|_inf / r_u`` against ``k``, with the exact worst cases ``worst = (state, input)``
    (:func:`cslqr_lib.estimation.worst_case_peaks`) as dashed lines and the limit 1.

    Parameters
    ----------
    x : numpy.ndarray, shape (N, T + 1, n)
        States of the trajectories.
    u : numpy.ndarray, shape (N, T, d)
        Their inputs.
    r_x, r_u : float
        Radii of the state and input boxes.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    worst : tuple of 2 floats or None
        ``(state_ratio, input_ratio)`` of the exact worst case.
    max_lines : int
        Trajectories drawn.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax)
    x, u = np.asarray(x), np.asarray(u)
    for i in range(min(max_lines, x.shape[0])):
        ax.plot(np.abs(x[i]).max(axis=1) / r_x, color="C0", lw=0.4, alpha=0.5)
        ax.plot(np.abs(u[i]).max(axis=1) / r_u, color="C1", lw=0.4, alpha=0.5)
    ax.plot([], [], color="C0", label=r"state $\|x_k\|_\infty / r_x$")
    ax.plot([], [], color="C1", label=r"input $\|u_k\|_\infty / r_u$")
    if worst is not None:
        ax.axhline(worst[0], color="C0", ls="--", lw=1, label="worst case, state")
        ax.axhline(worst[1], color="C1", ls="--", lw=1, label="worst case, input")
    ax.axhline(1.0, color="k", lw=1.2, label="constraint")
    ax.set(xlabel="k", ylabel="fraction of the constraint", ylim=(0, 1.1))
    ax.legend(fontsize=LEGEND_PT, loc="upper right")
    return fig, ax


def plot_small_ball(a, probabilities, bound, ax=None, exact=None, label="Monte Carlo"):
    """``P(|a + X| >= sqrt(theta E X^2))`` against the shift ``a`` with Proposition C.1's bound.

    Parameters
    ----------
    a : array_like, shape (m,)
        The shifts.
    probabilities : array_like, shape (m,)
        Estimates at ``a``.
    bound : float
        Proposition C.1's value.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    exact : array_like, shape (m,), or None
        Exact probabilities at ``a``.
    label : str
        Legend text of the estimates.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax)
    ax.plot(a, probabilities, "o", ms=3, label=label)
    if exact is not None:
        ax.plot(a, exact, "-", lw=1, label="exact (uniform)")
    ax.axhline(bound, color="C3", lw=1.2, label="Prop. C.1 bound")
    ax.set(xlabel="shift a", ylabel="probability", ylim=(0, 1.05))
    ax.legend(fontsize=LEGEND_PT)
    return fig, ax


MAP_CLASSES = ("neither", "sls", "additive", "tie")
_MAP_COLORS = {"neither": "0.85", "sls": "C0", "additive": "C1", "tie": "C2"}


def classify(comparison):
    """Map cell label of a comparison of the two reductions (Proposition B.2).

    Parameters
    ----------
    comparison : Comparison
        From :func:`cslqr_lib.sls.additive.compare_reductions`.

    Returns
    -------
    str
        ``"neither"``, ``"sls"`` (only or cheaper), ``"additive"`` (only or cheaper) or ``"tie"``.
    """
    return comparison.winner


def plot_reduction_map(grid, r_x_values, x0_norms, ax=None):
    """Which reduction is feasible / cheaper on the grid of :func:`cslqr_lib.additive.reduction_map`
    (rows ``x0_norms``, columns ``r_x_values``); cells with the switch condition of Proposition B.2
    favouring the additive reduction get an "A", the SLS one an "S"; a cell whose ``x0`` lies
    outside the box (``None`` in ``grid``) stays white. The legend explains every mark.

    Parameters
    ----------
    grid : list of lists of Comparison or None
        Rows over ``x0_norms``, columns over ``r_x_values``.
    r_x_values : sequence of float
        State box radii (columns).
    x0_norms : sequence of float
        ``||x0||_inf`` (rows).
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax, figsize=(6, 4))
    nx, ny = len(r_x_values), len(x0_norms)
    for i in range(ny):
        for j in range(nx):
            c = grid[i][j]
            if c is None:
                continue
            cls = classify(c)
            ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, color=_MAP_COLORS[cls]))
            ax.text(j, i, "A" if c.switch.additive_preferred else "S", ha="center", va="center",
                    fontsize=TEXT_PT, color="k")
    for cls in MAP_CLASSES:
        ax.add_patch(plt.Rectangle((0, 0), 0, 0, color=_MAP_COLORS[cls],
                                   label={"neither": "neither feasible", "sls": "SLS only / cheaper",
                                          "additive": "additive only / cheaper",
                                          "tie": "both, same cost"}[cls]))
    if any(c is None for row in grid for c in row):
        ax.add_patch(plt.Rectangle((0, 0), 0, 0, facecolor="white", edgecolor="0.6",
                                   label="white: $x_0$ outside the box (no problem)"))
    ax.plot([], [], linestyle="none", marker="$A$", color="k",
            label="letter: Prop. B.2's verdict\n(A additive, S system response)")
    ax.set_xlim(-0.5, nx - 0.5)
    ax.set_ylim(-0.5, ny - 0.5)
    ax.set_xticks(range(nx), [f"{r:g}" for r in r_x_values])
    ax.set_yticks(range(ny), [f"{v:g}" for v in x0_norms])
    ax.set(xlabel=r"state box radius $r_x$", ylabel=r"$\|x_0\|_\infty$")
    ax.legend(fontsize=LEGEND_PT, loc="upper left", bbox_to_anchor=(1.01, 1))
    return fig, ax


def plot_small_ball_panels(c1, row_height=3.2):
    """One panel per ``theta`` of a :class:`cslqr_lib.notebook.sample_complexity.SmallBallC1`:
    Monte Carlo and exact probabilities against the shift with Proposition C.1's bound, in the
    book's layout (:func:`cslqr_lib.plotting.axes.panel_grid`: two panels a row, an odd last one
    across the last row; the same probability axis, 0 to 1.05, on every panel).

    Parameters
    ----------
    c1 : SmallBallC1
        From :func:`cslqr_lib.notebook.sample_complexity.small_ball_c1`.
    row_height : float
        Height of one row of panels (inches).

    Returns
    -------
    (Figure, list of Axes)
    """
    fig, axes = panel_grid(len(c1.panels), row_height=row_height)
    for ax, (theta, (bound, mc, exact)) in zip(axes, c1.panels.items()):
        plot_small_ball(c1.shifts, mc, bound, ax=ax, exact=exact)
        ax.set_title(f"theta = {theta:g}: bound {bound:.3f}, min exact {exact.min():.3f}", fontsize=TEXT_PT)
    return fig, axes
