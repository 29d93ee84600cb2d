"""The paper's graph algebra: networks, topology, Assumption 1, quotient, spectra, final states.

:mod:`~gcons_control.graph.network` (:class:`ClusteredNetwork`), ``convert``,
``topology``, ``equitable``, ``quotient``, ``spectral``, ``final_states``,
``analysis`` (:func:`analyze`) and ``generators``.  Imports numpy, scipy,
networkx and the package's shared private helpers only.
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
