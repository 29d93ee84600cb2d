"""Hurwitz and Schur margins (private): the one stability rule of each time domain.

The margin is relative to the mode matrix (see the table in
:mod:`gcons_control._tolerances`); :func:`nilpotency_index` gives the
largest Jordan block of a numerically nilpotent matrix.
"""

import math

import numpy as np

from ._grouping import cap_clustered_errors
from ._tolerances import EPS, HURWITZ_RTOL, NILPOTENT_RTOL

__all__ = []


def spectral_radius(M):
    """``max |lambda(M)|`` (0 for an empty matrix)."""
    M = np.asarray(M)
    if M.size == 0:
        return 0.0
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def _norm2(M):
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def balance_stack(Ms):
    """Diagonal similarity by powers of 2 balancing each matrix of a stack.

    LAPACK's ``gebal`` without permutation (the balancing of
    ``scipy.linalg.matrix_balance(M, permute=False)``) on each matrix of a
    stack ``(k, m, m)``: row and column ``i`` are scaled by a power of 2
    while that lowers the sum of their off-diagonal norms.  Powers of 2 are
    exact, so the eigenvalues are unchanged to the last bit, and the result
    hardly depends on the diagonal similarity (the choice of state units)
    the stack was given in.  Returns ``(Mb, d)`` with ``Mb = D^{-1} M D``,
    ``d`` the diagonals ``(k, m)``.
    """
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
    """The agent in the balanced realization every decision about a mode is
    taken in: ``(D^{-1} A D, D^{-1} B, K D)`` with ``D`` diagonal (powers of
    2, exact), LAPACK's balancing (:func:`balance_stack`,
    as ``scipy.linalg.matrix_balance``) of ``|A| + c |BK|``, the magnitudes
    of ``A - d BK`` at the coupling ``c = ||A||_F / ||BK||_F`` where its two
    terms are of one size, repeated with the balanced norms until ``D`` is
    fixed.  A change of state units ``x -> S x`` (``S`` diagonal) maps
    ``|A| + c |BK|`` by the same similarity, so the balanced agent, hence
    every set, does not depend on it.  Returns ``(A, B, K, BK)``."""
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
    """Eigenvalues of a stack of mode matrices and each one's error margin.

    Each matrix is balanced (:func:`balance_stack`); with ``s_i`` the
    reciprocal condition number of eigenvalue ``mu_i`` there (right and
    left eigenvectors) and ``||M||_F`` the balanced matrix's Frobenius norm,
    the margin is ``tol ||M||_F / s_i`` (``tol`` default
    :data:`HURWITZ_RTOL` ``= 100 eps``: the first-order error bound of the
    computed eigenvalue with the factor of :func:`eigenvalue_groups`).  An
    eigenvalue whose margin disk holds other computed eigenvalues is a
    cluster of some multiplicity ``k`` (a defective eigenvalue computed
    apart): its margin is capped at ``(tol / eps) eps^(1/k) ||M||_F`` for
    the smallest ``k >= 2`` whose disk of that radius holds ``k`` of them
    (Hoelder), as :func:`eigenvalue_groups` caps its error bounds.
    Returns ``(mu, margin)``, both ``(k, m)``.
    """
    return _margins_and_norms(Ms, tol)[:2]


def _margins_and_norms(Ms, tol=None):
    """:func:`eigenvalue_margins` and the balanced matrices' Frobenius norms."""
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


def _states(gap, margin):
    """Per matrix: ``STABLE`` when every eigenvalue is inside the boundary by
    more than its margin, ``UNSTABLE`` when one is outside it by more than
    its margin, else ``UNCERTAIN`` (rows of ``gap`` and ``margin``)."""
    stable = np.all(gap + margin < 0, axis=-1)
    unstable = np.any(gap - margin > 0, axis=-1)
    return np.where(stable, STABLE, np.where(unstable, UNSTABLE, UNCERTAIN))


