"""The paper's simulation example (Section IV-B) and its reproduction.

* :mod:`~gcons_control.paper.example` -- :func:`paper_network` (Fig. 2,
  reconstructed), :func:`harmonic_oscillator` (eq. (33)) and the edge lists;
* :mod:`~gcons_control.paper.reproduction` -- :func:`paper_comparison`
  (every published number, computed and compared), :class:`PaperComparison`,
  :func:`write_paper_figures` and :data:`PAPER_PUBLISHED`.

``gcons-control paper`` prints a comparison and writes the figures.
"""

from .example import *  # noqa: F403
from .reproduction import *  # noqa: F403
from . import example, reproduction

__all__ = list(example.__all__) + list(reproduction.__all__)
