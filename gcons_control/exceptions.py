"""Exceptions and warnings raised by gcons_control.

Every exception subclasses a built-in (``ValueError``, ``TypeError`` or
``RuntimeError``), in the manner of ``control.exception``, so callers that
already catch the built-in keep working.  Each message names the argument
and what was wrong with it.
"""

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
    """An argument has an invalid value: out of range, not finite, not
    positive, an unknown option, a malformed adjacency matrix (NaN, negative
    weight, self-loop), an unstabilizable pair ``(A, B)``; the message names
    the argument."""


class ParameterTypeError(GconsError, TypeError):
    """An argument has the wrong type (also an undirected networkx graph or
    a multigraph); the message names the argument."""


class ClusteringError(GconsError, ValueError):
    """The clustering is not a partition of the agents (overlap, missing or
    unknown node, empty cluster), or is trivial in the paper's sense (one
    cluster, or every cluster a singleton) without ``allow_trivial=True``."""


class NotEquitableError(GconsError, ValueError):
    """The clustering is not an external equitable partition (Assumption 1).

    Attributes
    ----------
    violations : list of dict
        One record per offending ordered pair of clusters ``(i, j)``, with
        keys ``"i"``, ``"j"``, ``"nodes"`` (the nodes of cluster ``i``),
        ``"in_weights"`` (their in-weights from cluster ``j``, same order),
        ``"spread"`` (max - min of those in-weights) and ``"scale"`` (the
        largest of them, the scale the spread is compared with).
    pairs : list of tuple
        The offending ``(i, j)`` pairs, in the order of ``violations``.
    tol : float
        The relative tolerance ``eep_tol``: a pair violates Assumption 1
        when its spread exceeds ``tol * scale``.
    transposed : bool
        True when the transpose of the adjacency matrix would satisfy
        Assumption 1 (the matrix looks like networkx's ``k -> l`` at
        ``M[k, l]``; the message then says to transpose it).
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
    """A matrix or vector has the wrong shape (named, with expected and found
    shapes), like ``control.ControlDimension``; a kind of
    :class:`ParameterError`."""


class ConvergenceError(GconsError, RuntimeError):
    """An iterative eigenvalue computation (ARPACK) or linear solve (the
    M-matrix solves of Theorem 3's final states) did not converge; for a
    solve, the attributes ``block_size`` and ``residual`` give the size of
    the strong-component block and the backward error reached."""


class DenseTooLargeError(GconsError, ValueError):
    """A dense computation was requested on a network too large for it; the
    message names the size and the sparse alternative."""


class FileFormatError(GconsError, ValueError):
    """A graph or clustering file is malformed; the message names the file,
    the line and what is wrong."""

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
        The traceback formatted where the task ran (worker process).

    The original exception is chained as ``__cause__`` when it could be
    sent back from the worker (it is picklable).
    """

    def __init__(self, message, index=None, params=None, remote_traceback=""):
        super().__init__(message)
        self.index = index
        self.params = params
        self.remote_traceback = remote_traceback


class GconsWarning(UserWarning):
    """Base class of the warnings issued by gcons_control."""


class HurwitzWarning(GconsWarning):
    """A is Hurwitz: every agent converges to zero on its own, which the paper
    excludes as trivial (Section II-C)."""


class EdgeDirectionWarning(GconsWarning):
    """An asymmetric adjacency matrix whose transpose also satisfies
    Assumption 1 with another quotient graph: the two edge directions give
    different answers.  Say which one the matrix uses (``convention="in"``
    or ``"out"``) to silence it."""


class SamplingWarning(GconsWarning):
    """Bare matrices with ``dt`` look continuous (or matrices without ``dt``
    look sampled): the arrays must already be the sampled ``A_d, B_d``."""


class DivergenceWarning(GconsWarning, RuntimeWarning):
    """A simulated run grows without bound: some mode the package already
    knows is unstable."""


class PrecisionWarning(GconsWarning, RuntimeWarning):
    """A stability verdict or a coupling range that double precision cannot
    decide in the given realization: an eigenvalue within its own error
    bound of the boundary."""
