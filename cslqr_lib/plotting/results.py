"""``res.plot(...)``: one coordinate's worst-case tube of a :class:`~cslqr_lib.SynthesisResult`
against its box (:func:`~cslqr_lib.plotting.responses.plot_tube` of ``res.tube(...)``), attached to the
class when the plotting layer is imported (``import cslqr_lib.plotting``; :mod:`cslqr_lib.results`
says why the methods are attached). Not by ``import cslqr_lib``: the facade sits below
``plotting/``, and the code keys of the figure cache (``runtime/codedeps.py``) must not change
when only drawing code does."""
from ..results import tube
from ..sls.synthesis import SynthesisResult
from ..validation import as_choice, as_int


def plot(self, system=None, coordinate=0, signal="x", horizon=None, ax=None):
    """Draw the worst-case tube of one state or input coordinate against its constraint box.

    Parameters
    ----------
    system : LinearSystem or None
        ``None``: the design's certified tube; a system: the exact tube on it (``res.tube``).
    coordinate : int
        Which state (or input) coordinate, from 0.
    signal : {"x", "u"}
        States or inputs.
    horizon : int or None
        Last time ``k`` (default ``2 L``).
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when None).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    from .responses import plot_tube            # (same layer; deferred: it imports matplotlib)
    signal = as_choice(signal, "signal", ("x", "u"))
    size = self.problem.n if signal == "x" else self.problem.d
    coordinate = as_int(coordinate, "coordinate", 0, size - 1)
    tube_x, tube_u = tube(self, system, horizon)
    label = "certified tube (design)" if system is None else "exact tube on the system"
    return plot_tube(tube_x if signal == "x" else tube_u, coordinate,
                     polytope=self.problem.X if signal == "x" else self.problem.U, ax=ax,
                     label=label, name=signal)


def attach():
    """Make :func:`plot` a method of :class:`~cslqr_lib.SynthesisResult` (``cslqr_lib.plotting``
    calls this once, at import)."""
    SynthesisResult.plot = plot
