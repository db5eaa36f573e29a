"""Drawing: static ``plot_*(..., ax=None) -> (fig, ax)`` functions and the updatable artists
the widgets redraw in place."""
from . import results as _results

_results.attach()               # res.plot (cslqr_lib.plotting.results)
