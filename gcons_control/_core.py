"""The numerical core (private): every tolerance rule and numerical decision, once.

Every decision the package makes about numbers -- *equal?*, *zero?*,
*Hurwitz?*, *Schur?*, *equitable?*, *too large to be dense?* -- is
implemented here and nowhere else, together with the three combinatorial
primitives every layer shares (cluster parsing, strong and source
components, canonical groups).  Each tolerance is relative to the quantity
it compares; none has an absolute floor such as ``max(1, .)``, so scaling
every weight by ``c`` and ``delta`` by ``1 / c`` changes no decision, and
what combinatorics knows exactly (the number of zero eigenvalues, Lemma 1)
is never re-decided by a threshold.

Tolerance rules
---------------
=========================  ====================================================  =============================  ===========  ==============
decision                   what is compared                                      against (scale)                default      keyword
=========================  ====================================================  =============================  ===========  ==============
Assumption 1 (equitable)   spread ``max - min`` of the in-weights                ``eep_tol *`` the largest of   ``1e-9``     ``eep_tol``
                           ``w(l, C_j)`` over the nodes ``l`` of ``C_i``         those in-weights (per pair)
                           (a node without an edge from ``C_j`` counts 0)
zero eigenvalue            never by a threshold: Lemma 1 gives the count          --                             exact        --
                           (spanning-forest sizes); the ``k`` eigenvalues
                           nearest 0 are the zero ones (:func:`deflate_zeros`;
                           per block :func:`deflate_zeros_grouped`)
zero (cross-check only)    ``|lambda|`` of each eigenvalue of a strong           ``zero_tol * ||block||_1``     ``1e-8``     ``zero_tol``
                           component's diagonal block                            of that block
equal eigenvalues          ``|lambda_i - lambda_j|``                             ``eig_tol * max(|lambda_i|,    ``1e-9``     ``cluster_tol``
                                                                                 |lambda_j|) + 100 eps ||M||_F
                                                                                 (1/s_i + 1/s_j)``, ``s`` the
                                                                                 reciprocal condition numbers;
                                                                                 ``100 eps^(1/k) ||M||_F`` at
                                                                                 most for a cluster of ``k``
Hurwitz                    ``Re mu_i`` of each eigenvalue of the balanced ``M``  ``< -tol ||M||_F / s_i`` (its  ``100 eps``   ``tol``
                           (:func:`balance_stack`, :func:`eigenvalue_margins`)   own error bound; Hoelder cap
                                                                                 for a cluster, as above)
Schur (discrete time)      ``|mu_i|`` of each eigenvalue of the balanced ``M``   ``< 1 - tol ||M||_F / s_i``    ``100 eps``  ``tol``
equal rows (final states)  ``||u_i - u_j||_inf`` of Theorem 3's cluster         ``row_tol *`` the largest      ``1e-9``     ``row_tol``
                           weights (single linkage)                              row norm
real generalized           ``|Im d|``                                            ``imag_tol * |d|``             ``1e-6``     ``imag_tol``
eigenvalue (candidates)
Krylov early basis end     ``||p||`` after orthogonalizing ``p = M v``,          ``1e-13 * ||M||_1`` (the       --           --
                           ``||v|| = 1``                                         residual stays in the estimate)
Krylov accuracy            a posteriori estimate per window (``phi_1`` and       ``rtol * max(||x(t_now)||,     ``1e-10``    ``rtol``
                           ``||M v_{m+1}|| phi_2`` terms)                        ||x(t)||)`` per unit time over
                                                                                 the horizon, or the estimate's
                                                                                 own round-off level
ARPACK residual            ``||M v - lambda v|| / ||v||``                        ``1e-6 * ||M||``               --           --
M-matrix solve (Theorem 3  ``||b - M x||_inf`` per strong-component block        ``SOLVE_RTOL * (||M||_inf      ``1e-12``    --
final states)              (direct or GMRES, ``graph/_msolve.py``)               ||x||_inf + ||b||_inf)``
dense size                 side ``n`` of a dense matrix the package forms        ``DENSE_LIMIT = 3000``         3000         ``dense_limit``
Jordan index (nilpotent)   ``||N^q||_2`` of ``N = T11 - c I`` (a cluster's       ``1e-8 * ||M||_2^q`` (``M``    ``1e-8``     --
                           Schur block minus its centre)                         the matrix)
Riccati solution           ``||A^T P + P A - P B R^-1 B^T P + Q||_F``            ``1e-8 *`` the sum of the      ``1e-8``     --
                                                                                 terms' Frobenius norms; and
                                                                                 ``lambda_min(P) > 0``
uniform time grid          ``max |t_{k+1} - t_k - h|``, ``h`` the mean step      ``1e-10 * h``                  ``1e-10``    --
Krylov small exponential   ``cond(W)`` of the eigenvectors of the Hessenberg     ``KRYLOV_EIG_SAFETY * rtol     ``0.01``     --
(eigendecomposition)       ``H`` (else one ``expm`` per time)                    / eps``
modal simulation           ``cond(V)`` of the eigenvectors of ``L``              ``MODAL_COND_LIMIT``           ``1e5``      --
simulate(method="auto")    the number of states ``n L`` (a route, not a          ``AUTO_SIMULATION_STATES``     (24, 200)    ``method``
                           tolerance): dense ``initial_response`` inside the
                           measured range on a uniform grid, Krylov otherwise
equal projector rows       as "equal rows" (``asymptotic_pattern``)              largest row norm               ``1e-7``     ``row_tol``
equal cluster states       as "equal rows" (``consensus_groups``)                ``max_l ||x_l(T)||_2``         ``1e-3``     ``group_tol``
sampled time point         ``|t / h - k|``, ``k = round(t / h)``                 ``GRID_RTOL * max(|k|, 1)``    ``1e-10``    --
(discrete time)            (:func:`sample_steps`)                                (in units of ``h``)
simulate(dt=h, "auto")     the number of states ``n L`` (a route): dense         ``AUTO_DISCRETE_STATES``       (1, 100)     ``method``
                           python-control inside the range on a uniform grid,
                           the sparse recursion otherwise
simulate(U=..., "auto")    the number of states ``n L`` (a route): dense         ``AUTO_FORCED_STATES``         (1, 500)     ``method``
                           ``forced_response`` inside the range on a uniform
                           grid, Krylov with the input otherwise
=========================  ====================================================  =============================  ===========  ==============

Combinatorial primitives: :func:`parse_clusters` (the one reader of a
clustering), :func:`strong_components` and :func:`source_components` (the
condensation, Lemma 1(c)), :func:`linked_groups` (canonical groups from
"these two agree" pairs), :func:`coupling_bound` (``1 / (2 x)`` with its
edge cases).

This module imports numpy and scipy only.
"""

