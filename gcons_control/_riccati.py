"""The Riccati design (private): residuals of (16) and of its discrete
counterpart, and the bound ``1 / (2 x)`` of (17) and (23).
"""

import math

import numpy as np

from .exceptions import ParameterError

__all__ = []


def coupling_bound(x):
    """The bounds (17) and (23): ``1 / (2 x)``; 0.0 for ``x = inf`` (nothing
    to stabilize), ``inf`` for ``x <= 0`` (a zero eigenvalue, Lemma 1)."""
    x = float(x)
    if math.isnan(x):
        raise ParameterError("the bound 1/(2x) is undefined for x = nan")
    if x == math.inf:
        return 0.0
    if x <= 0:
        return math.inf
    return 1.0 / (2.0 * x)


def riccati_residual(A, B, Q, R, P):
    """Residual of ``A^T P + P A - P B R^-1 B^T P + Q = 0`` relative to the
    sum of the terms' Frobenius norms (``nan`` for a non-finite ``P``)."""
    A, B, Q, R, P = (np.asarray(X, dtype=float) for X in (A, B, Q, R, P))
    if not np.all(np.isfinite(P)):
        return math.nan
    AtP = A.T @ P
    PBRBP = P @ B @ np.linalg.solve(R, B.T @ P)
    res = AtP + AtP.T - PBRBP + Q
    scale = 2 * np.linalg.norm(AtP) + np.linalg.norm(PBRBP) + np.linalg.norm(Q)
    return float(np.linalg.norm(res) / scale) if scale > 0 else 0.0


def dare_residual(A, B, Q, R, P):
    """Residual of ``A^T P A - P - A^T P B (R + B^T P B)^-1 B^T P A + Q = 0``
    relative to the sum of the terms' Frobenius norms (``nan`` for a
    non-finite ``P``)."""
    A, B, Q, R, P = (np.asarray(X, dtype=float) for X in (A, B, Q, R, P))
    if not np.all(np.isfinite(P)):
        return math.nan
    AtPA = A.T @ P @ A
    BtPA = B.T @ P @ A
    corr = BtPA.T @ np.linalg.solve(R + B.T @ P @ B, BtPA)
    res = AtPA - P - corr + Q
    scale = (np.linalg.norm(AtPA) + np.linalg.norm(P) + np.linalg.norm(corr)
             + np.linalg.norm(Q))
    return float(np.linalg.norm(res) / scale) if scale > 0 else 0.0
