"""Plots of system responses and what they imply: response taps, worst-case tubes against
their boxes, trajectories and phase portraits, the tau-gamma landscape, feasibility curves and
cost against L (notebooks 00-03 and 07). Each ``plot_*(..., ax=None)`` draws
on ``ax`` (a new figure when ``None``) and returns ``(fig, ax)``; none of them
computes anything beyond what it is given (python-control's split between
``*_response`` and ``*_plot``). The widgets' updatable artists are in
:mod:`cslqr_lib.plotting.live`."""
import numpy as np

from ..analysis.tube import box_rows
from .axes import figure_axes


FIGSIZE = (5, 3.2)      # a new figure of one panel


def plot_responses(phi_x, phi_u, ax=None, title=None):
    """Entries of the system responses ``Phi_x(t)`` (solid) and ``Phi_u(t)`` (dashed)
    against ``t = 1..L`` (eq. 1.2).

    Parameters
    ----------
    phi_x : numpy.ndarray, shape (L, n, n)
        State response taps, index 0 holding ``Phi_x(1)``.
    phi_u : numpy.ndarray, shape (L, d, n)
        Input response taps.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    title : str or None
        Axis title.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax, figsize=FIGSIZE)
    phi_x, phi_u = np.asarray(phi_x), np.asarray(phi_u)
    t = np.arange(1, phi_x.shape[0] + 1)
    for i in range(phi_x.shape[1]):
        for j in range(phi_x.shape[2]):
            ax.plot(t, phi_x[:, i, j], "-o", ms=2.5, lw=1.2, label=rf"$\Phi_x(t)_{{{i + 1}{j + 1}}}$")
    for i in range(phi_u.shape[1]):
        for j in range(phi_u.shape[2]):
            ax.plot(t, phi_u[:, i, j], "--s", ms=2.5, lw=1.2, label=rf"$\Phi_u(t)_{{{i + 1}{j + 1}}}$")
    ax.axhline(0, color="0.7", lw=0.6)
    ax.set_xlabel("t")
    ax.set_ylabel("response entry")
    ax.legend(fontsize=7, ncol=2)
    if title:
        ax.set_title(title)
    return fig, ax


def plot_tube(tube, coordinate, polytope=None, ax=None, label="worst case", color="C0",
              alpha=0.25, name="x"):
    """One coordinate's worst-case tube ``[min_w x_k(i), max_w x_k(i)]`` (Proposition 2.1)
    against the box.

    Parameters
    ----------
    tube : Tube
        From :func:`cslqr_lib.analysis.tube.worst_case_tube` with ``F = I`` (rows are coordinates).
    coordinate : int
        Which row of ``tube.F`` to draw.
    polytope : Polytope or None
        A box whose ``+-e_i`` rows give the constraint lines.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    label : str
        Legend label of the band.
    color : colour
        Band colour.
    alpha : float
        Band opacity.
    name : str
        ``"x"`` or ``"u"``, for the axis label.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax, figsize=FIGSIZE)
    i = int(coordinate)
    ax.fill_between(tube.k, tube.lower[:, i], tube.upper[:, i], color=color, alpha=alpha,
                    step=None, label=label)
    ax.plot(tube.k, tube.upper[:, i], color=color, lw=1)
    ax.plot(tube.k, tube.lower[:, i], color=color, lw=1)
    if polytope is not None:
        _constraint_lines(ax, polytope, i)
    ax.set_xlabel("k")
    ax.set_ylabel(f"${name}_{{k,{i + 1}}}$" if name == "x" else f"${name}_k$")
    return fig, ax


def _constraint_lines(ax, polytope, i, horizontal=True):
    plus, minus = box_rows(polytope.F)[i]
    draw = ax.axhline if horizontal else ax.axvline
    if plus is not None:
        draw(polytope.b[plus], color="k", ls="--", lw=1)
    if minus is not None:
        draw(-polytope.b[minus], color="k", ls="--", lw=1)


