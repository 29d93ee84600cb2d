"""gcons_control: group consensus of linear multi-agent systems over weighted digraphs.

A python-control extension implementing Liu & Wong, "Group Consensus of
Linear Multi-agent Systems under Nonnegative Directed Graphs".
"""

from .exceptions import *  # noqa: F401,F403
from .network import *  # noqa: F401,F403
from .spectral import *  # noqa: F401,F403
from .analysis import *  # noqa: F401,F403
from .examples import paper_network, harmonic_oscillator  # noqa: F401
from .generators import *  # noqa: F401,F403
from .design import *  # noqa: F401,F403
from .closedloop import *  # noqa: F401,F403
from .simulation import *  # noqa: F401,F403
from .refinement import *  # noqa: F401,F403
from .largescale import *  # noqa: F401,F403
from .sweep import *  # noqa: F401,F403
from . import topology  # noqa: F401

__version__ = "0.1.0"
