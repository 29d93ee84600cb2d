"""Hurwitz and Schur margins (private): the one stability rule of each time domain.

The margin is relative to the mode matrix (see the table in
:mod:`gcons_control._tolerances`); :func:`nilpotency_index` gives the
largest Jordan block of a numerically nilpotent matrix.
"""

import math

import numpy as np

from ._tolerances import HURWITZ_RTOL, NILPOTENT_RTOL

__all__ = []


def spectral_abscissa(M):
    """``max Re lambda(M)`` (``-inf`` for an empty matrix)."""
    M = np.asarray(M)
    if M.size == 0:
        return -math.inf
    return float(np.max(np.linalg.eigvals(M).real))


def spectral_radius(M):
    """``max |lambda(M)|`` (0 for an empty matrix)."""
    M = np.asarray(M)
    if M.size == 0:
        return 0.0
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def _norm2(M):
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def pole_stability(extreme, norm, tol=None, *, discrete=False):
    """The one stability rule on computed poles (scalar or arrays).

    ``extreme`` is ``max Re`` (continuous) or ``max |.|`` (discrete) of a
    mode's poles and ``norm`` the 2-norm of its matrix: Hurwitz when
    ``extreme < -tol * norm``, Schur when ``extreme < 1 - tol * norm``
    (``tol`` default :data:`HURWITZ_RTOL`).
    """
    tol = HURWITZ_RTOL if tol is None else tol
    return extreme < (1.0 if discrete else 0.0) - tol * norm


def hurwitz_margin(M, tol=None):
    """``(is_hurwitz, abscissa)`` of one mode matrix (the one Hurwitz rule).

    Hurwitz when ``max Re lambda(M) < -tol * ||M||_2``
    (``tol`` default :data:`HURWITZ_RTOL`): relative to the mode matrix
    itself, so it is unchanged by the scalings ``(c W, delta / c)``.
    """
    tol = HURWITZ_RTOL if tol is None else tol
    M = np.asarray(M)
    a = spectral_abscissa(M)
    return bool(pole_stability(a, _norm2(M), tol)), a


def is_hurwitz(M, tol=None):
    """Whether ``M`` is Hurwitz under :func:`hurwitz_margin`'s rule."""
    return hurwitz_margin(M, tol)[0]


def hurwitz_batch(Ms, tol=None):
    """Hurwitz flags and abscissas of a stack ``(k, m, m)`` of mode matrices."""
    tol = HURWITZ_RTOL if tol is None else tol
    Ms = np.asarray(Ms)
    if Ms.shape[0] == 0:
        return np.zeros(0, bool), np.zeros(0)
    a = np.linalg.eigvals(Ms).real.max(axis=1)
    norms = np.linalg.norm(Ms, 2, axis=(1, 2))
    return pole_stability(a, norms, tol), a


def nilpotency_index(N, scale, rtol=None):
    """Index ``q`` of a numerically nilpotent ``N`` (its largest Jordan block).

    The smallest ``q >= 1`` with ``||N^q||_2 <= rtol * scale^q``
    (``rtol`` default :data:`NILPOTENT_RTOL`), ``scale`` the 2-norm of the
    matrix ``N`` was taken from (so the rule is unchanged by scaling that
    matrix); ``N``'s side if no power qualifies, 0 for an empty ``N``.
    """
    rtol = NILPOTENT_RTOL if rtol is None else rtol
    N = np.asarray(N)
    m = N.shape[0]
    if m == 0:
        return 0
    P = np.eye(m, dtype=N.dtype)
    for q in range(1, m + 1):
        P = P @ N
        if _norm2(P) <= rtol * float(scale) ** q:
            return q
    return m


def schur_margin(M, tol=None):
    """``(is_schur, radius)``: ``max |lambda(M)| < 1 - tol * ||M||_2``.

    The discrete-time counterpart of :func:`hurwitz_margin`: the margin to
    the unit circle is relative to the mode matrix (the size of the
    round-off in its computed eigenvalues).
    """
    tol = HURWITZ_RTOL if tol is None else tol
    M = np.asarray(M)
    r = spectral_radius(M)
    return bool(pole_stability(r, _norm2(M), tol, discrete=True)), r


def schur_batch(Ms, tol=None):
    """Schur flags and spectral radii of a stack ``(k, m, m)``."""
    tol = HURWITZ_RTOL if tol is None else tol
    Ms = np.asarray(Ms)
    if Ms.shape[0] == 0:
        return np.zeros(0, bool), np.zeros(0)
    r = np.abs(np.linalg.eigvals(Ms)).max(axis=1)
    norms = np.linalg.norm(Ms, 2, axis=(1, 2))
    return pole_stability(r, norms, tol, discrete=True), r


def stability_margin(M, tol=None, *, discrete=False):
    """``(stable, abscissa_or_radius)`` with the rule of the time domain."""
    return schur_margin(M, tol) if discrete else hurwitz_margin(M, tol)


def stability_batch(Ms, tol=None, *, discrete=False):
    """Stacked :func:`stability_margin`."""
    return schur_batch(Ms, tol) if discrete else hurwitz_batch(Ms, tol)
