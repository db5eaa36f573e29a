"""Figure 1a: safe learning trajectories (``sigma_eta = 0.5``) from several initial
conditions, robust to coarse initial estimates, with the horizon-20 warm start.

The paper's ``eps_inf = 0.1`` is infeasible for (3.6) (the smallest achievable L1
term is >= 1 for both bounds, :mod:`cslqr_lib.figures.design`); the panel is drawn at
the largest feasible ``eps`` and says so. Starts with ``||x0||_inf <= r_T`` use the
learning controller directly; larger ones are first brought into the box of radius
``r_T`` by :func:`cslqr_lib.sls.warmstart.warm_start` (sound hand-over: see that module).
"""
from dataclasses import dataclass, field

import numpy as np

import cslqr_lib as cl

from ..sls import warmstart as ws
from ..model import section6
from . import style
from . import trajplot
from .design import DesignSettings, learning_design
from ..runtime.sweep import sweep

X0_PAPER = ((-6.0, 0.0), (5.0, -3.0), (-3.0, 5.0), (4.0, 4.0), (0.4, -0.3))
X0_FAST = ((-6.0, 0.0), (4.0, 4.0), (0.4, -0.3))


@dataclass(frozen=True)
class Settings:
    """Settings of Figure 1a.

    Attributes
    ----------
    design : DesignSettings
        The learning design.
    x0s : tuple of tuple
        Initial conditions.
    H : int
        Warm-start horizon (Section 6: 20).
    T_learn : int
        Steps after the hand-over.
    seed : int
        Seed of the noise.
    """
    design: DesignSettings = field(default_factory=DesignSettings)
    x0s: tuple = X0_PAPER
    H: int = 20                 # warm-start horizon (Section 6)
    T_learn: int = 80           # steps after the hand-over
    seed: int = 1               # noise

    @classmethod
    def for_mode(cls, fast):
        """The settings of fast mode (``fast=True``) or paper scale.

        Parameters
        ----------
        fast : bool
            Fast mode.

        Returns
        -------
        Settings
        """
        return cls(x0s=X0_FAST, T_learn=40) if fast else cls()


def trajectory(x0, d, s, index):
    """Simulate one start on the true system (the task of the sweep).

    Parameters
    ----------
    x0 : array_like, shape (2,)
        Initial condition.
    d : dict
        The design dict (:func:`cslqr_lib.figures.design.learning_design`).
    s : Settings
        The panel's settings.
    index : int
        Index of the start (seeds its noise).

    Returns
    -------
    x : numpy.ndarray, shape (T + 1, 2)
        States.
    u : numpy.ndarray, shape (T, 1)
        Inputs.
    switch : int
        The hand-over step (0 without warm start).
    x_bound : numpy.ndarray
        The warm start's certified bounds on ``||x_t||_inf`` (empty without).
    """
    est = cl.LinearSystem(d["A_hat"], d["B_hat"])
    unc = section6.uncertainty(float(d["eps_fig"]))
    learn = cl.SLSController(d["phi_x"], d["phi_u"])
    sigma_eta, r_T = s.design.sigma_eta, float(d["r_T"])
    x0 = np.asarray(x0, dtype=float)
    if np.max(np.abs(x0)) <= r_T:
        K, switch, x_bound = learn, 0, np.zeros(0)
    else:
        warm = ws.warm_start(section6.problem(est, x0), unc, s.H, terminal_radius=r_T)
        K, switch, x_bound = ws.SwitchedController(warm.controller(), learn), s.H, warm.x_bound
    T = switch + s.T_learn
    rng = np.random.default_rng([s.seed, index])
    w = section6.uniform_noise(rng, T, 2, section6.SIGMA_W)
    eta = section6.uniform_noise(rng, T, 1, sigma_eta)
    eta[:switch] = 0.0                       # no excitation during the warm start
    traj = cl.simulate(section6.true_system(), K, x0, w, eta)
    return traj.x, traj.u, switch, x_bound


