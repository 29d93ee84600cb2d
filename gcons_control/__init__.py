"""gcons_control: group consensus of linear multi-agent systems over weighted digraphs.

A python-control extension implementing Liu & Wong, "Group Consensus of
Linear Multi-agent Systems under Nonnegative Directed Graphs".

The graph-algebra layer (:mod:`~gcons_control.network`,
:mod:`~gcons_control.topology`, :mod:`~gcons_control.spectral`,
:mod:`~gcons_control.analysis`, :mod:`~gcons_control.refinement`,
:mod:`~gcons_control.generators`, :mod:`~gcons_control.examples`) is imported
eagerly and needs numpy, scipy and networkx only. The control layer (which
imports python-control, and through it matplotlib) is loaded on first use of
one of its names, so ``import gcons_control`` stays light for graph work.
"""

import importlib

from .exceptions import *  # noqa: F401,F403
from .network import *  # noqa: F401,F403
from .spectral import *  # noqa: F401,F403
from .analysis import *  # noqa: F401,F403
from .refinement import *  # noqa: F401,F403
from .generators import *  # noqa: F401,F403
from .examples import paper_network, harmonic_oscillator  # noqa: F401
from . import exceptions as _exceptions
from . import network as _network
from . import spectral as _spectral
from . import analysis as _analysis
from . import refinement as _refinement
from . import generators as _generators
from . import topology  # noqa: F401
from . import sweeps as _sweeps
from .sweeps import *  # noqa: F401,F403

__version__ = "0.1.0"

#: Modules whose public names are exported lazily (PEP 562).
_LAZY_MODULES = ("design", "closedloop", "simulation", "largescale",
                 "admissible", "pattern")

_LAZY_NAMES = {
    "design": ["consensus_gain", "coupling_bounds", "CouplingBounds", "is_stabilizable"],
    "closedloop": ["closed_loop", "error_system", "modal_stability", "ModalStability"],
    "simulation": ["simulate", "predicted_trajectory", "consensus_groups",
                   "predicted_groups", "random_initial_state", "ConsensusGroups"],
    "largescale": ["closed_loop_operator", "simulate_large", "simulate_auto",
                   "modal_abscissa_fast", "KroneckerOperator", "ModalAbscissa"],
    "admissible": ["admissible_coupling", "mode_coupling_set", "consensus_region",
                   "AdmissibleCoupling", "AdmissibleSet", "ModeCouplingSet",
                   "CouplingIntervals", "ConsensusRegion"],
    "pattern": ["asymptotic_pattern", "pattern_vs_coupling",
                "quotient_spectral_projector", "AsymptoticPattern", "PatternSweep"],
}
_LAZY = {name: mod for mod, names in _LAZY_NAMES.items() for name in names}

__all__ = (
    list(_exceptions.__all__) + list(_network.__all__) + list(_spectral.__all__)
    + list(_analysis.__all__) + list(_refinement.__all__) + list(_generators.__all__)
    + list(_sweeps.__all__)
    + ["paper_network", "harmonic_oscillator", "topology"] + sorted(_LAZY)
)


def __getattr__(name):
    mod = _LAZY.get(name)
    if mod is None:
        if name in _LAZY_MODULES or name in ("plotting", "plotting_beyond", "io", "cli"):
            return importlib.import_module(f".{name}", __name__)
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
