"""The one "new axes when ``ax`` is None" rule of every ``plot_*(..., ax=None) -> (fig, ax)``:
each plotting module calls :func:`figure_axes` with its own default size (no per-module wrapper)."""
import matplotlib.pyplot as plt
import numpy as np


def figure_axes(ax, count=1, figsize=(5, 3.5)):
    """``(fig, ax)``: the figure of the given axes, or a new figure with ``count`` axes in a row.

    Parameters
    ----------
    ax : matplotlib.axes.Axes, sequence of Axes, or None
        Where to draw; ``None`` makes a new figure.
    count : int
        Axes of a new figure.
    figsize : tuple of float
        Size of a new figure (inches).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes or numpy.ndarray of Axes
    """
    if ax is None:
        return plt.subplots(1, count, figsize=figsize)
    first = ax[0] if isinstance(ax, (list, tuple, np.ndarray)) else ax
    return first.figure, ax
