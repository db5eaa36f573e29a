"""Shared drawing helpers: constraint lines, the settings caption, saving."""
import csv
import re

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle


def new_figure(ncols=1, figsize=(9.5, 4.0)):
    """A figure with ``ncols`` axes in one row (constrained layout).

    Parameters
    ----------
    ncols : int
        Number of axes.
    figsize : tuple of 2 floats
        Size in inches.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : matplotlib.axes.Axes or array of Axes
    """
    fig, axes = plt.subplots(1, ncols, figsize=figsize, layout="constrained")
    return fig, axes


# Average width of a character of the caption's font, in ems (DejaVu Sans, the default).
EM_PER_CHAR = 0.55


def shown_length(word):
    """How many characters ``word`` shows once drawn, roughly: a mathtext command such as
    ``\\infty`` or ``\\leq`` shows one, ``$``, braces, ``_`` and ``^`` none.

    Parameters
    ----------
    word : str
        Plain text, mathtext (``$...$``) or both.

    Returns
    -------
    int
    """
    return len(re.sub(r"\\[A-Za-z]+", "x", re.sub(r"[${}_^]", "", word)))


def words(text):
    """The words of ``text``: runs between spaces, where a formula ``$...$`` with spaces
    inside counts as part of one word.

    Parameters
    ----------
    text : str

    Returns
    -------
    list of str
    """
    return re.findall(r"(?:\$[^$]*\$|\S)+", text)


def wrap(text, width):
    """``text`` broken into lines of at most about ``width`` shown characters, at spaces
    outside ``$...$`` (a formula stays on one line).

    Matplotlib's own ``wrap=True`` measures every growing prefix of a line, parsing each
    prefix's mathtext afresh: about 1 s per caption. Counting characters costs nothing.

    Parameters
    ----------
    text : str
        One paragraph.
    width : int
        Shown characters per line (:func:`shown_length`).

    Returns
    -------
    str
        The lines joined by newlines.
    """
    lines, line = [], []
    for word in words(text):
        if line and shown_length(" ".join(line + [word])) > width:
            lines.append(" ".join(line))
            line = []
        line.append(word)
    return "\n".join(lines + [" ".join(line)])


def caption(fig, text, fontsize=8):
    """The settings under the axes, centred, wrapped to the figure's width.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    text : str
        The caption.
    fontsize : float
        In points.
    """
    width = int(fig.get_figwidth() * 72 / (fontsize * EM_PER_CHAR))
    fig.text(0.5, -0.01, wrap(text, width), ha="center", va="top", fontsize=fontsize)


def box(ax, radius, label=None, **kw):
    """Draw the square ``{|x|_inf <= radius}`` in a phase-plane axis.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axis.
    radius : float
        Half-width of the square.
    label : str or None
        Legend label.
    **kw
        Rectangle properties (default black, unfilled).
    """
    style = dict(fill=False, color="k", lw=1.2)
    style.update(kw)
    ax.add_patch(Rectangle((-radius, -radius), 2 * radius, 2 * radius, label=label, **style))


def hlines(ax, values, label=None, **kw):
    """Horizontal lines at ``values`` (dashed black by default), one legend entry.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axis.
    values : sequence of float
        Heights.
    label : str or None
        Legend label (on the first line only).
    **kw
        Line properties.
    """
    style = dict(color="k", lw=1.0, ls="--")
    style.update(kw)
    for i, v in enumerate(values):
        ax.axhline(v, label=label if i == 0 else None, **style)


def save_png(fig, path):
    """Save ``fig`` as a PNG (150 dpi, tight) and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or pathlib.Path
        Target file.
    """
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)


def write_csv(path, columns, rows):
    """``rows`` to ``path`` with a header line.

    Parameters
    ----------
    path : str or pathlib.Path
        Target file.
    columns : sequence of str
        Header.
    rows : array_like, shape (N, len(columns))
        Values (floats written with 10 significant digits).
    """
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in np.asarray(rows):
            w.writerow([f"{v:.10g}" if isinstance(v, (float, np.floating)) else v for v in r])