#: The couplings, as multiples of ``||A||_2 / ||G||_2``, at which a fixed
#: boundary eigenvalue of ``A`` is confirmed in the modes ``A - d G``.
_FIXED_PROBES = (1e-3, 1e-1, 1.0, 10.0, 100.0)


def boundary_eigenvalues(A, tol=None, *, discrete=False, G=None):
    """The eigenvalues of ``A`` within their own error margin of the boundary
    (the imaginary axis; discrete: the unit circle) that no coupling moves.

    Without ``G`` all of them.  With ``G`` (the loop ``BK`` of the modes
    ``A - d G``) only those that are certified fixed:

    * the PBH residual ``min(sigma_min([A - mu I, c G]), sigma_min([A - mu
      I; c G]))`` (``c = ||A||_2 / ||G||_2``) is within the eigenvalue's own
      error margin (an uncontrollable or unobservable eigenvalue leaves a
      residual of at most its distance to the computed ``mu``; a larger
      one certifies that the coupling moves it), and
    * the modes ``A - d G`` at ``d / c = 1e-3 ... 100`` each have an
      eigenvalue near ``mu``, and these agree with one another within
      their own error margins (a moving eigenvalue, even one that starts
      near a loop zero, does not stay put over five decades of ``d``).

    Returns ``(mu, margin, norm)``: the best-known value of each fixed
    eigenvalue (the computed one with the smallest margin), its margin
    (:func:`eigenvalue_margins`) and the Frobenius norm of the balanced
    matrix it was computed from (arrays of one length)."""
    A = np.asarray(A)
    if A.size == 0:
        return np.zeros(0, complex), np.zeros(0), np.zeros(0)
    tol = HURWITZ_RTOL if tol is None else tol
    mu, m, norm = _margins_and_norms(A[None], tol)
    mu, m = mu[0], m[0]
    gap = np.abs(mu) - 1.0 if discrete else mu.real
    on = np.abs(gap) <= m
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


def _pin_fixed(state, mu, margin, gap, fixed, norms):
    """``UNCERTAIN`` rows whose undecided eigenvalues all coincide (within
    both margins) with a fixed boundary eigenvalue of the agent's ``A``
    (``fixed``, from :func:`boundary_eigenvalues`), each no worse
    conditioned than 100 times that eigenvalue (margin over norm), become
    ``UNSTABLE``: an eigenvalue on the boundary that the coupling leaves
    where it is, as an oscillator's or an integrator's fixed mode, is on it
    exactly (not asymptotically stable), not undecided."""
    if fixed is None or fixed[0].size == 0:
        return state
    f_mu, f_m, f_norm = fixed
    f_norm = np.broadcast_to(f_norm, f_mu.shape)
    if not np.all(f_norm > 0):
        return state
    for j in np.flatnonzero(state == UNCERTAIN):
        und = np.abs(gap[j]) <= margin[j]
        mj = margin[j][und][:, None]
        d = np.abs(mu[j][und][:, None] - f_mu[None, :])
        same = (d <= mj + f_m[None, :]) & (mj <= 100.0 * f_m[None, :] * norms[j] / f_norm)
        if np.all(np.any(same, axis=1)):
            state[j] = UNSTABLE
    return state