def compute(s):
    """Simulate every start (a sweep) and collect the panel's data.

    Parameters
    ----------
    s : Settings
        The panel's settings.

    Returns
    -------
    dict
        ``x`` (N, T, 2) and ``u`` (N, T - 1, 1), NaN-padded after ``steps``; ``switch``,
        ``warm_x_bound``, ``x0`` and the design's numbers (``eps_fig``, ``eps_max_*``,
        ``tau_min_*``, ``verdict_*``, ``r_T``, ``tau``, ``gamma``), ``eps_paper``,
        ``sigma_eta``, ``H``.
    """
    d, _ = learning_design(s.design)
    outs = sweep(trajectory, [(x0, d, s, i) for i, x0 in enumerate(s.x0s)], desc="fig1a starts",
                 checkpoint="fig1a")
    T = max(o[0].shape[0] for o in outs)
    n = len(outs)
    x = np.full((n, T, 2), np.nan)       # NaN pads runs without warm start (explicit, see `steps`)
    u = np.full((n, T - 1, 1), np.nan)
    xb = np.full((n, s.H + 1), np.nan)
    for i, (xi, ui, sw, b) in enumerate(outs):
        x[i, :len(xi)], u[i, :len(ui)] = xi, ui
        xb[i, :len(b)] = b
    return dict(x=x, u=u, steps=np.array([len(o[1]) for o in outs]),
                switch=np.array([o[2] for o in outs]), warm_x_bound=xb,
                x0=np.array(s.x0s), **{k: d[k] for k in (
                    "eps_fig", "eps_max_sound", "eps_max_printed", "tau_min_sound",
                    "tau_min_printed", "tau_min_true_sound", "tau_min_true_printed",
                    "verdict_sound", "verdict_printed", "r_T", "tau", "gamma")},
                eps_paper=s.design.eps_paper, sigma_eta=s.design.sigma_eta, H=s.H)


def plot(data, axes=None):
    """Figure 1a (phase plane, zoom after the hand-over, inputs).

    With the statement that the paper's setting is infeasible.

    Parameters
    ----------
    data : dict
        From :func:`compute`.
    axes : sequence of 3 matplotlib.axes.Axes or None
        Where to draw (a new figure when ``None``).

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : sequence of matplotlib.axes.Axes
    """
    if axes is None:
        fig, axes = style.new_figure(3, figsize=(15, 4.9))
    fig = axes[0].figure
    trajplot.plot_phase(axes[0], data)
    trajplot.plot_zoom(axes[1], data)
    trajplot.plot_inputs(axes[2], data)
    eps = float(data["eps_fig"])
    fig.suptitle(
        rf"Fig. 1a: safe learning, $\sigma_\eta={float(data['sigma_eta']):g}$, "
        rf"$\varepsilon_\infty={eps:g}$ = the largest feasible $\varepsilon$ "
        rf"({float(data['eps_max_sound']):.5f}, sound bound; printed bound: "
        rf"{float(data['eps_max_printed']):.5f}), rounded down" "\n"
        rf"The paper's $\varepsilon_\infty=0.1$ is infeasible for (3.6): smallest achievable "
        rf"$\tau$ = {float(data['tau_min_true_sound']):.3f} (sound) / "
        rf"{float(data['tau_min_true_printed']):.3f} (printed) on the true system, "
        rf"{float(data['tau_min_sound']):.3f} / {float(data['tau_min_printed']):.3f} on our estimate "
        rf"(needs $<1$); synthesis: {_short(data)} for both bounds", fontsize=9)
    style.caption(fig, section6.CAPTION + r"; estimate on the $\varepsilon$ budget boundary "
                  r"(seed 0); uniform noise; learning controller designed at $x_0=0$, "
                  r"warm start (horizon 20) for $|x_0|_\infty>r_T$")
    return fig, axes


def _short(data):
    v = {str(data[f"verdict_{b}"]) for b in ("sound", "printed")}
    return "infeasible" if all(x.startswith("infeasible") for x in v) else "/".join(sorted(v))


def table(data):
    """The panel's CSV table (:func:`cslqr_lib.figures.trajplot.table`).

    Parameters
    ----------
    data : dict
        From :func:`compute`.

    Returns
    -------
    columns : list of str
    rows : list of tuple
    """
    return trajplot.table(data)
