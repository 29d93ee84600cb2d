"""Hurwitz and Schur margins (private): the one stability rule of each time domain.

The margin is relative to the mode matrix (see the table in
:mod:`gcons_control._tolerances`); :func:`nilpotency_index` gives the
largest Jordan block of a numerically nilpotent matrix.
"""

import math

import numpy as np

from ._grouping import cap_clustered_errors
from ._tolerances import EPS, HURWITZ_RTOL, NILPOTENT_RTOL
from .exceptions import PrecisionWarning, warn

__all__ = []


def warn_undecided(who, what, then, *, discrete):
    """The one :class:`~gcons_control.exceptions.PrecisionWarning` of a
    verdict left undecided: ``who`` (the caller and where), ``what`` (how
    many of what), ``then`` (what the result does with them)."""
    warn(f"{who}: {what} undecided in double precision: a mode has an eigenvalue "
         f"within its own error bound of the {'unit circle' if discrete else 'imaginary axis'}"
         f"; {then}.  A better-conditioned realization of the agent decides it",
         PrecisionWarning)


def _norm2(M):
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def balance_stack(Ms):
    """``(D^{-1} M D, d)`` for each matrix of a stack ``(k, m, m)``: LAPACK's
    ``gebal`` without permutation (powers of 2, so the eigenvalues are
    unchanged to the last bit), ``d`` the diagonals ``(k, m)``."""
    from scipy.linalg import lapack

    Ms = np.asarray(Ms)
    k, m = Ms.shape[0], Ms.shape[-1]
    cplx = np.iscomplexobj(Ms)
    Mb = np.array(Ms, dtype=complex if cplx else float, copy=True)
    d = np.ones((k, m))
    if m < 2 or k == 0 or not np.all(np.isfinite(Ms)):
        return Mb, d
    gebal = lapack.zgebal if cplx else lapack.dgebal
    for j in range(k):
        ba, _, _, scale, info = gebal(Mb[j], scale=1, permute=0)
        if info == 0:
            Mb[j], d[j] = ba, scale
    return Mb, d


def balanced_agent(A, B, K):
    """``(A, B, K, BK)`` in the balanced realization every decision about a
    mode is taken in: ``D`` (powers of 2) balances ``|A| + c |BK|``, ``c =
    ||A||_F / ||BK||_F``, repeated until ``D`` is fixed, so no diagonal
    change of state units changes a verdict."""
    BK = B @ K
    d = np.ones(A.shape[0])
    Ab, BKb = A, BK
    c = 1.0
    for _ in range(8):
        X = np.abs(Ab) + c * np.abs(BKb)
        _, step = balance_stack(X[None])
        step = step[0]
        d = d * step
        Ab = A * (d[None, :] / d[:, None])
        BKb = BK * (d[None, :] / d[:, None])
        na, nb = float(np.linalg.norm(Ab)), float(np.linalg.norm(BKb))
        c_new = na / nb if na > 0 and nb > 0 else 1.0
        if np.all(step == 1.0) and abs(c_new - c) <= 0.25 * c:
            break
        c = c_new
    return Ab, B / d[:, None], K * d[None, :], BKb


def eigenvalue_margins(Ms, tol=None):
    """``(mu, margin)``, both ``(k, m)``: eigenvalues of a stack of balanced
    mode matrices and their error margins ``tol ||M||_F / s_i`` (``s_i`` the
    reciprocal condition number; ``tol`` default :data:`HURWITZ_RTOL`),
    capped for a cluster as :func:`gcons_control._grouping.cap_clustered_errors`."""
    return _margins_and_norms(Ms, tol)[:2]