from collections.abc import Mapping
import math
import weakref

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from .exceptions import ClusteringError, DenseTooLargeError, ParameterError

__all__ = []

_EPS = float(np.finfo(float).eps)

# ---------------------------------------------------------------------------
# defaults (the table above)
# ---------------------------------------------------------------------------

#: Assumption 1: the spread of the in-weights from cluster j over the nodes
#: of cluster i must be at most ``EEP_RTOL`` times the largest of them.
EEP_RTOL = 1e-9

#: Cross-check only: an eigenvalue of a strong component's block counts as
#: zero when ``|lambda| <= ZERO_RTOL * ||block||_1``.
ZERO_RTOL = 1e-8

#: Equal eigenvalues: relative part of the rule of :func:`eigenvalue_groups`.
EIG_RTOL = 1e-9

#: Equal eigenvalues: multiple of the first-order error bound
#: ``eps ||M||_F / s_i`` (``s_i`` the reciprocal condition number).
EIG_COND_FACTOR = 100.0

#: Hurwitz / Schur margin: multiple of each eigenvalue's first-order error
#: bound ``||M||_F / s_i`` in the balanced realization (``s_i`` the
#: reciprocal condition number), the factor of the equal-eigenvalue rule.
HURWITZ_RTOL = EIG_COND_FACTOR * _EPS

#: Realness of a generalized eigenvalue (candidate crossings).
IMAG_RTOL = 1e-6

#: Krylov: ``||p|| <= BREAKDOWN_RTOL * ||M||_1`` for the product of M with a
#: unit vector after orthogonalization ends the basis early (a nearly
#: invariant subspace); the residual ``||p||`` stays in the error estimate,
#: and the basis is built in full when that estimate rejects the window.
BREAKDOWN_RTOL = 1e-13

#: Krylov accuracy target (relative to the propagated state).
KRYLOV_RTOL = 1e-10

#: ARPACK: accepted eigenpair residual relative to the operator's norm.
ARPACK_RTOL = 1e-6

#: Largest side of a dense matrix the package forms (and the largest
#: number of states of a dense ``control.StateSpace``); overridable per
#: call with ``dense_limit=``.
DENSE_LIMIT = 3000

#: ``method="auto"`` spectral routines use dense LAPACK up to this size.
AUTO_DENSE_SIZE = 1500

#: Equal rows of Theorem 3's final-state weights (entries in [0, 1]):
#: ``||u_i - u_j||_inf <= ROW_RTOL *`` the largest row norm.
ROW_RTOL = 1e-9

#: Jordan index: ``||(T11 - c I)^q||_2 <= NILPOTENT_RTOL * ||M||_2^q`` ends
#: the powers (:func:`nilpotency_index`).
NILPOTENT_RTOL = 1e-8

#: Riccati solution check (:func:`riccati_residual`): relative residual.
RICCATI_RTOL = 1e-8

#: A time grid is uniform when every step is within ``GRID_RTOL * h`` of
#: the mean step ``h`` (:func:`uniform_step`).
GRID_RTOL = 1e-10

#: Krylov: the small exponential ``e^{tau H} e_1`` is evaluated by an
#: eigendecomposition ``H = W diag(mu) W^-1`` only when
#: ``cond(W) * eps <= KRYLOV_EIG_SAFETY * rtol`` (its round-off then stays a
#: hundredth of the accuracy target), else by ``expm`` per time.
KRYLOV_EIG_SAFETY = 0.01

#: ``simulate(method="modal")`` needs ``cond(V) <= MODAL_COND_LIMIT`` for
#: the eigenvectors ``V`` of ``L`` (its error is about ``cond(V) eps``).
MODAL_COND_LIMIT = 1e5

#: Measured crossovers of ``simulate(method="auto")`` (see
#: :func:`simulation_route`): python-control's dense ``initial_response``
#: is faster than the Krylov integrator only for ``lo <= n L <= hi``
#: states on a uniform grid.  Measured with ``benchmarks/
#: measure_simulate_crossover.py`` (1-state agents, harmonic oscillators
#: n = 2, a 3-state agent, a 6-state chain of oscillators; 1001 points on
#: [0, 20]; L = 2 .. 1000; median CPU time of 7-15 interleaved runs, one
#: BLAS thread): up to 20 states one exact Krylov window (the whole space,
#: ``n L <= krylov_dim``) beats python-control's overhead (1.6x at 8-10
#: states, 1.07x at 20, 0.95x at 24); the dense route wins from 24 up to
#: 200 states (n = 2: dense / Krylov time 0.88 at 200, 1.7 at 300; n = 6:
#: 0.82 at 240, 1.2 at 300); above, the Krylov integrator wins by 22x at
#: 1000 and 83x at 2000 states.
AUTO_SIMULATION_STATES = (24, 200)