def plot_trajectories(trajectories, coordinate=0, signal="x", polytope=None, ax=None,
                      color="C1", alpha=0.6, label=None):
    """Time series of one coordinate of ``x`` or ``u`` for several trajectories,
    with the constraint lines of ``polytope`` (a box) dashed.

    Parameters
    ----------
    trajectories : list of Trajectory
        From :func:`cslqr_lib.simulate`.
    coordinate : int
        Which coordinate of the signal.
    signal : str
        ``"x"`` or ``"u"``.
    polytope : Polytope or None
        A box whose bounds on that coordinate are drawn.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    color : colour
        Line colour.
    alpha : float
        Line opacity.
    label : str or None
        Legend label (first line only).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax, figsize=FIGSIZE)
    for n_, tr in enumerate(trajectories):
        y = (tr.x if signal == "x" else tr.u)[:, coordinate]
        ax.plot(np.arange(y.size), y, color=color, alpha=alpha, lw=0.9,
                label=label if n_ == 0 else None)
    if polytope is not None:
        _constraint_lines(ax, polytope, coordinate)
    ax.set_xlabel("k")
    ax.set_ylabel(f"${signal}_{{k,{coordinate + 1}}}$")
    return fig, ax


def plot_phase(trajectories, X=None, ax=None, color="C1", alpha=0.6, label=None):
    """Phase portrait ``x_{k,2}`` against ``x_{k,1}`` of several trajectories and the box ``X``.

    Parameters
    ----------
    trajectories : list of Trajectory
        From :func:`cslqr_lib.simulate` (two states).
    X : Polytope or None
        The state box (dashed).
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    color : colour
        Line colour.
    alpha : float
        Line opacity.
    label : str or None
        Legend label (first trajectory only).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax, figsize=FIGSIZE)
    for n_, tr in enumerate(trajectories):
        ax.plot(tr.x[:, 0], tr.x[:, 1], color=color, alpha=alpha, lw=0.9,
                label=label if n_ == 0 else None)
        ax.plot(tr.x[0, 0], tr.x[0, 1], "k.", ms=4)
    if X is not None:
        _constraint_lines(ax, X, 0, horizontal=False)
        _constraint_lines(ax, X, 1, horizontal=True)
    ax.set_xlabel("$x_1$")
    ax.set_ylabel("$x_2$")
    return fig, ax


def plot_landscape(land, ax=None, log=True):
    """The objective ``J/(1-gamma)`` of (3.6) over the ``(gamma, tau)`` grid of a
    :class:`cslqr_lib.theory.landscape.Landscape`: colour where feasible, grey where infeasible,
    the per-tau optimal gamma (homogenised solve) as a white line and the optimised
    point as a star.

    Parameters
    ----------
    land : Landscape
        From :func:`cslqr_lib.theory.landscape.landscape`.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    log : bool
        Colour by ``log10`` of the objective.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax, figsize=(5.5, 4))
    obj = np.where(land.status == "ok", land.objective, np.nan)
    Z = np.log10(obj) if log else obj
    ax.set_facecolor("0.85")
    mesh = ax.pcolormesh(land.gammas, land.taus, np.ma.masked_invalid(Z), shading="nearest",
                         cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=r"$\log_{10}\, J/(1-\gamma)$" if log else r"$J/(1-\gamma)$")
    ok = np.isfinite(land.profile_gamma)
    ax.plot(land.profile_gamma[ok], land.taus[ok], "w.-", lw=1, label=r"best $\gamma$ per $\tau$")
    g, t, _ = land.optimum
    ax.plot([g], [t], "r*", ms=12, label="optimised")
    ax.set_xlabel(r"$\gamma$")
    ax.set_ylabel(r"$\tau$")
    ax.legend(fontsize=7, loc="lower left")
    return fig, ax


def plot_curves(x, curves, ax=None, xlabel="", ylabel="", hline=None, logy=False, marker="o"):
    """Several named curves over the same ``x`` (e.g. smallest tau against eps, cost
    against L), with an optional horizontal reference line.

    Parameters
    ----------
    x : array_like
        Common abscissae.
    curves : dict
        Name -> values over ``x``.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    xlabel, ylabel : str
        Axis labels.
    hline : tuple of (float, str) or None
        A dashed reference line ``(value, label)``.
    logy : bool
        Logarithmic y axis.
    marker : str
        Marker of every curve.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax, figsize=FIGSIZE)
    for name, y in curves.items():
        ax.plot(x, y, marker=marker, ms=3, lw=1.2, label=name)
    if hline is not None:
        ax.axhline(hline[0], color="k", ls="--", lw=1, label=hline[1])
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    return fig, ax


