"""Every figure of gcons_control; results' ``.plot()`` delegate here.

Split by what is drawn: :mod:`~gcons_control.plotting.graphs` (the clustered
digraph and its quotient), :mod:`~gcons_control.plotting.timeresp` (time
responses and consensus groups), :mod:`~gcons_control.plotting.spectra`
(spectra and closed-loop modes) and :mod:`~gcons_control.plotting.coupling`
(coupling sets).  Every function takes what it draws, then ``ax=None`` (a new
figure when None) and keywords named as python-control names them
(``title=``, ``label=``, ``legend_loc=``), the styles of lines, nodes, edges
and clusters in ``line_kw=``, ``node_kw=``, ``edge_kw=``, ``cluster_kw=``
dicts; it returns a :class:`ConsensusPlot` and never calls ``plt.show()``.
"""

from ._figure import ConsensusPlot, cluster_colors, cluster_labels
from .graphs import *  # noqa: F403
from .timeresp import *  # noqa: F403
from .spectra import *  # noqa: F403
from .coupling import *  # noqa: F403
from . import graphs, timeresp, spectra, coupling

__all__ = (["ConsensusPlot", "cluster_colors", "cluster_labels"]
           + list(graphs.__all__) + list(timeresp.__all__) + list(spectra.__all__)
           + list(coupling.__all__))