#: Default ``row_tol`` of ``asymptotic_pattern`` (rows of a spectral
#: projector, relative to its largest row norm).
PATTERN_ROW_RTOL = 1e-7

#: Default ``group_tol`` of ``consensus_groups`` (cluster states relative
#: to the largest agent state).
GROUP_RTOL = 1e-3

#: M-matrix solves of Theorem 3's final states (``graph/_msolve.py``): the
#: normwise backward error ``||b - M x||_inf / (||M||_inf ||x||_inf +
#: ||b||_inf)`` of every strong-component block's solve must be at most this.
SOLVE_RTOL = 1e-12


# ---------------------------------------------------------------------------
# argument check of a tolerance (used by every keyword of the table)
# ---------------------------------------------------------------------------

def check_tol(tol, name, default):
    """Validated nonnegative finite tolerance, or ``default`` for None."""
    import numbers

    from .exceptions import ParameterTypeError

    if tol is None:
        return default
    if isinstance(tol, bool) or not isinstance(tol, numbers.Real):
        raise ParameterTypeError(f"{name} must be a real number, got {type(tol).__name__}")
    tol = float(tol)
    if not math.isfinite(tol) or tol < 0:
        raise ParameterError(f"{name} must be finite and >= 0, got {tol!r}")
    return tol


# ---------------------------------------------------------------------------
# dense-size guard
# ---------------------------------------------------------------------------

