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


# The book's page (docs/book_conventions.md): a figure at most 9 in wide at 100 dpi, at most two
# panels per row, text of at least 10 pt (legends 9 pt).
PAGE_WIDTH = 9.0
TEXT_PT = 10
LEGEND_PT = 9


def small_text(fig):
    """The texts of ``fig`` below the book's sizes: titles, axis labels and the figure's title
    under ``TEXT_PT``, any other text (tick labels, legends, annotations) under ``LEGEND_PT``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Drawn or not (tick labels are read after a draw; an undrawn figure is drawn here).

    Returns
    -------
    list of str
        ``"'text' at 7 pt (at least 9)"`` for each offending visible, non-empty text.
    """
    fig.canvas.draw()
    large = {id(fig._suptitle)} if getattr(fig, "_suptitle", None) is not None else set()
    for ax in fig.axes:
        large |= {id(ax.title), id(ax._left_title), id(ax._right_title), id(ax.xaxis.label),
                  id(ax.yaxis.label)}
    seen, small = set(), []
    for text in fig.findobj(lambda a: hasattr(a, "get_fontsize") and hasattr(a, "get_text")):
        if id(text) in seen or not text.get_visible() or not text.get_text().strip():
            continue
        seen.add(id(text))
        least = TEXT_PT if id(text) in large else LEGEND_PT
        if text.get_fontsize() < least:
            small.append(f"{text.get_text()[:30]!r} at {text.get_fontsize():g} pt (at least {least})")
    return small


def _cells(count):
    """(rows, cols, [(row, col or None)]) of the book's layout: two panels a row, an odd last
    panel alone in the last row (col None)."""
    cols = 1 if count == 1 else 2
    rows = -(-count // cols)
    cells = [divmod(i, cols) for i in range(count)]
    if cols == 2 and count % 2 == 1:
        cells[-1] = (rows - 1, None)
    return rows, cols, cells


def _check_count(count):
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ValueError(f"count = {count!r} is not a number of panels; give an int >= 1")


def panel_grid(count, row_height=3.6, width=PAGE_WIDTH, span_last=True):
    """A new figure of ``count`` panels, at most two per row (docs/book_conventions.md): with an
    odd count the last panel spans the last row (``span_last``) or sits alone in its left half.

    Parameters
    ----------
    count : int
        Number of panels, >= 1.
    row_height : float
        Height of one row (inches).
    width : float
        Width of the figure (inches).
    span_last : bool
        Whether an odd last panel takes the whole last row.

    Returns
    -------
    fig : matplotlib.figure.Figure
        With the constrained layout (labels never overlap the neighbouring panel).
    axes : list of matplotlib.axes.Axes
        ``count`` axes in reading order.

    Raises
    ------
    ValueError
        When ``count`` is not a positive int.
    """
    _check_count(count)
    rows, cols, cells = _cells(count)
    fig = plt.figure(figsize=(width if cols == 2 else width / 2 + 0.5, row_height * rows),
                     layout="constrained")
    grid = fig.add_gridspec(rows, cols)
    axes = [fig.add_subplot(grid[r, :] if c is None and span_last else grid[r, c or 0])
            for r, c in cells]
    return fig, axes


def fixed_grid(fig, count, left=0.8, right=0.2, bottom=0.6, top=0.4, top_extra=0.0):
    """``count`` axes on an existing figure in the book's layout (two a row, an odd last one
    across the last row), at fixed positions given in inches: the widgets' layout
    (:class:`cslqr_lib.notebook.widgets.LiveFigure` keeps its axes where ``build`` put them).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Sized for the rows (e.g. 9 in wide, about 3.2 in a row).
    count : int
        Number of axes, >= 1.
    left, right, bottom, top : float
        Margins of every panel (inches): room for the tick and axis labels left and below,
        for the title above.
    top_extra : float
        More room above the first row (inches), for a figure title.

    Returns
    -------
    list of matplotlib.axes.Axes
        In reading order (left to right, top to bottom).

    Raises
    ------
    ValueError
        When ``count`` is not a positive int.
    """
    _check_count(count)
    rows, cols, cells = _cells(count)
    W, H = fig.get_size_inches()
    row_h = (H - top_extra) / rows
    axes = []
    for r, c in cells:
        x0, x1 = (0.0, W) if c is None else (c * W / cols, (c + 1) * W / cols)
        y1 = H - top_extra - r * row_h
        rect = [(x0 + left) / W, (y1 - row_h + bottom) / H, (x1 - x0 - left - right) / W,
                (row_h - bottom - top) / H]
        axes.append(fig.add_axes(rect))
    return axes
