"""The group-consensus protocol (2) on a network: gain and bounds, closed loop,
error system, modal stability, simulation, consensus groups, asymptotic
pattern, admissible couplings and consensus regions.

Imports the graph layer and python-control.
"""

from .design import *  # noqa: F403
from .closedloop import *  # noqa: F403
from .modal import *  # noqa: F403
from .simulation import *  # noqa: F403
from .groups import *  # noqa: F403
from .admissible import *  # noqa: F403
from .region import *  # noqa: F403
from .pattern import *  # noqa: F403
from . import design, closedloop, modal, simulation, groups, admissible, region, pattern

__all__ = [n for m in (design, closedloop, modal, simulation, groups, admissible, region,
                       pattern)
           for n in m.__all__ if not n.isupper()]