def check_dense_size(n, *, what, alternative, dense_limit=None):
    """Raise :class:`DenseTooLargeError` if a dense ``n x n`` object exceeds the limit.

    The one guard of every dense route (eigenvalues, state matrices,
    ``Pi``); the message names the size, the memory and the alternative.
    """
    limit = DENSE_LIMIT if dense_limit is None else int(dense_limit)
    if n > limit:
        gib = n * n * 8 / 2**30
        raise DenseTooLargeError(
            f"{what} would form a dense {n} x {n} matrix ({gib:.2g} GiB), above "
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


# ---------------------------------------------------------------------------
# Hurwitz and Schur
# ---------------------------------------------------------------------------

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
    tol = HURWITZ_RTOL if tol is None else tol
    Ms = np.asarray(Ms)
    k, m = Ms.shape[0], Ms.shape[-1]
    if k == 0 or m == 0:
        return np.zeros((k, m), complex), np.zeros((k, m))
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
    for j in np.flatnonzero(np.any(margin > base[:, None], axis=1)):
        margin[j] = _holder_cap(mu[j], margin[j], tol, norm[j])
    return mu.astype(complex), margin


def _holder_cap(ev, margin, tol, norm):
    """Cap the margins of clustered eigenvalues (see :func:`eigenvalue_margins`)."""
    margin = margin.copy()
    factor = tol / _EPS
    for i in np.flatnonzero(margin > tol * norm):
        dist = np.abs(ev - ev[i])
        if np.count_nonzero(dist <= margin[i]) <= 1:
            continue                      # isolated: the first-order bound holds
        for k in range(2, ev.size + 1):
            cap = factor * _EPS ** (1.0 / k) * norm
            if cap >= margin[i]:
                break
            if np.count_nonzero(dist <= cap) >= k:
                margin[i] = cap
                break
    return margin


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


def is_hurwitz(M, tol=None):
    """Whether ``M`` is Hurwitz under :func:`hurwitz_margin`'s rule."""
    return hurwitz_margin(M, tol)[0]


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


# ---------------------------------------------------------------------------
# zero eigenvalues: by count, never by threshold
# ---------------------------------------------------------------------------

def deflate_zeros(eigenvalues, count):
    """Split ``eigenvalues`` into the ``count`` nearest 0 and the others.

    Lemma 1 gives the multiplicity of the zero eigenvalue exactly; the
    ``count`` computed eigenvalues of smallest modulus are those zeros.

    Returns
    -------
    zero_index, other_index : int ndarrays
        Positions in ``eigenvalues`` (the others in their original order).
    """
    ev = np.asarray(eigenvalues).ravel()
    zero = deflate_zeros_grouped(ev, np.zeros(ev.size, dtype=np.intp), [int(count)])
    return np.flatnonzero(zero), np.flatnonzero(~zero)


def deflate_zeros_grouped(eigenvalues, groups, counts):
    """:func:`deflate_zeros` in every group at once (one count per block).

    ``groups[k]`` is the block of ``eigenvalues[k]`` (``0..G-1``); in block
    ``g`` the ``counts[g]`` eigenvalues of smallest modulus (ties by
    position) are the zeros.  Returns a boolean mask, True at the zeros.
    Used with the strong-component blocks of a Laplacian, whose zero counts
    Lemma 1 gives block by block.
    """
    ev = np.asarray(eigenvalues).ravel()
    groups = np.asarray(groups, dtype=np.intp).ravel()
    counts = np.asarray(counts, dtype=np.intp).ravel()
    sizes = np.bincount(groups, minlength=counts.size)[:counts.size]
    bad = (counts < 0) | (counts > sizes)
    if bad.any() or groups.size != ev.size:
        g = int(np.flatnonzero(bad)[0]) if bad.any() else 0
        raise ParameterError(f"cannot deflate {int(counts[g])} zero eigenvalue(s) from "
                             f"{int(sizes[g])} eigenvalue(s)")
    order = np.lexsort((np.arange(ev.size), np.abs(ev), groups))
    starts = np.r_[0, np.cumsum(sizes)[:-1]].astype(np.intp)
    rank = np.empty(ev.size, dtype=np.intp)
    rank[order] = np.arange(ev.size) - starts[groups[order]]
    return rank < counts[groups]


def algebraic_zero_count(eigenvalues, scale, zero_tol=None):
    """Cross-check count: eigenvalues with ``|lambda| <= zero_tol * scale``.

    ``scale`` is the 1-norm of the block the eigenvalues belong to.
    """
    zero_tol = ZERO_RTOL if zero_tol is None else zero_tol
    ev = np.asarray(eigenvalues)
    return int(np.count_nonzero(np.abs(ev) <= zero_tol * scale))


# ---------------------------------------------------------------------------
# equal values: canonical groups
# ---------------------------------------------------------------------------

def linked_groups(n, pairs):
    """Canonical groups (connected components) of ``range(n)`` joined by ``pairs``.

    Each group sorted, groups ordered by their smallest member.

    Examples
    --------
    >>> linked_groups(5, [(3, 1), (4, 0)])
    ((0, 4), (1, 3), (2,))
    """
    n = int(n)
    if n == 0:
        return ()
    pairs = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    G = sp.csr_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, lab = csgraph.connected_components(G, directed=False)
    return groups_from_labels(lab)


def groups_from_labels(labels):
    """Canonical groups from one label per item (same form as :func:`linked_groups`)."""
    lab = np.asarray(labels)
    n = lab.size
    if n == 0:
        return ()
    order = np.lexsort((np.arange(n), lab))
    bounds = np.r_[0, np.flatnonzero(lab[order][1:] != lab[order][:-1]) + 1, n]
    if bounds.size == n + 1:                 # every item alone
        return tuple(zip(range(n)))
    # disjoint sorted groups: ordered by their smallest (first) member
    rank = np.argsort(order[bounds[:-1]], kind="stable")
    flat, lo, hi = order.tolist(), bounds[:-1][rank].tolist(), bounds[1:][rank].tolist()
    return tuple(tuple(flat[a:b]) for a, b in zip(lo, hi))


def labels_from_groups(groups, n):
    """Inverse of :func:`groups_from_labels`: group index of each item."""
    lab = np.empty(int(n), dtype=np.intp)
    for g, members in enumerate(groups):
        lab[list(members)] = g
    return lab


def _candidate_pairs(points, radius):
    """Candidate pairs ``(i, j)`` of rows within ``radius``.

    Rows are projected on a fixed pseudo-random direction ``u`` with
    ``||u||_1 = 1``; since ``|u . (x - y)| <= ||x - y||_inf <= ||x - y||_2``,
    every pair within ``radius`` (in either norm) has projections within
    ``radius``: the returned pairs are a superset, to be checked exactly.
    """
    n = points.shape[0]
    rng = np.random.default_rng(0x5EED)
    u = rng.standard_normal(points.shape[1])
    u /= np.abs(u).sum()                 # |u . x| <= ||x||_inf
    p = points @ u
    order = np.argsort(p, kind="stable")
    ps = p[order]
    out = []
    # window: for each i, the run of j > i with ps[j] - ps[i] <= radius
    hi = np.searchsorted(ps, ps + radius, side="right")
    for k in range(1, int((hi - np.arange(n)).max(initial=1))):
        ok = np.arange(n) + k < hi
        if not ok.any():
            break
        i = np.flatnonzero(ok)
        out.append(np.column_stack([order[i], order[i + k]]))
    if not out:
        return np.zeros((0, 2), dtype=np.intp)
    return np.concatenate(out)


def _unique_rows(X):
    """``np.unique(X, axis=0, return_inverse=True)`` by one lexicographic sort
    (the same rows, order and inverse; several times faster on many rows)."""
    o = np.lexsort(X.T[::-1])
    Xs = X[o]
    new = np.r_[True, np.any(Xs[1:] != Xs[:-1], axis=1)]
    inv = np.empty(X.shape[0], dtype=np.intp)
    inv[o] = np.cumsum(new) - 1
    return Xs[new], inv


def group_close(points, atol, *, norm="inf"):
    """Single-linkage groups of rows of ``points`` within ``atol``.

    Rows ``i`` and ``j`` are linked when ``||points[i] - points[j]|| <=
    atol`` (``norm`` ``"inf"`` or ``"2"``); groups are the connected
    components, in the canonical form of :func:`linked_groups`.  Complex
    rows are compared as their real and imaginary parts side by side.
    Callers choose ``atol`` relative to their quantity (see the table).
    """
    X = np.asarray(points)
    if X.ndim == 1:
        X = X[:, None]
    if np.iscomplexobj(X):
        X = np.concatenate([X.real, X.imag], axis=1)
    X = np.asarray(X, dtype=float)
    n = X.shape[0]
    if n == 0:
        return ()
    if X.shape[1] == 0:
        return (tuple(range(n)),)
    # identical rows are one group whatever atol: collapse them first, so a
    # large group of equal rows costs O(n log n), not O(n^2) candidate pairs
    U, inv = _unique_rows(X)
    # |u . (x - y)| <= ||u||_1 ||x - y||_inf = ||x - y||_inf <= ||x - y||_2
    cand = _candidate_pairs(U, atol)
    if cand.size:
        D = U[cand[:, 0]] - U[cand[:, 1]]
        d = np.abs(D).max(axis=1) if norm == "inf" else np.linalg.norm(D, axis=1)
        cand = cand[d <= atol]
    first = np.full(U.shape[0], -1, dtype=np.intp)
    first[inv[::-1]] = np.arange(n)[::-1]                 # one row of each unique row
    same = np.column_stack([np.arange(n), first[inv]])
    return linked_groups(n, np.concatenate([same, first[cand].reshape(-1, 2)]))


def eigenvalue_condition(M, eigenvalues=None):
    """Eigenvalues of ``M`` and their reciprocal condition numbers ``s_i``.

    ``s_i = |y_i^H x_i| / (||y_i|| ||x_i||)`` with ``x_i``, ``y_i`` the right
    and left eigenvectors (``scipy.linalg.eig``); small ``s_i`` means an
    ill-conditioned (nearly defective) eigenvalue.
    """
    import scipy.linalg as sla

    M = np.asarray(M)
    if M.size == 0:
        return np.zeros(0, complex), np.zeros(0)
    w, vl, vr = sla.eig(M, left=True, right=True)
    num = np.abs(np.sum(vl.conj() * vr, axis=0))
    den = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(den > 0, num / den, 0.0)
    return w.astype(complex), s


def _cap_defective_errors(ev, err, norm):
    """The Hoelder cap of :func:`eigenvalue_groups` (see there): for an
    eigenvalue whose first-order disk holds other computed eigenvalues, the
    smallest ``k >= 2`` whose disk of radius ``100 eps^(1/k) norm`` holds at
    least ``k`` of them (itself included) -- a cluster of ``k`` eigenvalues
    as close as a ``k``-fold defective one computed in double precision."""
    err = err.copy()
    floor = EIG_COND_FACTOR * _EPS * norm
    for i in np.flatnonzero(err > floor):
        d = np.abs(ev - ev[i])
        if np.count_nonzero(d <= err[i]) <= 1:
            continue                      # isolated: the first-order bound holds
        for k in range(2, ev.size + 1):
            cap = EIG_COND_FACTOR * _EPS ** (1.0 / k) * norm
            if cap >= err[i]:
                break
            if np.count_nonzero(d <= cap) >= k:
                err[i] = cap
                break
    return err


def eigenvalue_groups(eigenvalues, condition, norm, *, cluster_tol=None):
    """Groups of computed eigenvalues that are numerically one eigenvalue.

    ``lambda_i`` and ``lambda_j`` are equal when ``|lambda_i - lambda_j| <=
    cluster_tol * max(|lambda_i|, |lambda_j|) + 100 eps norm (1/s_i +
    1/s_j)`` -- relative to their own magnitude and to their first-order
    error bounds (``s`` the reciprocal condition numbers of
    :func:`eigenvalue_condition`, ``norm`` the Frobenius norm of the
    matrix), so a defective eigenvalue, computed as a tight cluster of
    ill-conditioned ones, is one group, while well-conditioned distinct
    eigenvalues stay apart at every scale.  Single linkage.

    The first-order bound ``eps norm / s`` overstates the error of a
    defective eigenvalue whose copies came out (nearly) equal, with ``s``
    near ``eps`` (it would then reach every eigenvalue of the matrix): an
    eigenvalue whose first-order disk holds other computed eigenvalues
    belongs to a cluster of some algebraic multiplicity ``k``, whose
    perturbation is of order ``eps^(1/k) norm`` (Hoelder): its error is
    capped at ``100 eps^(1/k) norm`` for the smallest ``k >= 2`` whose
    disk of that radius holds at least ``k`` computed eigenvalues.
    """
    rtol = EIG_RTOL if cluster_tol is None else cluster_tol
    ev = np.asarray(eigenvalues, dtype=complex).ravel()
    n = ev.size
    if n == 0:
        return ()
    s = np.asarray(condition, dtype=float).ravel()
    with np.errstate(divide="ignore"):
        err = np.where(s > 0, EIG_COND_FACTOR * _EPS * float(norm) / s, np.inf)
    err = np.where(np.isfinite(err), err, float(norm) if norm > 0 else 0.0)
    err = _cap_defective_errors(ev, err, float(norm))
    mag = np.abs(ev)
    radius = float(2 * err.max() + rtol * mag.max())
    cand = _candidate_pairs(np.column_stack([ev.real, ev.imag]), radius)
    if cand.size:
        i, j = cand[:, 0], cand[:, 1]
        ok = np.abs(ev[i] - ev[j]) <= rtol * np.maximum(mag[i], mag[j]) + err[i] + err[j]
        cand = cand[ok]
    return linked_groups(n, cand)


# ---------------------------------------------------------------------------
# Assumption 1: the per-pair rule
# ---------------------------------------------------------------------------

def spread_exceeds(vmin, vmax, eep_tol=None):
    """Assumption 1 rule: ``vmax - vmin > eep_tol * max(|vmin|, |vmax|)``.

    ``vmin`` and ``vmax`` are the smallest and largest in-weight from
    cluster j over the nodes of cluster i (nonnegative; a node without an
    edge from ``C_j`` counts 0).  Relative to the compared in-weights only,
    so heavy edges elsewhere can neither mask a violation nor create one.
    Vectorized over arrays of pairs.
    """
    eep_tol = EEP_RTOL if eep_tol is None else eep_tol
    vmin = np.asarray(vmin, dtype=float)
    vmax = np.asarray(vmax, dtype=float)
    return (vmax - vmin) > eep_tol * np.maximum(np.abs(vmin), np.abs(vmax))


def split_sorted_runs(segment, values, rtol):
    """Cut points of sorted values within segments under the relative rule.

    ``segment`` and ``values`` are sorted by ``(segment, value)``; a new run
    starts at a new segment or where ``values[k] - values[k-1] >
    rtol * max(|values[k-1]|, |values[k]|)`` (consecutive values; the
    Assumption-1 rule applied to neighbours).  Returns a boolean array,
    True where a run starts.
    """
    segment = np.asarray(segment)
    values = np.asarray(values, dtype=float)
    cut = np.empty(values.size, dtype=bool)
    if values.size == 0:
        return cut
    cut[0] = True
    cut[1:] = (segment[1:] != segment[:-1]) | spread_exceeds(values[:-1], values[1:], rtol)
    return cut


# ---------------------------------------------------------------------------
# the paper's bound 1 / (2 x)
# ---------------------------------------------------------------------------

def coupling_bound(x):
    """The bounds (17) and (23): ``1 / (2 x)`` for ``x`` = ``min Re lambda(L-hat)``
    or ``lambda_underline``.

    ``x = inf`` (empty spectrum: nothing to stabilize) gives 0.0; ``x <= 0``
    (a zero eigenvalue, known exactly from Lemma 1) gives ``inf`` (no
    coupling strength works); otherwise ``1 / (2 x)``.
    """
    x = float(x)
    if math.isnan(x):
        raise ParameterError("the bound 1/(2x) is undefined for x = nan")
    if x == math.inf:
        return 0.0
    if x <= 0:
        return math.inf
    return 1.0 / (2.0 * x)


# ---------------------------------------------------------------------------
# the Riccati equation (16)
# ---------------------------------------------------------------------------

def riccati_residual(A, B, Q, R, P):
    """Relative residual of ``A^T P + P A - P B R^-1 B^T P + Q = 0``.

    ``||residual||_F / (2 ||A^T P||_F + ||P B R^-1 B^T P||_F + ||Q||_F)``:
    relative to the scale of the terms, so a solution accurate to
    round-off gives about ``eps`` whatever the units of ``A`` and ``Q``
    (compared with :data:`RICCATI_RTOL`).  ``nan`` for a non-finite ``P``.
    """
    A, B, Q, R, P = (np.asarray(X, dtype=float) for X in (A, B, Q, R, P))
    if not np.all(np.isfinite(P)):
        return math.nan
    AtP = A.T @ P
    PBRBP = P @ B @ np.linalg.solve(R, B.T @ P)
    res = AtP + AtP.T - PBRBP + Q
    scale = 2 * np.linalg.norm(AtP) + np.linalg.norm(PBRBP) + np.linalg.norm(Q)
    return float(np.linalg.norm(res) / scale) if scale > 0 else 0.0


# ---------------------------------------------------------------------------
# time grids and the simulation route
# ---------------------------------------------------------------------------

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


def simulation_route(n_states, uniform, *, dense_limit=None):
    """``"initial_response"`` or ``"krylov"`` for ``simulate(method="auto")``.

    The dense python-control route when the grid is ``uniform`` and the
    closed loop has ``lo <= n_states <= hi`` states
    (:data:`AUTO_SIMULATION_STATES`, never above ``dense_limit``); the
    restarted Krylov integrator otherwise: it is faster outside that
    measured range, and the only route for non-uniform grids.
    """
    lo, hi = AUTO_SIMULATION_STATES
    if dense_limit is not None:
        hi = min(hi, int(dense_limit))
    return "initial_response" if uniform and lo <= n_states <= hi else "krylov"


# ---------------------------------------------------------------------------
# strong and source components (Lemma 1(c))
# ---------------------------------------------------------------------------

def _as_csr(W):
    return W if isinstance(W, sp.csr_array) else sp.csr_array(W)


def strong_components(W):
    """Strong components of the digraph with in-adjacency ``W`` (``W[l, k]``:
    edge k -> l): ``(n_components, labels)``, O(V + E) by csgraph."""
    n, labels = csgraph.connected_components(_as_csr(W), directed=True,
                                             connection="strong")
    return int(n), labels.astype(np.intp, copy=False)


def source_components(W, labels=None, n_components=None):
    """Which strong components receive no edge from another one (the
    sources of the condensation); ``(n_components,)`` bool array."""
    W = _as_csr(W)
    if labels is None:
        n_components, labels = strong_components(W)
    target = labels[np.repeat(np.arange(W.shape[0]), np.diff(W.indptr))]
    source = labels[W.indices]
    has_in = np.zeros(n_components, dtype=bool)
    has_in[target[target != source]] = True
    return ~has_in


def first_node_of(labels, components):
    """The smallest node index of each listed component."""
    labels = np.asarray(labels)
    n_comp = int(labels.max()) + 1 if labels.size else 0
    first = np.full(n_comp, -1, dtype=np.intp)
    idx = np.arange(labels.size)[::-1]
    first[labels[idx]] = idx
    return first[np.asarray(components, dtype=np.intp)]


def topological_components(W):
    """Strong components numbered in a topological order of the condensation.

    Returns ``(n_components, labels)`` with every edge k -> l between
    components going from a smaller to a larger label, so that ``L`` (and
    any matrix with ``W``'s pattern) permuted by ``argsort(labels)`` is block
    lower triangular with the strong components as diagonal blocks.
    """
    W = _as_csr(W)
    n, lab = strong_components(W)
    if n <= 1:
        return n, lab
    rows = np.repeat(np.arange(W.shape[0]), np.diff(W.indptr))
    a, b = lab[W.indices], lab[rows]                 # component edge a -> b
    keep = a != b
    C = sp.csr_array((np.ones(int(keep.sum())), (a[keep], b[keep])), shape=(n, n))
    C.sum_duplicates()
    indeg = np.diff(sp.csc_array(C).indptr).astype(np.int64)
    order = np.empty(n, dtype=np.intp)
    frontier = np.flatnonzero(indeg == 0)
    pos = 0
    Cp, Ci = C.indptr, C.indices
    while frontier.size:
        order[pos:pos + frontier.size] = frontier
        pos += frontier.size
        starts, ends = Cp[frontier], Cp[frontier + 1]
        counts = ends - starts
        if counts.sum() == 0:
            break
        idx = np.repeat(starts - np.r_[0, np.cumsum(counts)[:-1]], counts) + np.arange(counts.sum())
        succ = Ci[idx]
        np.subtract.at(indeg, succ, 1)
        cand = np.unique(succ)
        frontier = cand[indeg[cand] == 0]
    rank = np.empty(n, dtype=np.intp)
    rank[order] = np.arange(n)
    return n, rank[lab]


# ---------------------------------------------------------------------------
# clusterings: the one parser
# ---------------------------------------------------------------------------

def _is_scalar_label(x):
    if isinstance(x, (str, bytes)):
        return True
    try:
        iter(x)
    except TypeError:
        return True
    return False


def is_partition_form(clusters):
    """True if ``clusters`` lists clusters (sequences of nodes), not labels."""
    if isinstance(clusters, np.ndarray):
        return clusters.ndim == 2 or (clusters.dtype == object and clusters.size > 0
                                      and not _is_scalar_label(clusters.flat[0]))
    return len(clusters) > 0 and all(not _is_scalar_label(c) for c in clusters)


def _index_array(members, what):
    try:
        arr = np.asarray(members)
    except ValueError:
        arr = np.asarray(members, dtype=object)
    if arr.ndim != 1:
        raise ClusteringError(f"{what} must be a flat sequence of nodes, got "
                              f"{list(members)[:5]!r}")
    if arr.size and arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and np.all(np.mod(arr, 1) == 0):
            arr = arr.astype(np.intp)
        elif arr.dtype.kind == "b" or arr.dtype == object and any(
                isinstance(x, (bool, np.bool_)) for x in arr.tolist()):
            raise ClusteringError(f"{what} must hold node indices, got booleans "
                                  f"{list(members)[:5]!r}")
        else:
            raise ClusteringError(
                f"{what} must hold integer node indices, got {list(members)[:5]!r}")
    return arr.astype(np.intp)


def parse_clusters(clusters, n, nodes=None, *, name="clusters"):
    """Read a clustering of ``n`` nodes: the one parser of the package.

    Parameters
    ----------
    clusters : sequence of sequences, or sequence of labels
        Either a partition (each cluster a sequence of nodes: indices, or
        node names when ``nodes`` is given) -- clusters keep their order,
        nodes their listed order -- or one hashable label per node: clusters
        are numbered in sorted label order (first appearance when labels
        cannot be sorted), nodes in increasing index.
    n : int
        Number of nodes.
    nodes : sequence, optional
        Node names; a partition may then name nodes.
    name : str
        The argument's name in error messages.

    Returns
    -------
    labels : (n,) int array
        Cluster index of every node.
    order : (n,) int array
        The nodes cluster by cluster (eq. (5)).
    offsets : (N + 1,) int array
        Cluster ``i`` is ``order[offsets[i]:offsets[i + 1]]``.
    names : tuple
        The cluster names: the labels (label form) or ``0..N-1``.

    Raises
    ------
    ClusteringError
        Not a partition: overlap, missing or unknown node, empty cluster,
        wrong number of labels, non-integer index, unhashable label.
    """
    if clusters is None or isinstance(clusters, (str, bytes)):
        raise ClusteringError(
            f"{name} must be a sequence of clusters (each a sequence of nodes) "
            f"or one label per node, got {clusters!r}")
    if isinstance(clusters, Mapping):
        raise ClusteringError(
            f"{name} is a mapping; pass one label per node in node order, or a "
            "list of clusters (each a list of nodes); a {node: label} mapping is "
            "read by ClusteredNetwork.from_networkx")
    try:
        iter(clusters)
    except TypeError:
        raise ClusteringError(
            f"{name} must be a sequence, got {type(clusters).__name__}") from None
    if not isinstance(clusters, np.ndarray):
        clusters = list(clusters)
    if len(clusters) == 0:
        raise ClusteringError(f"{name} is empty; expected a partition of {n} nodes")
    if is_partition_form(clusters):
        return _parse_partition(clusters, n, nodes, name)
    if not isinstance(clusters, np.ndarray) and any(not _is_scalar_label(c)
                                                     for c in clusters):
        raise ClusteringError(f"{name} mixes labels and clusters; pass either one "
                              "label per node or a sequence of node sequences")
    return _parse_labels(clusters, n, name)


def _parse_partition(clusters, n, nodes, name):
    index = None if nodes is None else {v: i for i, v in enumerate(nodes)}
    parts = []
    for c, members in enumerate(clusters):
        members = list(members)
        if not members:
            raise ClusteringError(f"{name}[{c}] is empty; clusters must be non-empty")
        if index is not None:
            unknown = [v for v in members if v not in index]
            if unknown:
                raise ClusteringError(
                    f"{name}[{c}] names node(s) not in the graph: {unknown[:5]!r}")
            members = [index[v] for v in members]
        parts.append(_index_array(members, f"{name}[{c}]"))
    order = np.concatenate(parts)
    bad = (order < 0) | (order >= n)
    if bad.any():
        raise ClusteringError(
            f"{name} names node(s) {np.unique(order[bad])[:10].tolist()} that do not "
            f"exist (the network has nodes 0..{n - 1})")
    count = np.bincount(order, minlength=n)
    if (count > 1).any():
        dup = np.flatnonzero(count > 1)
        raise ClusteringError(
            f"{name} overlap: node(s) {dup[:10].tolist()} belong to more than one "
            "cluster (or are listed twice)")
    if (count == 0).any():
        miss = np.flatnonzero(count == 0)
        more = f" and {miss.size - 10} more" if miss.size > 10 else ""
        raise ClusteringError(
            f"{name} miss node(s) {miss[:10].tolist()}{more}; every agent must "
            "belong to exactly one cluster")
    sizes = np.array([p.size for p in parts])
    offsets = np.r_[0, np.cumsum(sizes)].astype(np.intp)
    labels = np.empty(n, dtype=np.intp)
    labels[order] = np.repeat(np.arange(len(parts)), sizes)
    return labels, order.astype(np.intp), offsets, tuple(range(len(parts)))


def _parse_labels(clusters, n, name):
    if len(clusters) != n:
        raise ClusteringError(
            f"{name} as labels must have one label per agent ({n}), got "
            f"{len(clusters)}; to list clusters, pass a sequence of node sequences")
    if isinstance(clusters, np.ndarray):
        arr = clusters
    else:
        try:
            arr = np.asarray(clusters)
        except ValueError:
            arr = np.array(clusters, dtype=object)
    fast = arr.ndim == 1 and (
        arr.dtype.kind in "iub"
        or (arr.dtype.kind in "US" and (isinstance(clusters, np.ndarray)
                                       or all(isinstance(c, str) for c in clusters))))
    if fast:
        uniq, inv = np.unique(arr, return_inverse=True)
        labels = inv.ravel().astype(np.intp)
        names = tuple(uniq.tolist())
    else:
        items = clusters.tolist() if isinstance(clusters, np.ndarray) else list(clusters)
        try:
            uniq = sorted(set(items))
        except TypeError:           # unhashable or not mutually sortable
            uniq = None
        if uniq is not None:
            rank = {c: i for i, c in enumerate(uniq)}
            labels = np.fromiter((rank[c] for c in items), dtype=np.intp, count=n)
            names = tuple(uniq)
        else:
            mapping = {}
            try:
                labels = np.fromiter((mapping.setdefault(c, len(mapping)) for c in items),
                                     dtype=np.intp, count=n)
            except TypeError as exc:
                raise ClusteringError(f"{name} labels must be hashable: {exc}") from None
            names = tuple(mapping)
    order = np.argsort(labels, kind="stable").astype(np.intp)
    sizes = np.bincount(labels)
    offsets = np.r_[0, np.cumsum(sizes)].astype(np.intp)
    return labels, order, offsets, names


# ---------------------------------------------------------------------------
# per-network memo (modules never write into a network's state)
# ---------------------------------------------------------------------------

class NetworkMemo:
    """Results an algorithm module keeps per network, keyed by arguments.

    A module owns its memo (``_memo = NetworkMemo()``); entries live as long
    as the network (weak keys), so nothing is written into the network.
    """

    def __init__(self):
        self._store = weakref.WeakKeyDictionary()

    def get(self, net, key, compute):
        d = self._store.get(net)
        if d is None:
            d = self._store[net] = {}
        if key not in d:
            d[key] = compute()
        return d[key]


# ===========================================================================
# phase B (issues 12, 13: inputs and discrete time in the simulator) --
# added block: sampled time grids and the routes of simulate(dt=h) and of
# simulate with an exogenous input
# ===========================================================================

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


#: Measured crossover of ``simulate(dt=h, method="auto")`` (see
#: :func:`discrete_route`): python-control's dense ``initial_response`` /
#: ``forced_response`` (``scipy.signal.dlsim``, a Python loop of dense
#: ``(n L)^2`` products) against the recursion ``x(k+1) = M x(k)`` with the
#: sparse Kronecker operator.  ``(lo, hi)``: the dense route is faster
#: only for ``lo <= n L <= hi`` states on a uniform grid.  Measured with
#: ``benchmarks/measure_simulate_crossover.py --discrete`` (agents n = 1,
#: 2, 3, 6 sampled by ``control.c2d``, 1000 steps, one BLAS thread): dense
#: / recursion time 0.6-0.75 up to 60 states, 0.94-0.99 at 90-100, 1.4 at
#: 150-180, 7 at 400, 85 at 2000.
AUTO_DISCRETE_STATES = (1, 100)

#: Measured crossover of ``simulate(U=..., method="auto")`` with an
#: exogenous input (see :func:`forced_route`): python-control's dense
#: ``forced_response`` against the Krylov integrator with the input's
#: coefficients appended to the Arnoldi block.  ``(lo, hi)`` as for
#: :data:`AUTO_SIMULATION_STATES`.  Measured with
#: ``benchmarks/measure_simulate_crossover.py --inputs`` (an input per
#: agent, ``sin(w_l t)``: a new linear piece at every one of the 1001 time
#: points, the Krylov integrator's worst case; n = 1, 2, 3, 6; one BLAS
#: thread): dense / Krylov time 0.02 at 20 states, 0.12 at 200, 0.57 at
#: 400, 1.0 at 500 (n = 2) and 1.05 at 600 (n = 6), 4.8 at 1000, 9.3 at
#: 1400 (and 15x at 2000 in ``bench_simulation.py``).
AUTO_FORCED_STATES = (1, 500)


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


# ===========================================================================
# issue 13 (discrete time): the residual of the discrete Riccati equation
# ===========================================================================

def dare_residual(A, B, Q, R, P):
    """Relative residual of the discrete Riccati equation
    ``A^T P A - P - A^T P B (R + B^T P B)^-1 B^T P A + Q = 0``.

    ``||residual||_F`` over the sum of the Frobenius norms of the four terms
    (so at least ``||P||_F``): a solution accurate to round-off gives about
    ``eps`` whatever the units (compared with :data:`RICCATI_RTOL`);
    ``nan`` for a non-finite ``P``.
    """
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
