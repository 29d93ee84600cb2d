"""Argument checks shared by every layer (private).

Each check runs before any computation, raises a class from
:mod:`gcons_control.exceptions` naming the argument, and never modifies the
caller's data (copies are made where data is kept).
"""

import numbers

import numpy as np
import scipy.sparse as sp

from .exceptions import AdjacencyError, DenseTooLargeError, GraphTypeError

__all__ = []

#: Relative tolerance for Assumption 1: in-weights are compared with
#: ``atol = DEFAULT_EEP_RTOL * max_in_degree``.
DEFAULT_EEP_RTOL = 1e-9

#: Relative tolerance for "this eigenvalue is zero":
#: ``|lambda| <= DEFAULT_ZERO_RTOL * max(1, max_in_degree)``.
DEFAULT_ZERO_RTOL = 1e-8

#: Relative tolerance for Hurwitz decisions: ``max Re < -rtol * scale``.
DEFAULT_HURWITZ_RTOL = 1e-9

#: Largest side of a dense matrix the package forms when asked to; above it
#: a :class:`~gcons_control.exceptions.DenseTooLargeError` names the sparse
#: alternative.  Overridable per call with ``dense_limit=``.
DENSE_LIMIT = 10_000

#: Below this side, ``method="auto"`` spectral routines use dense LAPACK.
AUTO_DENSE_SIZE = 1_500


def check_dense_size(n, *, what, alternative, dense_limit=None):
    """Raise DenseTooLargeError if an (n, n) dense object exceeds the limit."""
    limit = DENSE_LIMIT if dense_limit is None else int(dense_limit)
    if n > limit:
        gib = n * n * 8 / 2**30
        raise DenseTooLargeError(
            f"{what} would be a dense {n} x {n} matrix ({gib:.1f} GiB), above "
            f"dense_limit={limit}; use {alternative} instead, or pass a larger "
            f"dense_limit")


def check_tol(tol, name="tol", default=None):
    """Return a validated nonnegative finite tolerance (or the default)."""
    if tol is None:
        return default
    if isinstance(tol, bool) or not isinstance(tol, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(tol).__name__}")
    tol = float(tol)
    if not np.isfinite(tol) or tol < 0:
        raise ValueError(f"{name} must be finite and >= 0, got {tol!r}")
    return tol


def as_adjacency(adjacency, *, name="adjacency", self_loops="raise"):
    """Validate an adjacency matrix.

    Returns ``(csr, dense_or_None)``: a float64 ``csr_array`` copy with
    duplicates summed and explicit zeros removed, and, for dense input, a
    read-only float64 copy of the input.
    """
    if self_loops not in ("raise", "ignore"):
        raise ValueError(
            f"self_loops must be 'raise' or 'ignore', got {self_loops!r}")
    if sp.issparse(adjacency):
        if adjacency.ndim != 2:
            raise AdjacencyError(f"{name} must be 2-D, got {adjacency.ndim}-D")
        if adjacency.dtype.kind not in "biuf":  # (dok has no .data)
            raise AdjacencyError(
                f"{name} must have real numeric weights, got dtype {adjacency.dtype}")
        shape = adjacency.shape
        _check_square(shape, name)
        csr = sp.csr_array(adjacency, dtype=np.float64, copy=True)
        csr.sum_duplicates()
        _check_values(csr.data, name)
        dense = None
    else:
        if isinstance(adjacency, (str, bytes)) or adjacency is None:
            raise GraphTypeError(
                f"{name} must be an array_like or a scipy.sparse matrix, "
                f"got {type(adjacency).__name__}")
        try:
            arr = np.array(adjacency, copy=True)
        except Exception as exc:  # ragged lists and the like
            raise AdjacencyError(f"{name} is not a rectangular array: {exc}") from None
        if arr.dtype.kind not in "biuf":
            raise AdjacencyError(
                f"{name} must have real numeric weights, got dtype {arr.dtype}")
        if arr.ndim != 2:
            raise AdjacencyError(
                f"{name} must be 2-D (L, L), got {arr.ndim}-D with shape {arr.shape}")
        _check_square(arr.shape, name)
        arr = arr.astype(np.float64, copy=False)
        _check_values(arr, name)
        dense = arr
        csr = sp.csr_array(arr)
    diag = csr.diagonal()
    loops = np.flatnonzero(diag)
    if loops.size:
        if self_loops == "raise":
            shown = ", ".join(str(int(i)) for i in loops[:10])
            more = f" and {loops.size - 10} more" if loops.size > 10 else ""
            raise AdjacencyError(
                f"{name} has nonzero diagonal entries (self-loops) at nodes "
                f"{shown}{more}; a self-loop w_ll multiplies x_l - x_l = 0 in "
                f"eq. (2), so pass self_loops='ignore' to drop them")
        csr.setdiag(0.0)
        if dense is not None:
            np.fill_diagonal(dense, 0.0)
    csr.eliminate_zeros()
    csr.sort_indices()
    if dense is not None:
        dense.setflags(write=False)
    return csr, dense


def _check_square(shape, name):
    if len(shape) != 2 or shape[0] != shape[1]:
        raise AdjacencyError(f"{name} must be square (L, L), got shape {tuple(shape)}")
    if shape[0] == 0:
        raise AdjacencyError(f"{name} must have at least one node, got shape {tuple(shape)}")


def _check_values(values, name):
    if values.size == 0:
        return
    bad = ~np.isfinite(values)
    if bad.any():
        raise AdjacencyError(f"{name} contains {int(bad.sum())} NaN or infinite weight(s)")
    neg = values < 0
    if neg.any():
        raise AdjacencyError(
            f"{name} contains {int(neg.sum())} negative weight(s) (min "
            f"{values.min():g}); the paper's graphs are nonnegative")
