"""Every figure of gcons_control; results' ``.plot()`` delegate here.

Split by what is drawn:

* :mod:`~gcons_control.plotting.graphs` -- the clustered digraph and its
  quotient (:func:`plot_network`, :func:`plot_quotient`,
  :func:`network_layout`);
* :mod:`~gcons_control.plotting.timeresp` -- time responses
  (:func:`plot_trajectories`, :func:`plot_cluster_separation`; every
  ``outputs=`` selection of ``simulate`` as one figure, ``net`` taken from
  the response; ``ConsensusResponse.plot()`` delegates to
  :func:`plot_trajectories`) and the consensus groups at one instant
  (:func:`plot_consensus_groups`);
* :mod:`~gcons_control.plotting.spectra` -- Laplacian spectra and
  closed-loop modes (:func:`plot_spectrum`, :func:`plot_modal_poles`);
* :mod:`~gcons_control.plotting.coupling` -- coupling sets
  (:func:`plot_consensus_region`, :func:`plot_pattern_vs_coupling`,
  :func:`plot_admissible_coupling`).

Shared by all of them: :class:`ConsensusPlot` (the return value, a
:class:`control.ControlPlot`), :func:`cluster_colors` and
:func:`cluster_labels` (a cluster keeps its colour and name across
figures). Every function takes ``ax=None`` (a new figure when None), never
calls ``plt.show()`` and works on any backend; time axes read
``"Time [s]"`` as in python-control.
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