def plot_robust_panel(robust, nominal, coordinate, random=(), worst=(), polytope=None, ax=None,
                      name="x", worst_label="worst-case w"):
    """One coordinate of Theorem 3.1's picture: the tightened tube ``G^tau`` (blue), the design's
    Proposition 2.1 tube (green), trajectories of true systems under random (orange) and
    worst-case (red) disturbances, the constraint lines, and y-limits fitted to the tube.
    (The updatable form is :class:`cslqr_lib.notebook.robust_widget.RobustTubeWidget`.)

    Parameters
    ----------
    robust, nominal : Tube
        Tightened and Proposition 2.1 tubes with ``F = I``.
    coordinate : int
        Which coordinate.
    random, worst : sequences of Trajectory
        True systems under random and worst-case disturbances.
    polytope : Polytope or None
        The box of that signal.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    name : str
        ``"x"`` or ``"u"``.
    worst_label : str
        Legend label of the worst-case trajectories.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax, figsize=FIGSIZE)
    i = int(coordinate)
    plot_tube(robust, i, polytope=polytope, ax=ax, label=r"tightened $G^\tau$", color="C0",
              alpha=0.15, name=name)
    plot_tube(nominal, i, ax=ax, label="Prop. 2.1 on the design", color="C2", alpha=0.35, name=name)
    if random:
        plot_trajectories(list(random), i, name, ax=ax, color="C1", alpha=0.7, label="random w")
    if worst:
        plot_trajectories(list(worst), i, name, ax=ax, color="C3", alpha=0.8, label=worst_label)
    top = 1.3 * float(np.abs(np.concatenate([robust.upper[:, i], robust.lower[:, i]])).max())
    ax.set_ylim(-top, top)
    if polytope is not None:
        plus, _ = box_rows(polytope.F)[i]
        if plus is not None:
            b = polytope.b[plus]
            ax.set_title(f"constraint |{name}_{i + 1}| <= {b:g}" + (" (off scale)" if b > top else ""),
                         fontsize=9)
    return fig, ax


def plot_gain_set(demo, ax=None):
    """The set ``{K : G(K) <= b}`` of a :class:`cslqr_lib.notebook.parametrisation.NonConvexityDemo`
    (green) over its grid of static gains ``K = [k1, k2]``, with the two gains (dots) and their
    midpoint (cross): the set is not convex (Section 2).

    Parameters
    ----------
    demo : NonConvexityDemo
        From :func:`cslqr_lib.notebook.parametrisation.nonconvexity_demo`.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = figure_axes(ax, figsize=(4.5, 3.6))
    inside = (demo.G <= demo.b).astype(float)
    ax.contourf(demo.k1, demo.k2, inside, levels=[-0.5, 0.5, 1.5], colors=["white", "C2"], alpha=0.5)
    ax.contour(demo.k1, demo.k2, demo.G, levels=[demo.b], colors="C2")
    for name, label, style in (("K1", "$K_1$", "ko"), ("K2", "$K_2$", "ko"), ("midpoint", "midpoint", "rx")):
        K = np.asarray(demo.gains[name])[0]
        ax.plot(*K, style, ms=7)
        ax.annotate(label, K, textcoords="offset points", xytext=(5, 5))
    ax.set_xlabel("$k_1$")
    ax.set_ylabel("$k_2$")
    ax.set_title(rf"$\{{K: G(K) \leq {demo.b:g}\}}$ (green) is not convex")
    return fig, ax


def plot_feasibility(curves, ax=None):
    """The smallest achievable L1 terms (printed and sound bound) and H-infinity term of (3.6)
    against ``eps`` (:class:`cslqr_lib.notebook.tightening.FeasibilityCurves`), the limit 1
    and the largest feasible ``eps`` of each family (dotted): feasibility needs every curve below 1
    (errata.md, erratum 1).

    Parameters
    ----------
    curves : FeasibilityCurves
        From :func:`cslqr_lib.notebook.tightening.feasibility_curves`.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = plot_curves(curves.eps, {"smallest tau, printed L1": curves.tau_printed,
                                       "smallest tau, sound L1": curves.tau_sound,
                                       "smallest gamma": curves.gamma},
                          ax=ax, xlabel="eps", ylabel="smallest achievable term",
                          hline=(1.0, "limit 1"))
    for v in curves.limits.values():
        ax.axvline(v, color="0.5", lw=0.6, ls=":")
    ax.set_title("Feasibility of (3.6) needs every curve below 1", fontsize=10)
    return fig, ax


def plot_cost_against_L(cost, ax=None, eps=None):
    """The exact nominal FIR cost ``J_L`` against ``L`` converging to ``J_star`` (dashed), and the
    robust objective ``J/(1-gamma)`` and cost ``J`` of (3.6) (:class:`cslqr_lib.notebook.fir_reduction.CostAgainstL`).

    Parameters
    ----------
    cost : CostAgainstL
        From :func:`cslqr_lib.notebook.fir_reduction.cost_against_L`.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).
    eps : float or None
        The robust problem's budget, for the legend.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    fig, ax = plot_curves(cost.Ls, {"exact FIR, nominal: $J_L$": cost.J_nominal}, ax=ax, xlabel="L",
                          ylabel="cost", hline=(cost.J_star, r"$J_\star = \sqrt{\mathrm{tr}\,P}$ (dlqr)"),
                          logy=True)
    at = "" if eps is None else rf", $\varepsilon = {eps:g}$"
    ax.plot(cost.Ls_robust, cost.objective, "s-", ms=3, label=rf"robust (3.6){at}: $J/(1-\gamma)$")
    ax.plot(cost.Ls_robust, [r.cost for r in cost.robust], "^-", ms=3,
            label=r"robust (3.6): $J$ on the estimate")
    ax.legend(fontsize=7)
    ax.set_xscale("log", base=2)
    return fig, ax
