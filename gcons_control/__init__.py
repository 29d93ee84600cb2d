"""gcons_control: group consensus of linear multi-agent systems over weighted digraphs.

A python-control extension implementing Liu & Wong, "Group Consensus of
Linear Multi-agent Systems under Nonnegative Directed Graphs".

Layers, from the bottom up (each imports only the layers listed before it and
the shared private modules beneath them all; see ``docs/architecture.md``):

* :mod:`gcons_control.graph` -- the paper's graph algebra (numpy, scipy,
  networkx only);
* :mod:`gcons_control.protocol` -- the consensus protocol (2) with
  python-control: gain and bounds, closed loop, stability, simulation,
  patterns, admissible couplings;
* :mod:`gcons_control.plotting` -- every figure (matplotlib);
* :mod:`gcons_control.paper` -- the paper's example and its reproduction;
* :mod:`gcons_control.io`, :mod:`gcons_control.sweeps` and
  :mod:`gcons_control.cli` on top; :mod:`gcons_control.exceptions` beneath
  every layer.
"""

from .exceptions import *  # noqa: F403
from .graph import *  # noqa: F403
from .protocol import *  # noqa: F403
from .paper import paper_network, harmonic_oscillator
from .sweeps import *  # noqa: F403
from .io import read_network, read_clusters, write_network
from ._progress import set_progress, get_progress
from . import exceptions, graph, protocol, plotting, paper, io, sweeps  # noqa: F401
from .graph import topology  # noqa: F401

__version__ = "0.2.0.dev0"

__all__ = (list(exceptions.__all__) + list(graph.__all__) + list(protocol.__all__)
           + list(sweeps.__all__) + ["paper_network", "harmonic_oscillator"]
           + ["read_network", "read_clusters", "write_network"]
           + ["set_progress", "get_progress"])
