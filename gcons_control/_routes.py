"""Dense or sparse, time grids, and the measured ``method="auto"`` routes of
``simulate`` (private)."""

import numpy as np
import scipy.linalg

from ._tolerances import (
    AUTO_DENSE_SIZE,
    AUTO_DISCRETE_STATES,
    AUTO_FORCED_STATES,
    AUTO_SIMULATION_STATES,
    DEFECTIVE_COND_LIMIT,
    DENSE_LIMIT,
    GRID_RTOL,
)
from .exceptions import DenseTooLargeError, ParameterError

__all__ = []


def check_dense_size(n, *, what, alternative, dense_limit=None, m=None):
    """Raise :class:`DenseTooLargeError` if a dense ``n x m`` object (``m=n``)
    holds more entries than a ``dense_limit x dense_limit`` one."""
    limit = DENSE_LIMIT if dense_limit is None else int(dense_limit)
    m = n if m is None else int(m)
    if n * m > limit * limit:
        gib = n * m * 8 / 2**30
        raise DenseTooLargeError(
            f"{what} would form a dense {n} x {m} matrix ({gib:.2g} GiB), above "
            f"dense_limit={limit}; use {alternative} instead, or pass a larger "
            f"dense_limit")


def dense_route(method, n, *, dense_limit=None, small=8):
    """``"dense"`` or ``"sparse"``: ``"auto"`` is dense up to
    :data:`AUTO_DENSE_SIZE` (and ``dense_limit``); iterative methods need
    ``n >= small``."""
    if method not in ("auto", "dense", "sparse"):
        raise ParameterError(f"method must be 'auto', 'dense' or 'sparse', got {method!r}")
    if method == "auto":
        limit = AUTO_DENSE_SIZE if dense_limit is None else min(AUTO_DENSE_SIZE,
                                                                int(dense_limit))
        return "dense" if n <= limit or n < small else "sparse"
    if method == "sparse" and n < small:
        return "dense"
    return method


def uniform_step(t):
    """The step ``h`` of a uniform grid ``t`` (every step within ``GRID_RTOL *
    h`` of the mean), or None; 0.0 for one point."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return 0.0
    h = (t[-1] - t[0]) / (t.size - 1)
    if t.size == 2:
        return float(h)
    ok = np.all(np.abs(np.diff(t) - h) <= GRID_RTOL * abs(h))
    return float(h) if ok else None


def simulation_route(n_states, uniform, *, dense_limit=None, defective=None):
    """``"initial_response"`` or ``"krylov"`` for ``simulate(method="auto")``:
    dense on a uniform grid inside :data:`AUTO_SIMULATION_STATES`, and below
    it when ``defective()`` (asked only there) says the Laplacian is defective."""
    # below the range the Krylov window is the whole space and wins by its
    # eigendecomposition, which a defective Laplacian spoils
    lo, hi = AUTO_SIMULATION_STATES
    if uniform and n_states < lo and _in_range(n_states, (0, hi), dense_limit) \
            and defective is not None and defective():
        return "initial_response"
    return ("initial_response"
            if uniform and _in_range(n_states, AUTO_SIMULATION_STATES, dense_limit)
            else "krylov")


def laplacian_defective(lap):
    """True when the Laplacian ``lap`` is (nearly) defective: ``cond(V) >
    DEFECTIVE_COND_LIMIT`` for its eigenvectors ``V`` (scale invariant)."""
    _, V = scipy.linalg.eig(lap.toarray() if hasattr(lap, "toarray") else lap)
    cond = float(np.linalg.cond(V))
    return not (np.isfinite(cond) and cond <= DEFECTIVE_COND_LIMIT)


def sample_steps(t, h):
    """``(steps, bad)``: the step numbers ``k_i`` of ``t_i = k_i h``, within
    ``GRID_RTOL * max(|k|, 1)``, or ``(None, first position off the grid)``."""
    # relative to the number of steps: the round-off of k h grows with k
    t = np.asarray(t, dtype=float)
    q = t / float(h)
    k = np.rint(q)
    off = np.abs(q - k) > GRID_RTOL * np.maximum(np.abs(k), 1.0)
    if off.any():
        return None, int(np.argmax(off))
    return k.astype(np.int64), None


def _in_range(n_states, lohi, dense_limit):
    lo, hi = lohi
    if dense_limit is not None:
        hi = min(hi, int(dense_limit))
    return lo <= n_states <= hi


def discrete_route(n_states, uniform, *, dense_limit=None):
    """``"initial_response"`` (uniform grid inside :data:`AUTO_DISCRETE_STATES`)
    or ``"recursion"`` for ``simulate(dt=h, method="auto")``."""
    return ("initial_response"
            if uniform and _in_range(n_states, AUTO_DISCRETE_STATES, dense_limit)
            else "recursion")


def forced_route(n_states, uniform, *, dense_limit=None):
    """:func:`simulation_route` with an exogenous input (range
    :data:`AUTO_FORCED_STATES`)."""
    return ("initial_response"
            if uniform and _in_range(n_states, AUTO_FORCED_STATES, dense_limit)
            else "krylov")
