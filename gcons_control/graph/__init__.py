"""The paper's graph algebra: networks, topology, Assumption 1, quotient, spectra, final states.

* :mod:`~gcons_control.graph.network` -- :class:`ClusteredNetwork`, the data
  and the paper's matrices;
* :mod:`~gcons_control.graph.convert` -- networkx graphs and edge lists;
* :mod:`~gcons_control.graph.topology` -- strong components, Lemma 1's
  forests, cluster spanning trees, weak connectivity;
* :mod:`~gcons_control.graph.equitable` -- Assumption 1 and the coarsest
  equitable refinement;
* :mod:`~gcons_control.graph.quotient` -- the quotient graph, L-hat and
  Lemma 2's transform;
* :mod:`~gcons_control.graph.spectral` -- spectra, zero counts, the bounds'
  eigenvalues;
* :mod:`~gcons_control.graph.final_states` -- reaches and Theorem 3;
* :mod:`~gcons_control.graph.analysis` -- :func:`analyze`;
* :mod:`~gcons_control.graph.generators` -- random equitable networks.

Imports numpy, scipy, networkx and the package's shared private helpers
only -- never ``control``, ``matplotlib`` or another subpackage.
"""

from .network import ClusteredNetwork
from .quotient import Lemma2Transform
from .final_states import Reaches
from .spectral import *  # noqa: F403
from .analysis import *  # noqa: F403
from .equitable import coarsest_equitable_refinement
from .generators import *  # noqa: F403
from . import (network, convert, topology, equitable, quotient, spectral,  # noqa: F401
               final_states, analysis, generators)  # (the submodules, as attributes)

__all__ = (["ClusteredNetwork", "Lemma2Transform", "Reaches"] + list(spectral.__all__)
           + list(analysis.__all__) + ["coarsest_equitable_refinement"]
           + list(generators.__all__))
