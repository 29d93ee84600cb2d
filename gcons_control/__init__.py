"""gcons_control: group consensus of linear multi-agent systems over weighted digraphs.

A python-control extension implementing Liu & Wong, "Group Consensus of
Linear Multi-agent Systems under Nonnegative Directed Graphs".

Subpackages: :mod:`~gcons_control.graph` (the paper's graph algebra),
:mod:`~gcons_control.protocol` (the protocol (2) with python-control),
:mod:`~gcons_control.plotting`, :mod:`~gcons_control.paper` (the paper's
example), :mod:`~gcons_control.io`, :mod:`~gcons_control.sweeps`,
:mod:`~gcons_control.cli`; the layers are in ``docs/architecture.md``.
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
