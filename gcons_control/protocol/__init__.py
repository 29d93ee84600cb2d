"""The group-consensus protocol (2) on a network (imports the graph layer and python-control)."""

from .agent import *  # noqa: F403
from .design import *  # noqa: F403
from .closedloop import *  # noqa: F403
from .modal import *  # noqa: F403
from .simulation import *  # noqa: F403
from .groups import *  # noqa: F403
from .admissible import *  # noqa: F403
from .region import *  # noqa: F403
from .pattern import *  # noqa: F403
from .locus import *  # noqa: F403
from . import agent, design, closedloop, modal, simulation, groups, admissible, region, pattern
from . import locus

__all__ = [n for m in (agent, design, closedloop, modal, simulation, groups, admissible, region,
                       pattern, locus)
           for n in m.__all__ if not n.isupper()]
