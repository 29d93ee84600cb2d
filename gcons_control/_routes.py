"""Dense or sparse, and which simulation route (private).

The dense-size guard (:func:`check_dense_size`), the ``method="auto"``
choice of the spectral routines (:func:`dense_route`), time grids
(:func:`uniform_step`, :func:`sample_steps`) and the measured routes of
``simulate`` (:func:`simulation_route` with :func:`laplacian_defective`,
:func:`discrete_route`, :func:`forced_route`).
"""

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
    """Raise :class:`DenseTooLargeError` if a dense ``n x n`` object exceeds the limit.

    The one guard of every dense route (eigenvalues, state matrices,
    ``Pi``); the message names the size, the memory and the alternative.
    A rectangular ``n x m`` object (``m=``) may hold as many entries as a
    ``dense_limit x dense_limit`` one.
    """
    limit = DENSE_LIMIT if dense_limit is None else int(dense_limit)
    m = n if m is None else int(m)
    if n * m > limit * limit:
        gib = n * m * 8 / 2**30
        raise DenseTooLargeError(
            f"{what} would form a dense {n} x {m} matrix ({gib:.2g} GiB), above "
            f"dense_limit={limit}; use {alternative} instead, or pass a larger "
            f"dense_limit")


def dense_route(method, n, *, dense_limit=None, small=8):
    """``"dense"`` or ``"sparse"`` for ``method`` in ``{"auto", "dense", "sparse"}``.

    ``"auto"`` is dense up to :data:`AUTO_DENSE_SIZE` (never above
    ``dense_limit``); iterative methods need ``n >= small``.
    """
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
    """The step ``h`` of a uniform grid ``t``, or None.

    Uniform when every step is within ``GRID_RTOL * h`` of the mean step
    ``h = (t[-1] - t[0]) / (len(t) - 1)``; relative to ``h``, so a grid
    and its rescaling ``c t`` get the same answer.  Grids of one or two
    points are uniform (``h = 0`` for one point).
    """
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return 0.0
    h = (t[-1] - t[0]) / (t.size - 1)
    if t.size == 2:
        return float(h)
    ok = np.all(np.abs(np.diff(t) - h) <= GRID_RTOL * abs(h))
    return float(h) if ok else None


def simulation_route(n_states, uniform, *, dense_limit=None, defective=None):
    """``"initial_response"`` or ``"krylov"`` for ``simulate(method="auto")``.

    The dense python-control route when the grid is ``uniform`` and the
    closed loop has ``lo <= n_states <= hi`` states
    (:data:`AUTO_SIMULATION_STATES`, never above ``dense_limit``); the
    restarted Krylov integrator otherwise: it is faster outside that
    measured range, and the only route for non-uniform grids.  Below
    ``lo`` the Krylov window is the whole space and wins by its
    eigendecomposition; ``defective`` (a callable, asked only there) says
    whether the Laplacian is defective, where that eigendecomposition fails
    and the dense route is faster (the paper's example: about 8x, see
    :data:`AUTO_SIMULATION_STATES`).
    """
    lo, hi = AUTO_SIMULATION_STATES
    if dense_limit is not None:
        hi = min(hi, int(dense_limit))
    if uniform and n_states < lo and n_states <= hi and defective is not None \
            and defective():
        return "initial_response"
    return "initial_response" if uniform and lo <= n_states <= hi else "krylov"


def laplacian_defective(lap):
    """True when the Laplacian ``lap`` (dense or sparse) is defective or
    nearly so: its eigenvector matrix ``V`` has ``cond(V) >
    DEFECTIVE_COND_LIMIT`` (or an infinite one).  The condition number is
    invariant under scaling ``lap``."""
    _, V = scipy.linalg.eig(lap.toarray() if hasattr(lap, "toarray") else lap)
    cond = float(np.linalg.cond(V))
    return not (np.isfinite(cond) and cond <= DEFECTIVE_COND_LIMIT)


def sample_steps(t, h):
    """Step numbers ``k_i`` of time points ``t_i = k_i h`` (discrete time).

    ``t_i`` is the sample ``k = round(t_i / h)`` when ``|t_i / h - k| <=
    GRID_RTOL * max(|k|, 1)``: relative to ``h``, and to the number of
    steps (the round-off of a product ``k h`` grows with ``k``), so a grid
    and its rescaling ``(c t, c h)`` get the same answer.

    Returns
    -------
    steps : int64 ndarray or None
        The ``k_i``; None when some point is not a multiple of ``h``.
    bad : int or None
        Position of the first point that is not (None when all are).
    """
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
    """``"initial_response"`` or ``"recursion"`` for ``simulate(dt=h,
    method="auto")``: the dense python-control route on a uniform grid
    inside the measured range :data:`AUTO_DISCRETE_STATES` (never above
    ``dense_limit``), the sparse recursion otherwise."""
    return ("initial_response"
            if uniform and _in_range(n_states, AUTO_DISCRETE_STATES, dense_limit)
            else "recursion")


def forced_route(n_states, uniform, *, dense_limit=None):
    """:func:`simulation_route` for a simulation with an exogenous input:
    dense ``forced_response`` on a uniform grid inside
    :data:`AUTO_FORCED_STATES` (never above ``dense_limit``), Krylov
    otherwise."""
    return ("initial_response"
            if uniform and _in_range(n_states, AUTO_FORCED_STATES, dense_limit)
            else "krylov")