def _margins_and_norms(Ms, tol=None):
    """:func:`eigenvalue_margins` and the balanced matrices' norms."""
    tol = HURWITZ_RTOL if tol is None else tol
    Ms = np.asarray(Ms)
    k, m = Ms.shape[0], Ms.shape[-1]
    if k == 0 or m == 0:
        return np.zeros((k, m), complex), np.zeros((k, m)), np.zeros(k)
    Mb, _ = balance_stack(Ms)
    norm = np.sqrt(np.sum(np.abs(Mb) ** 2, axis=(1, 2)))
    mu, V = np.linalg.eig(Mb)
    s = np.zeros((k, m))
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        try:
            W = np.linalg.inv(V)
            s = 1.0 / (np.linalg.norm(V, axis=1) * np.linalg.norm(W, axis=2))
        except np.linalg.LinAlgError:
            for j in range(k):
                try:
                    Wj = np.linalg.inv(V[j])
                except np.linalg.LinAlgError:
                    continue              # exactly defective: s = 0
                s[j] = 1.0 / (np.linalg.norm(V[j], axis=0) * np.linalg.norm(Wj, axis=1))
    s = np.where(np.isfinite(s), np.minimum(s, 1.0), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = np.where(s > 0, tol * norm[:, None] / s, np.inf)
    base = tol * norm
    # only a margin disk that holds another computed eigenvalue is capped
    with np.errstate(invalid="ignore"):
        near = np.abs(mu[:, :, None] - mu[:, None, :]) <= margin[:, :, None]
    clustered = np.any((near.sum(axis=2) > 1) & (margin > base[:, None]), axis=1)
    for j in np.flatnonzero(clustered):
        margin[j] = cap_clustered_errors(mu[j], margin[j], norm[j], factor=tol / EPS)
    return mu.astype(complex), margin, norm


#: The three verdicts of :func:`stability_states`.
STABLE, UNCERTAIN, UNSTABLE = 1, 0, -1


def gap(mu, discrete):
    """Signed distance of eigenvalues to the boundary: ``Re mu`` or ``|mu| - 1``."""
    return np.abs(mu) - 1.0 if discrete else mu.real


#: The couplings, as multiples of ``||A||_2 / ||G||_2``, at which a fixed
#: boundary eigenvalue of ``A`` is confirmed in the modes ``A - d G``.
_FIXED_PROBES = (1e-3, 1e-1, 1.0, 10.0, 100.0)


def boundary_eigenvalues(A, tol=None, *, discrete=False, G=None):
    """``(mu, margin, norm)`` of the eigenvalues of ``A`` within their own
    error margin of the boundary; with ``G`` (the loop of the modes ``A - d
    G``) only those certified fixed by the PBH residual and by the modes at
    ``d / c = 1e-3 ... 100`` (``c = ||A||_2 / ||G||_2``)."""
    # PBH: an uncontrollable or unobservable eigenvalue leaves a residual of
    # at most its distance to the computed mu.  The probes: a moving
    # eigenvalue does not stay put over five decades of d.  Each fixed one
    # keeps its best-known value (smallest margin) and that matrix's norm.
    A = np.asarray(A)
    if A.size == 0:
        return np.zeros(0, complex), np.zeros(0), np.zeros(0)
    tol = HURWITZ_RTOL if tol is None else tol
    mu, m, norm = _margins_and_norms(A[None], tol)
    mu, m = mu[0], m[0]
    on = np.abs(gap(mu, discrete)) <= m
    nrm = np.full(mu.size, float(norm[0]))
    G = None if G is None else np.asarray(G)
    if G is None or not on.any() or not _norm2(G) > 0:
        return mu[on], m[on], nrm[on]
    na, ng = _norm2(A), _norm2(G)
    c = na / ng if na > 0 else 1.0
    I = np.eye(A.shape[0])
    slack = tol * _norm2(np.hstack([A, c * G]))
    for i in np.flatnonzero(on):
        X = A - mu[i] * I
        sc = np.linalg.svd(np.hstack([X, c * G]), compute_uv=False)[-1]
        so = np.linalg.svd(np.vstack([X, c * G]), compute_uv=False)[-1]
        on[i] = min(sc, so) <= m[i] + slack
    if on.any():
        ds = c * np.asarray(_FIXED_PROBES)
        mc, m_c, n_c = _margins_and_norms(A[None] - ds[:, None, None] * G[None], tol)
        rows = np.arange(ds.size)
        for i in np.flatnonzero(on):
            j = np.abs(mc - mu[i]).argmin(axis=1)
            nu, r = np.r_[mu[i], mc[rows, j]], np.r_[m[i], m_c[rows, j]]
            agree = np.abs(nu[:, None] - nu[None, :]) <= r[:, None] + r[None, :]
            on[i] = bool(np.all(agree))
            if on[i]:
                best = int(np.argmin(r))
                mu[i], m[i] = nu[best], r[best]
                nrm[i] = float(norm[0]) if best == 0 else float(n_c[best - 1])
    return mu[on], m[on], nrm[on]


def _pin_fixed(state, mu, margin, g, fixed, norms):
    """``UNCERTAIN`` rows whose undecided eigenvalues are all fixed boundary
    eigenvalues (``fixed``, within both margins and no worse conditioned
    than 100 times) become ``UNSTABLE``: on the boundary exactly."""
    if fixed is None or fixed[0].size == 0:
        return state
    f_mu, f_m, f_norm = fixed
    f_norm = np.broadcast_to(f_norm, f_mu.shape)
    if not np.all(f_norm > 0):
        return state
    for j in np.flatnonzero(state == UNCERTAIN):
        und = np.abs(g[j]) <= margin[j]
        mj = margin[j][und][:, None]
        d = np.abs(mu[j][und][:, None] - f_mu[None, :])
        same = (d <= mj + f_m[None, :]) & (mj <= 100.0 * f_m[None, :] * norms[j] / f_norm)
        if np.all(np.any(same, axis=1)):
            state[j] = UNSTABLE
    return state


def stability_states(Ms, tol=None, *, discrete=False, fixed=None):
    """Three-valued verdicts and abscissas (discrete: radii) of a stack
    ``(k, m, m)``: ``STABLE`` when every eigenvalue is inside the boundary
    by more than its margin (:func:`eigenvalue_margins`), ``UNSTABLE`` when
    one is outside by more, else ``UNCERTAIN``; ``fixed``
    (:func:`boundary_eigenvalues`) as :func:`_pin_fixed`."""
    Ms = np.asarray(Ms)
    if Ms.shape[0] == 0:
        return np.zeros(0, int), np.zeros(0)
    if Ms.shape[-1] == 0:
        return np.full(Ms.shape[0], STABLE), np.full(Ms.shape[0], 0.0 if discrete else -math.inf)
    mu, margin, norms = _margins_and_norms(Ms, tol)
    g = gap(mu, discrete)
    extreme = np.abs(mu).max(axis=1) if discrete else mu.real.max(axis=1)
    stable = np.all(g + margin < 0, axis=-1)
    unstable = np.any(g - margin > 0, axis=-1)
    state = np.where(stable, STABLE, np.where(unstable, UNSTABLE, UNCERTAIN))
    return _pin_fixed(state, mu, margin, g, fixed, norms), extreme


def stability_state(M, tol=None, *, discrete=False, fixed=None):
    """:func:`stability_states` of one matrix: ``STABLE``, ``UNCERTAIN`` or
    ``UNSTABLE``."""
    M = np.asarray(M)
    if M.size == 0:
        return STABLE
    return int(stability_states(M[None], tol, discrete=discrete, fixed=fixed)[0][0])


def nilpotency_index(N, scale, rtol=None):
    """Largest Jordan block of a numerically nilpotent ``N``: the smallest
    ``q`` with ``||N^q||_2 <= rtol scale^q`` (``scale`` the 2-norm of the
    matrix ``N`` was taken from; ``N``'s side if none, 0 if empty)."""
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


def stability_margin(M, tol=None, *, discrete=False):
    """``(stable, abscissa_or_radius)`` of one matrix: certified stable by
    :func:`stability_states` (no fixed eigenvalues)."""
    M = np.asarray(M)
    if M.size == 0:
        return True, (0.0 if discrete else -math.inf)
    state, a = stability_states(M[None], tol, discrete=discrete)
    return bool(state[0] == STABLE), float(a[0])


def hurwitz_margin(M, tol=None):
    """``(is_hurwitz, abscissa)``: the one Hurwitz rule."""
    return stability_margin(M, tol)


def schur_margin(M, tol=None):
    """``(is_schur, spectral_radius)``: the one Schur rule."""
    return stability_margin(M, tol, discrete=True)
