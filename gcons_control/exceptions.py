"""Exceptions and warnings raised by gcons_control.

Every exception subclasses a built-in (``ValueError``, ``TypeError`` or
``RuntimeError``), in the manner of ``control.exception``, so callers that
already catch the built-in keep working.  Each message names the argument
and what was wrong with it.
"""

import inspect
import os
import warnings

__all__ = [
    "GconsError",
    "ParameterError",
    "ParameterTypeError",
    "ClusteringError",
    "NotEquitableError",
    "NotConsensusableError",
    "DimensionError",
    "ConvergenceError",
    "DenseTooLargeError",
    "FileFormatError",
    "SweepTaskError",
    "GconsWarning",
    "HurwitzWarning",
    "EdgeDirectionWarning",
    "SamplingWarning",
    "DivergenceWarning",
    "PrecisionWarning",
]


class GconsError(Exception):
    """Base class of every error raised on purpose by gcons_control."""


class ParameterError(GconsError, ValueError):
    """An argument has an invalid value (out of range, an unknown option, a
    malformed adjacency matrix, ...); the message names the argument."""


class ParameterTypeError(GconsError, TypeError):
    """An argument has the wrong type; the message names the argument."""


class ClusteringError(GconsError, ValueError):
    """The clustering is not a partition of the agents, or is trivial (one
    cluster, or all singletons) without ``allow_trivial=True``."""


class NotEquitableError(GconsError, ValueError):
    """The clustering is not an external equitable partition (Assumption 1).

    Attributes
    ----------
    violations : list of dict
        One record per offending pair of clusters: ``"i"``, ``"j"``,
        ``"nodes"`` (of cluster ``i``), ``"in_weights"`` (their in-weights from
        cluster ``j``), ``"spread"`` (max - min) and ``"scale"`` (the largest).
    pairs : list of tuple
        The offending ``(i, j)`` pairs, in the order of ``violations``.
    tol : float
        The relative tolerance ``eep_tol`` (spread > ``tol * scale`` violates).
    transposed : bool
        True when the transpose of the adjacency matrix would satisfy
        Assumption 1.
    """

    def __init__(self, message, violations=(), tol=None, transposed=False):
        super().__init__(message)
        self.violations = list(violations)
        self.pairs = [(v["i"], v["j"]) for v in self.violations]
        self.tol = tol
        self.transposed = bool(transposed)


class NotConsensusableError(GconsError, ValueError):
    """The network cannot reach group consensus (Theorems 1-2 fail), so the
    requested quantity (a coupling bound, the final states) does not exist."""


class DimensionError(ParameterError):
    """A matrix or vector has the wrong shape (a :class:`ParameterError`, like
    ``control.ControlDimension``)."""


class ConvergenceError(GconsError, RuntimeError):
    """An iterative eigenvalue computation or linear solve did not converge
    (a solve sets ``block_size`` and ``residual``, the backward error)."""


class DenseTooLargeError(GconsError, ValueError):
    """A dense computation on a network too large for it; the message names
    the sparse alternative."""


class FileFormatError(GconsError, ValueError):
    """A graph or clusters file is malformed (``path``, ``line``)."""

    def __init__(self, message, path=None, line=None):
        super().__init__(message)
        self.path = path
        self.line = line


class SweepTaskError(GconsError, RuntimeError):
    """A task of :func:`sweep` raised; the message names its index and params.

    Attributes
    ----------
    index : int
        Position of the failing task in the grid.
    params : dict
        Its parameters.
    remote_traceback : str
        The traceback where the task ran; the original exception is the
        ``__cause__`` when it could be sent back.
    """

    def __init__(self, message, index=None, params=None, remote_traceback=""):
        super().__init__(message)
        self.index = index
        self.params = params
        self.remote_traceback = remote_traceback


class GconsWarning(UserWarning):
    """Base class of the warnings issued by gcons_control."""


class HurwitzWarning(GconsWarning):
    """A is Hurwitz: every agent converges to zero on its own (trivial,
    Section II-C)."""


class EdgeDirectionWarning(GconsWarning):
    """An asymmetric adjacency matrix whose transpose also satisfies
    Assumption 1 with another quotient graph; ``convention="in"`` or
    ``"out"`` says which direction it uses."""


class SamplingWarning(GconsWarning):
    """Bare matrices with ``dt`` look continuous (or matrices without ``dt``
    look sampled): the arrays must already be the sampled ``A_d, B_d``."""


class DivergenceWarning(GconsWarning, RuntimeWarning):
    """A simulated run grows without bound: some mode the package already
    knows is unstable."""


class PrecisionWarning(GconsWarning, RuntimeWarning):
    """A verdict double precision cannot decide: an eigenvalue within its own
    error bound of the stability boundary."""


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep


def warn(message, category):
    """``warnings.warn`` at the first frame outside gcons_control: the user's
    line, however deep in the package the warning is decided."""
    frame, level = inspect.currentframe(), 1
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE_DIR):
        frame, level = frame.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)