def stability_states(Ms, tol=None, *, discrete=False, fixed=None):
    """Three-valued verdicts and abscissas (discrete: radii) of a stack
    ``(k, m, m)`` of mode matrices.

    Each eigenvalue ``mu_i`` of the balanced matrix carries its error margin
    (:func:`eigenvalue_margins`): the matrix is ``STABLE`` (1) when every
    ``Re mu_i + margin_i < 0`` (discrete ``|mu_i| + margin_i < 1``),
    ``UNSTABLE`` (-1) when some ``Re mu_i - margin_i > 0`` (``|mu_i| -
    margin_i > 1``), and ``UNCERTAIN`` (0) otherwise: an eigenvalue within
    its own error bound of the boundary, which double precision cannot
    place on either side.  ``fixed`` (:func:`boundary_eigenvalues` of the
    agent's ``A``): an undecided eigenvalue that is one of them counts as on
    the boundary (``UNSTABLE``).
    """
    Ms = np.asarray(Ms)
    if Ms.shape[0] == 0:
        return np.zeros(0, int), np.zeros(0)
    if Ms.shape[-1] == 0:
        return np.full(Ms.shape[0], STABLE), np.full(Ms.shape[0], 0.0 if discrete else -math.inf)
    mu, margin, norms = _margins_and_norms(Ms, tol)
    gap = np.abs(mu) - 1.0 if discrete else mu.real
    extreme = np.abs(mu).max(axis=1) if discrete else mu.real.max(axis=1)
    return _pin_fixed(_states(gap, margin), mu, margin, gap, fixed, norms), extreme


def stability_state(M, tol=None, *, discrete=False, fixed=None):
    """:func:`stability_states` of one matrix: ``STABLE``, ``UNCERTAIN`` or
    ``UNSTABLE``."""
    M = np.asarray(M)
    if M.size == 0:
        return STABLE
    return int(stability_states(M[None], tol, discrete=discrete, fixed=fixed)[0][0])


def hurwitz_margin(M, tol=None):
    """``(is_hurwitz, abscissa)`` of one mode matrix (the one Hurwitz rule).

    Hurwitz when every eigenvalue is left of the imaginary axis by more than
    its own error margin, ``Re mu_i + tol ||M||_F / s_i < 0`` in the
    balanced realization (:func:`eigenvalue_margins`; ``tol`` default
    :data:`HURWITZ_RTOL` ``= 100 eps``): a mode whose eigenvalues are
    certified negative by their error bounds is Hurwitz, however large
    ``||M||`` is beside them, and no decision depends on the units of the
    state (a diagonal similarity) or on the scalings ``(c W, delta / c)``.
    """
    M = np.asarray(M)
    if M.size == 0:
        return True, -math.inf
    flags, a = hurwitz_batch(M[None], tol)
    return bool(flags[0]), float(a[0])


def hurwitz_batch(Ms, tol=None):
    """Hurwitz flags and abscissas of a stack ``(k, m, m)`` of mode matrices
    (the rule of :func:`hurwitz_margin`)."""
    Ms = np.asarray(Ms)
    if Ms.shape[0] == 0:
        return np.zeros(0, bool), np.zeros(0)
    mu, margin = eigenvalue_margins(Ms, tol)
    return np.max(mu.real + margin, axis=1) < 0, mu.real.max(axis=1)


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
    """``(is_schur, radius)``: every ``|mu_i| + tol ||M||_F / s_i < 1``.

    The discrete-time counterpart of :func:`hurwitz_margin`: each
    eigenvalue inside the unit circle by more than its own error margin in
    the balanced realization (:func:`eigenvalue_margins`).
    """
    M = np.asarray(M)
    if M.size == 0:
        return True, 0.0
    flags, r = schur_batch(M[None], tol)
    return bool(flags[0]), float(r[0])


def schur_batch(Ms, tol=None):
    """Schur flags and spectral radii of a stack ``(k, m, m)``."""
    Ms = np.asarray(Ms)
    if Ms.shape[0] == 0:
        return np.zeros(0, bool), np.zeros(0)
    mu, margin = eigenvalue_margins(Ms, tol)
    return np.max(np.abs(mu) + margin, axis=1) < 1.0, np.abs(mu).max(axis=1)


def stability_margin(M, tol=None, *, discrete=False):
    """``(stable, abscissa_or_radius)`` with the rule of the time domain."""
    return schur_margin(M, tol) if discrete else hurwitz_margin(M, tol)


def stability_batch(Ms, tol=None, *, discrete=False):
    """Stacked :func:`stability_margin`."""
    return schur_batch(Ms, tol) if discrete else hurwitz_batch(Ms, tol)
