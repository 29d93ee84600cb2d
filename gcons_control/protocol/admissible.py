r"""Exact coupling sets, beyond the paper's bounds.

Liu & Wong give *sufficient* coupling strengths for the Riccati gain
``K = B^T P`` of eq. (16): ``delta >= 1 / (2 min Re lambda(L-hat))``
(eq. (17), Theorem 1) for group consensus, and ``delta >= 1 / (2
lambda_underline)`` (eq. (23), Theorem 3) for the final states of eq. (24).
The conditions behind them are exact: by the Kronecker argument of the proof
of Theorem 1, group consensus holds iff ``A - delta lambda BK`` is Hurwitz
for every ``lambda`` in ``sigma(L-hat)`` (error system (9)).  This module
computes, for any gain ``K``,

* :func:`admissible_coupling` -- the exact sets of ``delta > 0`` for which
  every mode is Hurwitz, as finite unions of open intervals, over
  ``sigma(L-hat)`` (group consensus) and over the nonzero eigenvalues of
  ``L`` (the final-state pattern of Theorem 3), set beside the paper's
  bounds;
* :func:`mode_coupling_set` -- the same for one eigenvalue ``lambda``.

The consensus region of the same modes, ``{sigma : A - sigma BK Hurwitz}``,
is :func:`gcons_control.protocol.region.consensus_region`.

The boundaries are exact, not a grid; a coupling that double precision
cannot decide in the agent's realization is reported in ``.uncertain``
(with a ``PrecisionWarning``), never guessed, and a change of state units
changes no set (algorithm and cost: ``docs/architecture.md``,
*Algorithms*; tolerances: :mod:`gcons_control._tolerances`).

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs", eqs. (9), (16), (17), (23); Theorems 1 and 3.

Z. Li, Z. Duan, G. Chen and L. Huang, "Consensus of multiagent systems and
synchronization of complex networks: a unified viewpoint", IEEE Trans.
Circuits Syst. I 57(1):213-224, 2010 (the consensus region).
"""

import math
import numbers
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla


from .. import _grouping, _stability, _tolerances
from .._memo import NetworkMemo
from .._progress import honours_progress, progress_bar
from .._validation import (
    check_network,
    check_progress,
    check_tol,
    is_discrete,
    warn_if_stable,
)
from .._results import Result, fmt as _fmt, fmt_complex as _fmt_complex
from ..exceptions import (DenseTooLargeError, ParameterError, ParameterTypeError,
                          PrecisionWarning)
from ..graph import spectral as _spectral  # the strong-component blocks
from .agent import agent_arguments
from ._spectra import distinct_modes, paper_bounds

__all__ = [
    "CouplingIntervals",
    "ModeCouplingSet",
    "AdmissibleSet",
    "AdmissibleCoupling",
    "admissible_coupling",
    "mode_coupling_set",
]

#: Candidates above ``DELTA_SEARCH_RANGE * d_scale`` are not searched, with
#: ``d_scale = ||A||_2 / (|lambda| ||BK||_2)``: there the Hurwitz
#: test's relative tolerance and the QZ's infinite eigenvalues (``P_1`` is
#: singular whenever ``n_u < n``) are no longer distinguishable from
#: crossings.
DELTA_SEARCH_RANGE = 1e6

#: Generalized eigenvalues with ``|Im d| <= NEAR_REAL_RTOL |d|`` are also
#: tried (refined, then kept only when the mode confirms a crossing there).
NEAR_REAL_RTOL = 0.05

#: Refined candidates within this relative distance are one crossing.
_MERGE_RTOL = 1e-9


# ---------------------------------------------------------------------------
# argument checks (the shared ones are in gcons_control._validation)
# ---------------------------------------------------------------------------

def _check_eigenvalue(lam, name="lam"):
    if isinstance(lam, np.ndarray) and lam.ndim == 0:
        lam = lam.item()
    if isinstance(lam, (bool, np.bool_)) or not isinstance(lam, numbers.Number):
        raise ParameterTypeError(f"{name} must be a (complex) number, got "
                        f"{type(lam).__name__}")
    lam = complex(lam)
    if not (math.isfinite(lam.real) and math.isfinite(lam.imag)):
        raise ParameterError(f"{name} must be finite, got {lam!r}")
    return lam


# ---------------------------------------------------------------------------
# interval sets
# ---------------------------------------------------------------------------

@dataclass(frozen=True, repr=False)
class CouplingIntervals(Result):
    """A finite union of disjoint open intervals of ``(0, inf)``.

    Attributes
    ----------
    intervals : tuple of (float, float)
        Sorted, disjoint open intervals ``(lo, hi)`` with ``0 <= lo < hi <=
        inf``; ``()`` is the empty set.  All endpoints are excluded: at a
        finite endpoint a mode has an eigenvalue on the imaginary axis.

    Examples
    --------
    >>> s = CouplingIntervals(((0.5, 2.0), (3.0, math.inf)))
    >>> print(s)
    (0.5, 2) U (3, inf)
    >>> 1.0 in s, 2.0 in s, 10.0 in s
    (True, False, True)
    >>> print(s.intersection(CouplingIntervals(((1.0, 4.0),))))
    (1, 2) U (3, 4)
    """

    intervals: tuple = ()

    _repr_fields = ("intervals",)

    def __post_init__(self):
        ivs = tuple((float(lo), float(hi)) for lo, hi in self.intervals)
        for lo, hi in ivs:
            if not (0 <= lo < hi) or math.isnan(hi):
                raise ParameterError(f"invalid open interval ({lo}, {hi})")
        for (_, h1), (l2, _) in zip(ivs, ivs[1:]):
            if l2 < h1:
                raise ParameterError("intervals must be sorted and disjoint")
        object.__setattr__(self, "intervals", ivs)

    def __contains__(self, delta):
        d = float(delta)
        return any(lo < d < hi for lo, hi in self.intervals)

    def contains(self, deltas):
        """Vectorized membership: boolean array of ``deltas``' shape."""
        d = np.asarray(deltas, dtype=float)
        out = np.zeros(d.shape, dtype=bool)
        for lo, hi in self.intervals:
            out |= (d > lo) & (d < hi)
        return out

    def __iter__(self):
        return iter(self.intervals)

    def __len__(self):
        return len(self.intervals)

    @property
    def is_empty(self):
        """True for the empty set."""
        return not self.intervals

    @property
    def infimum(self):
        """``inf`` of the set (``nan`` when empty)."""
        return self.intervals[0][0] if self.intervals else math.nan

    @property
    def supremum(self):
        """``sup`` of the set (``inf`` when unbounded, ``nan`` when empty)."""
        return self.intervals[-1][1] if self.intervals else math.nan

    @property
    def is_bounded(self):
        """True when the set is empty or bounded above."""
        return not self.intervals or math.isfinite(self.intervals[-1][1])

    def intersection(self, other):
        """Intersection with another :class:`CouplingIntervals`."""
        out, i, j = [], 0, 0
        a, b = self.intervals, other.intervals
        while i < len(a) and j < len(b):
            lo = max(a[i][0], b[j][0])
            hi = min(a[i][1], b[j][1])
            if lo < hi:
                out.append((lo, hi))
            if a[i][1] < b[j][1]:
                i += 1
            else:
                j += 1
        return CouplingIntervals(tuple(out))

    def __str__(self):
        if not self.intervals:
            return "empty"
        return " U ".join(f"({_fmt(lo)}, {_fmt(hi)})" for lo, hi in self.intervals)

    def _to_dict(self, d):
        d["text"] = str(self)
        return d


# ---------------------------------------------------------------------------
# one mode
# ---------------------------------------------------------------------------

@dataclass(frozen=True, repr=False)
class ModeCouplingSet(Result):
    """``{delta > 0 : A - delta lambda BK Hurwitz}`` for one eigenvalue.

    Attributes
    ----------
    eigenvalue : complex
        ``lambda`` (for a conjugate pair, the member with ``Im > 0``; the
        other member has the same set).
    multiplicity : int
        How many eigenvalues of the spectrum this mode stands for (both
        members of a conjugate pair included).
    set : CouplingIntervals
        The exact set, open intervals.
    crossings : tuple of float
        Finite positive endpoints of ``set``: there ``A - delta lambda BK``
        has an eigenvalue on the imaginary axis.
    candidates : tuple of float
        Every filtered, refined candidate (crossings and spurious ones).
    method : str
        ``"pencil"`` or ``"constant"`` (``lambda = 0`` or ``BK = 0``: ``M``
        does not depend on ``delta``).
    uncertain : CouplingIntervals
        Couplings that double precision cannot decide in the given
        realization: the mode has an eigenvalue within its own error bound
        of the boundary there (empty for a well-conditioned realization,
        apart from the endpoints themselves).  Not part of ``set``.
    """

    eigenvalue: complex
    multiplicity: int
    set: CouplingIntervals
    crossings: tuple
    candidates: tuple
    method: str
    uncertain: CouplingIntervals = field(default_factory=CouplingIntervals)

    _repr_fields = ("eigenvalue", "multiplicity", "set")

    @property
    def intervals(self):
        """``self.set.intervals``."""
        return self.set.intervals

    def __contains__(self, delta):
        return delta in self.set

    def __str__(self):
        return (f"lambda = {_fmt_complex(self.eigenvalue)} (x{self.multiplicity}): "
                f"{self.set}" + (f" (undecided in double precision: {self.uncertain})"
                                 if self.uncertain else ""))



def _balanced_agent(A, B, K):
    """:func:`gcons_control._stability.balanced_agent` (the realization every
    decision about a mode is taken in)."""
    return _stability.balanced_agent(A, B, K)


def _delta_scale(A, BK, lam):
    """``||A||_2 / (|lambda| ||BK||_2)`` in the balanced realization: the
    coupling where the two terms of ``A - d lambda BK`` are of one size
    (``1 / (|lambda| ||BK||)`` for ``A = 0``, whose modes scale with
    ``d``); it places the interior test points and the search range, and
    moves with every scaling of the weights or of the agents' time."""
    g = abs(lam) * np.linalg.norm(BK, 2)
    a = np.linalg.norm(A, 2)
    return (a if a > 0 else 1.0) / g


def _root_at_zero(A, G, d, tol, discrete):
    """Whether the candidate ``d`` is the root ``d = 0`` of a boundary
    eigenvalue of ``A``: ``A`` has an eigenvalue within its own error margin
    of the boundary, and the eigenvalue of ``A - d G`` nearest the boundary
    lies within the two error margins of it (relative to the eigenvalues'
    own error bounds, :func:`gcons_control._stability.eigenvalue_margins`,
    not to a norm)."""
    mu0, m0 = _stability.eigenvalue_margins(A[None], tol)
    mu0, m0 = mu0[0], m0[0]
    on = np.abs(_gap(mu0, discrete)) <= m0
    if not on.any():
        return False
    mu, m = _stability.eigenvalue_margins((A - d * G)[None], tol)
    g = _gap(mu[0], discrete)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = int(np.argmin(np.abs(g) / np.where(m[0] > 0, m[0], np.inf)))
    return bool(np.any(np.abs(mu[0][k] - mu0[on]) <= m0[on] + m[0][k]))


def _real_candidates(M0, M1, dmin, dmax):
    """Real finite generalized eigenvalues ``d`` of the pencil ``(M0, M1)``
    (QZ, homogeneous, so an infinite one is dropped, not divided by zero)
    with ``|Im d| <= NEAR_REAL_RTOL |d|``, within ``[dmin, dmax]``, sorted."""
    with np.errstate(all="ignore"):
        ab = sla.eig(M0, M1, right=False, homogeneous_eigvals=True)
        alpha, beta = ab[0], ab[1]
        ok = beta != 0
        d = np.full(alpha.shape, np.nan, dtype=complex)
        d[ok] = alpha[ok] / beta[ok]
    d = d[np.isfinite(d)]
    # near-real ones too: an ill-conditioned realization moves a real root
    # off the axis; each is refined and kept only if the mode confirms it
    # (_confirmed)
    keep = ((d.real >= dmin) & (np.abs(d.imag) <= NEAR_REAL_RTOL * np.abs(d))
            & (d.real <= dmax))
    return np.sort(d[keep].real)


def _pencil_candidates(A, BK, lam, dmin, dmax):
    """Real positive finite generalized eigenvalues of (P0, -P1)."""
    n = A.shape[0]
    I = np.eye(n)
    P0 = np.kron(A, I) + np.kron(I, A)
    if lam.imag == 0:
        P1 = -lam.real * (np.kron(BK, I) + np.kron(I, BK))
    else:
        P1 = -(lam * np.kron(BK, I) + np.conj(lam) * np.kron(I, BK))
    return _real_candidates(P0, -P1, dmin, dmax)


def _stein_candidates(A, BK, lam, dmin, dmax):
    """Discrete time: real positive finite roots ``d`` of
    ``det(M(d) (x) conj(M(d)) - I) = 0``, ``M(d) = A - d lambda BK``.

    ``M (x) conj(M)`` has the eigenvalues ``mu_i conj(mu_j)``, so the
    matrix is singular iff ``mu_i conj(mu_j) = 1`` for some pair -- which
    includes every eigenvalue on the unit circle (``i = j``).  The matrix
    is quadratic in ``d``: ``C0 + d C1 + d^2 C2`` with ``C0 = A (x) A - I``,
    ``C1 = -(G (x) A + A (x) conj(G))``, ``C2 = G (x) conj(G)``,
    ``G = lambda BK``; its roots are the finite generalized eigenvalues of
    the companion pencil ``([[0, I], [C0, C1]], [[I, 0], [0, -C2]])``
    (QZ, size ``2 n^2``).
    """
    n = A.shape[0]
    N = n * n

    def kron(X, Y):                  # np.kron for two n x n matrices, faster
        return np.multiply.outer(X, Y).transpose(0, 2, 1, 3).reshape(N, N)

    G = lam * BK if lam.imag else lam.real * BK
    Gc = np.conj(G)
    I = np.eye(N)
    C0 = kron(A, A) - I
    C1 = -(kron(G, A) + kron(A, Gc))
    C2 = kron(G, Gc)
    Z = np.zeros((N, N), dtype=C1.dtype)
    Lp = np.block([[Z, I.astype(C1.dtype)], [C0.astype(C1.dtype), C1]])
    Rp = np.block([[I.astype(C1.dtype), Z], [Z, -C2]])
    return _real_candidates(Lp, Rp, dmin, dmax)


def _gap(mu, discrete):
    """Signed distance of eigenvalues to the boundary: ``Re mu`` or ``|mu| - 1``."""
    return np.abs(mu) - 1.0 if discrete else mu.real


def _boundary_eigenvalue(M, tol, discrete):
    """``(gap, margin)`` of the eigenvalue of ``M`` nearest the boundary
    relative to its own error margin (balanced,
    :func:`gcons_control._stability.eigenvalue_margins`)."""
    mu, margin = _stability.eigenvalue_margins(M[None], tol)
    g = _gap(mu[0], discrete)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = int(np.argmin(np.abs(g) / np.where(margin[0] > 0, margin[0], np.inf)))
    return float(g[k]), float(margin[0][k])


def _refine(A, G, d0, discrete=False):
    """Newton steps on the distance to the boundary of the eigenvalue of
    ``A - d G`` nearest it: ``Re mu(d)`` (continuous time) or ``|mu(d)| - 1``
    (discrete time), with the first-order derivative ``mu' = -y^H G x /
    y^H x`` (left and right eigenvectors)."""
    def gap(mu):
        return abs(mu) - 1.0 if discrete else mu.real

    def nearest(d):
        w, vl, vr = sla.eig(A - d * G, left=True, right=True)
        k = int(np.argmin(np.abs(np.abs(w) - 1.0) if discrete else np.abs(w.real)))
        return w[k], vl[:, k], vr[:, k]

    try:
        mu0, y, x = nearest(d0)
    except (np.linalg.LinAlgError, ValueError):
        return d0
    best, best_re = d0, abs(gap(mu0))
    d, mu = d0, mu0
    for _ in range(12):
        den = np.vdot(y, x)
        if abs(den) <= 1e-10 * np.linalg.norm(y) * np.linalg.norm(x):
            break                       # defective: derivative undefined
        dmu = -np.vdot(y, G @ x) / den
        if discrete:
            dg = (np.conj(mu) * dmu).real / abs(mu) if mu != 0 else math.nan
        else:
            dg = dmu.real
        if not np.isfinite(dg) or dg == 0:
            break
        step = gap(mu) / dg
        d_new = d - step
        if not np.isfinite(d_new) or d_new <= 0 or abs(d_new - d0) > 1e-3 * d0:
            break
        d = d_new
        try:
            mu, y, x = nearest(d)
        except (np.linalg.LinAlgError, ValueError):
            break
        if abs(gap(mu)) < best_re:
            best, best_re = d, abs(gap(mu))
        if abs(step) <= 4 * np.finfo(float).eps * d:
            break
    return best


#: A refined candidate is a crossing when the eigenvalue nearest the
#: boundary is within this many of its own error margins of it.
_CONFIRM_MARGINS = 10.0


def _confirmed(A, G, d, tol, discrete):
    """Whether ``A - d G`` has an eigenvalue on the boundary within its
    error margin (a crossing or a touch point, not a spurious pair)."""
    g, margin = _boundary_eigenvalue(A - d * G, tol, discrete)
    return abs(g) <= _CONFIRM_MARGINS * margin


#: Besides the candidates' intervals' own test points, every interval is
#: tested on a log grid of ``GRID_PER_DECADE`` points per decade over the
#: search window (:func:`_search_window`) up to ``GRID_TOP`` above its scale: a
#: crossing pair that the pencil lost (an ill-conditioned realization)
#: shows as a disagreement there.
GRID_PER_DECADE = 4

#: The grid stops ``GRID_TOP`` above the natural scale (the candidates and
#: the far test points of the unbounded interval go on to the window's top).
GRID_TOP = 1e3


def _search_window(A, BK, lam, s):
    """``(lo, hi)``: the couplings searched, ``DELTA_SEARCH_RANGE`` either
    side of ``s`` (:func:`_delta_scale`) and of ``rho(A) / (|lambda|
    rho(BK))`` -- spectral radii, which no change of state coordinates
    moves, where ``rho(BK) = rho(K B)`` is not negligible beside
    ``||BK||``: a realization that the balancing cannot make well-scaled
    (states of very different sizes mixed) shrinks ``s`` but not that
    ratio."""
    scales = [s]
    with np.errstate(all="ignore"):
        rb = float(np.max(np.abs(np.linalg.eigvals(BK)))) if BK.size else 0.0
        ra = float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
    if rb > 1e3 * _tolerances.EPS * float(np.linalg.norm(BK)) and ra > 0:
        scales.append(ra / (abs(lam) * rb))
    return min(scales) / DELTA_SEARCH_RANGE, max(scales) * DELTA_SEARCH_RANGE


def _interior_points(lo, hi, s, window=None):
    """Test points inside ``(lo, hi)``: near the natural scale ``s`` where
    possible, five of them (up to seven for the unbounded interval, out to
    the search range ``DELTA_SEARCH_RANGE * s``), spread geometrically,
    plus the points of the log grid (:data:`GRID_PER_DECADE`) inside the
    interval, so that a crossing hidden between two candidates shows as a
    disagreement."""
    if hi == math.inf:
        p = max(s, 2.0 * lo)
        # out to the search range (DELTA_SEARCH_RANGE s): a crossing the
        # candidates missed far out shows as a disagreement
        top = DELTA_SEARCH_RANGE * s if window is None else window[1]
        far = tuple(x for x in (4096.0 * p, 2.0 ** 20 * p) if x <= top)
        own = (p, 4.0 * p, 64.0 * p, 0.5 * (lo + p) if lo > 0 else 0.25 * p,
               0.75 * lo + 0.25 * p if lo > 0 else 0.0625 * p) + far
    elif lo == 0:
        p = min(s, 0.5 * hi)
        own = (p, 0.25 * p, 0.0625 * p, 0.5 * (p + hi), 0.125 * p + 0.875 * hi)
    else:
        r = hi / lo
        own = tuple(lo * r ** f for f in (0.5, 0.1, 0.3, 0.7, 0.9))
    wlo, whi = (s / DELTA_SEARCH_RANGE, s * DELTA_SEARCH_RANGE) if window is None else window
    whi = whi / DELTA_SEARCH_RANGE * GRID_TOP
    k0 = math.floor(math.log10(wlo) * GRID_PER_DECADE)
    k1 = math.ceil(math.log10(whi) * GRID_PER_DECADE)
    grid = 10.0 ** (np.arange(k0, k1 + 1) / GRID_PER_DECADE)
    grid = grid[(grid > lo * (1 + 1e-6)) & (grid < hi * (1 - 1e-6))]
    return tuple(sorted(set(own) | set(grid.tolist())))


def _bisect_change(state, a, b, sa):
    """A point between ``a < b`` where the verdict changes from ``sa`` (the
    verdict at ``a``), by geometric bisection to ``1e-12`` relative."""
    for _ in range(200):
        if b - a <= 1e-12 * b:
            break
        m = math.sqrt(a * b) if a > 0 else 0.5 * b
        if state(m) == sa:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def _bisect_edge(state, a, b, label):
    """The edge of the region where the verdict is ``label`` between ``a``
    (verdict not ``label``) and ``b`` (verdict ``label``), geometric
    bisection to ``1e-12`` relative; returns the ``label`` side."""
    for _ in range(200):
        if abs(b - a) <= 1e-12 * max(a, b):
            break
        m = math.sqrt(a * b)
        if state(m) == label:
            b = m
        else:
            a = m
    return b


_STABLE, _UNCERTAIN, _UNSTABLE = _stability.STABLE, _stability.UNCERTAIN, _stability.UNSTABLE


def _classify(A, G, cands, tol, s, discrete=False, window=None):
    """Open intervals of (0, inf) between candidates where A - d G is
    certified Hurwitz (Schur in discrete time), and those where double
    precision cannot decide.

    Each interval is tested at its interior points (:func:`_interior_points`) with the three-valued
    verdict of :func:`gcons_control._stability.stability_states`; where two
    of them disagree a change was missed there, found by bisection on the
    verdict (refined by Newton steps when it is a crossing) and added, and
    the intervals are tested again.  Returns ``(set, crossings, points,
    uncertain)``: an interval is in ``set`` when every test point is
    certified stable, in ``uncertain`` when none is certified unstable but
    not all are certified stable (or the points still disagree when the
    search ends)."""
    def merged(cs):
        pts = []
        for c in sorted(cs):
            if pts and c - pts[-1] <= _MERGE_RTOL * c:
                continue
            pts.append(float(c))
        return pts

    fixed = _stability.boundary_eigenvalues(A, tol, discrete=discrete, G=G)

    seen = {}

    def states(ds):
        new = [d for d in dict.fromkeys(ds) if d not in seen]
        if new:
            Ms = A[None] - np.asarray(new)[:, None, None] * G[None]
            st, _ = _stability.stability_states(Ms, tol, discrete=discrete, fixed=fixed)
            seen.update(zip(new, st.tolist()))
        return [seen[d] for d in ds]

    def state(d):
        return states([d])[0]

    pts = merged(cands)
    for _ in range(2 * len(pts) + 8):
        edges = [0.0] + pts + [math.inf]
        found = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            tp = sorted(_interior_points(lo, hi, s, window))
            v = states(tp)
            for (a, va), (b, vb) in zip(zip(tp, v), zip(tp[1:], v[1:])):
                if va != vb:
                    x = _bisect_change(state, a, b, va)
                    if _UNCERTAIN not in (va, vb):
                        x = _refine(A, G, x, discrete)
                    found.append(x)
        if not found:
            break
        pts = merged(pts + found)
    edges = [0.0] + pts + [math.inf]
    pieces = []                          # (lo, hi, label), trimmed to certified edges
    for lo, hi in zip(edges[:-1], edges[1:]):
        tp = sorted(_interior_points(lo, hi, s, window))
        v = states(tp)
        label = v[0] if len(set(v)) == 1 else _UNCERTAIN
        if label != _UNCERTAIN:
            # the verdict holds from where it is certified: between an end and
            # the nearest test point the eigenvalues may lie within their
            # error bounds of the boundary (an endpoint known only so well)
            # (its own error when narrower than ENDPOINT_RTOL: the refined
            # crossing is kept as the endpoint)
            r = _tolerances.ENDPOINT_RTOL
            lo_t = hi_t = None
            if lo == 0 or state(lo) == label or lo * (1 + r) >= tp[0] or \
                    state(lo * (1 + r)) == label:
                lo_t = lo
            if hi == math.inf or state(hi) == label or hi * (1 - r) <= tp[-1] or \
                    state(hi * (1 - r)) == label:
                hi_t = hi
            if lo_t is None:
                lo_t = _bisect_edge(state, lo, tp[0], label)
            if hi_t is None:
                hi_t = _bisect_edge(state, hi, tp[-1], label)
            pieces.append((lo_t, hi_t, label))
        else:
            pieces.append((lo, hi, _UNCERTAIN))
    out, unc = [], []

    def add_unc(lo, hi):
        if hi <= lo or (0 < lo and hi < math.inf and hi - lo <= _tolerances.ENDPOINT_RTOL * hi):
            return                       # an endpoint's own error
        if unc and unc[-1][1] >= lo:
            unc[-1] = (unc[-1][0], max(hi, unc[-1][1]))
        else:
            unc.append((lo, hi))

    prev_hi, prev_label = 0.0, None
    for k, (lo, hi, label) in enumerate(pieces):
        if label == _UNCERTAIN:
            # with the gap left by trimming the certified piece before it
            add_unc(prev_hi if prev_label is not None and prev_hi < lo else lo, hi)
        elif prev_label is not None and lo > prev_hi:
            # the gap around a candidate between two certified verdicts
            if not (prev_label == label == _STABLE and state(edges[k]) == _STABLE):
                add_unc(prev_hi, lo)
        if label == _STABLE:
            if out and out[-1][1] == edges[k] and lo == edges[k] and state(edges[k]) == _STABLE:
                out[-1] = (out[-1][0], hi)   # spurious candidate: merge
            else:
                out.append((lo, hi))         # a touch point stays excluded
        prev_hi, prev_label = hi, label
    ivs = CouplingIntervals(tuple(out))
    ends = sorted({e for iv in ivs for e in iv if 0 < e < math.inf})
    return ivs, tuple(ends), tuple(pts), _difference(CouplingIntervals(tuple(unc)), ivs)


def _mode_set(A, B, K, BK, lam, mult, *, tol, discrete=False):
    # A, B, K, BK: the balanced agent (_balanced_agent)
    if lam == 0 or not np.any(BK):
        st = _stability.stability_state(
            A, tol, discrete=discrete,
            fixed=_stability.boundary_eigenvalues(A, tol, discrete=discrete))
        full = CouplingIntervals(((0.0, math.inf),))
        return ModeCouplingSet(lam, mult, full if st == _STABLE else CouplingIntervals(),
                               (), (), "constant",
                               full if st == _UNCERTAIN else CouplingIntervals())
    if abs(lam) != 1.0:
        # A - d lam BK depends on d |lam| and lam / |lam| only: the set of
        # lam is that of the unit lam / |lam| divided by |lam|.  Every
        # decision is then taken on matrices that a scaling of the weights
        # leaves unchanged (the Stein pencil's coefficients, quadratic in
        # d lam, would otherwise spread by |lam|^2 and QZ lose its roots).
        unit = complex(lam / abs(lam))
        if unit.imag == 0:
            unit = complex(unit.real)
        base = _mode_set(A, B, K, BK, unit, mult, tol=tol, discrete=discrete)
        return _divided(base, lam, mult)
    G = lam * BK if lam.imag else lam.real * BK
    s = _delta_scale(A, BK, lam)
    window = _search_window(A, BK, lam, s)
    dmin, dmax = 0.0, window[1]
    used = "pencil"
    pencil = _stein_candidates if discrete else _pencil_candidates
    cands = list(pencil(A, BK, lam, dmin, dmax))
    # the same pencil in the balanced real Schur basis of A (an orthogonal
    # change of coordinates): where the states of very different sizes are
    # mixed, no diagonal balancing makes the realization well scaled, but
    # the triangular form often can; its candidates are only tried (each is
    # refined and confirmed in the realization above, where every decision
    # is taken); tried when that basis is better scaled (the product of the
    # two norms at least 10 times smaller)
    S, Q = sla.schur(A, output="real")
    A2, _, _, BK2 = _balanced_agent(S, Q.T @ B, K @ Q)
    if (np.linalg.norm(A2) * np.linalg.norm(BK2)
            < 0.1 * np.linalg.norm(A) * np.linalg.norm(BK)):
        s2 = _delta_scale(A2, BK2, lam)
        cands += list(pencil(A2, BK2, lam, 0.0,
                             max(dmax, _search_window(A2, BK2, lam, s2)[1])))
    refined = [_refine(A, G, float(c), discrete) for c in cands]
    refined = [c for c in refined if c > 0 and _confirmed(A, G, c, tol, discrete)
               and not _root_at_zero(A, G, c, tol, discrete)]
    ivs, crossings, pts, unc = _classify(A, G, refined, tol, s, discrete, window)
    return ModeCouplingSet(lam, mult, ivs, crossings, pts, used, unc)


def _divided(base, lam, mult):
    """The mode set of ``lam`` from that of the unit ``u = lam / |lam|``:
    ``{d : A - d lam BK stable} = {d : A - d u BK stable} / |lam|`` (every
    decision of the classification is taken on the same matrices)."""
    c = float(abs(lam))
    ivs = CouplingIntervals(tuple((lo / c, hi / c) for lo, hi in base.set.intervals))
    unc = CouplingIntervals(tuple((lo / c, hi / c) for lo, hi in base.uncertain.intervals))
    return ModeCouplingSet(lam, mult, ivs, tuple(x / c for x in base.crossings),
                           tuple(x / c for x in base.candidates), base.method, unc)


def _warn_uncertain(who, unc, discrete):
    if unc:
        warnings.warn(
            f"{who}: {unc} undecided in double precision: there a mode has an "
            f"eigenvalue within its own error bound of the "
            f"{'unit circle' if discrete else 'imaginary axis'} in the agent's "
            "realization; these couplings are left out of the set (see .uncertain). "
            "A better-conditioned realization of the agent decides them",
            PrecisionWarning, stacklevel=3)


def mode_coupling_set(*args, dt=None, tol=None):
    r"""Exact set ``{delta > 0 : A - delta lambda BK Hurwitz}`` for one ``lambda``.

    In discrete time (``dt``) the set is ``{delta > 0 : A - delta lambda BK
    Schur}``, bounded in general: for large ``delta`` the eigenvalues of ``A
    - delta lambda BK`` not attracted to the zeros of ``K (zI - A)^{-1} B``
    leave the disc.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like
        Agent model (eq. (1)) and gain: shapes (n, n), (n, n_u), (n_u, n).
        ``A`` may be a `control.StateSpace` agent model (then ``B`` is
        None and its ``dt`` is used).
    lam : complex
        An eigenvalue (of ``L-hat``, ``L_G`` or ``L``), any complex number.
    dt : None, 0, True or float, optional
        Sampling time, python-control's meaning (0: continuous, the
        default; ``True`` or a period: discrete, Schur instead of Hurwitz).
    tol : float, optional
        Hurwitz margin: every eigenvalue of the balanced mode matrix with
        ``Re mu_i < -tol ||M||_F / s_i`` (its own first-order error bound,
        default ``100 eps``, :func:`gcons_control._stability.hurwitz_margin`); in
        discrete time ``|mu_i| < 1 - tol ||M||_F / s_i``.

    Returns
    -------
    ModeCouplingSet

    Raises
    ------
    DimensionError
        If ``A``, ``B`` or ``K`` has an incompatible shape (named).
    ValueError, TypeError
        For a non-finite ``lam`` or bad tolerances.

    Warns
    -----
    PrecisionWarning
        When some couplings cannot be decided in double precision in the
        given realization (``.uncertain``; they are left out of ``.set``).

    See Also
    --------
    admissible_coupling, gcons_control.protocol.region.consensus_region


    Examples
    --------
    A conditionally stable agent: ``A - d BK`` is the companion matrix of
    ``s^3 + d s^2 + d s + 3d - 2``, Hurwitz exactly for ``d`` in
    ``(2/3, 1) U (2, inf)`` (Routh):

    >>> A = [[0, 1, 0], [0, 0, 1], [2, 0, 0]]
    >>> B = [[0], [0], [1]]
    >>> K = [[3, 1, 1]]
    >>> print(mode_coupling_set(A, B, K, 1.0))
    lambda = 1 (x1): (0.666667, 1) U (2, inf)
    >>> print(mode_coupling_set(A, B, K, 2.0).set)
    (0.333333, 0.5) U (1, inf)

    Discrete time: the scalar agent ``x(k+1) = 2 x(k) + u(k)`` with ``K = 1``
    has the mode ``2 - delta``, Schur exactly for ``delta`` in ``(1, 3)``:

    >>> print(mode_coupling_set([[2.0]], [[1.0]], [[1.0]], 1.0, dt=1).set)
    (1, 3)
    """
    port, (lam,) = agent_arguments(args, ("lam",), "mode_coupling_set", dt=dt,
                                   strict_dtype=True)
    A, B, K, dt = port.A, port.B_w, port.C_z, port.dt
    lam = _check_eigenvalue(lam)
    tol = check_tol(tol, "tol", _tolerances.HURWITZ_RTOL)
    discrete = is_discrete(dt)
    if lam.imag < 0:
        lam = lam.conjugate()
    A, B, K, BK = _balanced_agent(A, B, K)
    res = _mode_set(A, B, K, BK, lam, 1, tol=tol, discrete=discrete)
    _warn_uncertain("mode_coupling_set", res.uncertain, discrete)
    return res


# ---------------------------------------------------------------------------
# the two network sets
# ---------------------------------------------------------------------------

@dataclass(frozen=True, repr=False)
class AdmissibleSet(Result):
    r"""The exact coupling set over one spectrum, beside the paper's bound.

    Attributes
    ----------
    kind : str
        ``"group"``: every ``lambda`` in ``sigma(L-hat)`` -- group consensus
        for every ``x(0)`` (Theorem 1's condition, error system (9)).
        ``"pattern"``: every nonzero ``lambda`` in ``sigma(L)`` (computed as
        the nonzero part of ``sigma(L_G) U sigma(L-hat)``, Lemma 2) -- the
        set of ``delta`` for which ``x(t) - (Pi_0 (x) e^{At}) x(0) -> 0`` for
        every ``x(0)``, ``Pi_0`` the spectral projector of ``L`` at 0 (the
        zero eigenvalue of a Laplacian is semisimple).  Under cluster
        spanning trees ``Pi_0`` is Theorem 3's ``Pi`` (eq. (24)), so this is
        exactly where the final states are those of Theorem 3.  It is a
        subset of the group set whenever ``L-hat`` is nonsingular.
    set : CouplingIntervals
        The exact set (open intervals).
    modes : tuple of ModeCouplingSet
        One per distinct mode (conjugate pairs once); ``set`` is their
        intersection.
    boundaries : tuple of (float, complex)
        Each finite positive endpoint of ``set`` with the eigenvalue whose
        mode crosses the imaginary axis there.
    paper_bound : float
        The paper's sufficient bound for this set: ``1 / (2 min Re
        lambda(L-hat))`` (eq. (17)) for ``"group"``, ``1 / (2
        lambda_underline)`` (eq. (23)) for ``"pattern"``; ``inf`` when the
        defining real part is ``<= 0``, 0 when the spectrum is empty.  It is
        a guarantee only for the Riccati gain ``K = R^{-1} B^T P`` of eq.
        (16).
    uncertain : CouplingIntervals
        Couplings outside ``set`` that double precision cannot decide: some
        mode is undecided there and none is certainly unstable (see
        :attr:`ModeCouplingSet.uncertain`).
    paper_bound_valid : bool
        ``[paper_bound, inf)`` lies inside ``set`` (always True for the
        Riccati gain with ``R = I``; may fail for other gains).
    exact_bound : float
        The infimum of the connected component of ``set`` that contains
        ``[paper_bound, inf)`` -- the smallest coupling the paper's
        recommendation can be lowered to without leaving the admissible
        set; ``nan`` unless ``paper_bound_valid`` and ``paper_bound`` is
        finite.
    conservatism : float
        ``paper_bound / exact_bound``: how many times larger the paper's
        bound is than needed (>= 1); ``inf`` when ``exact_bound == 0``
        (every ``0 < delta`` of that component works); ``nan`` when
        ``exact_bound`` is ``nan`` or ``paper_bound`` is 0.
    """

    kind: str
    set: CouplingIntervals
    modes: tuple
    boundaries: tuple
    paper_bound: float
    paper_bound_valid: bool
    exact_bound: float
    conservatism: float
    dt: object = 0
    uncertain: CouplingIntervals = field(default_factory=CouplingIntervals)

    _dict_add = ("conservatism_note",)
    _repr_fields = ("kind", "set", "paper_bound", "conservatism")

    @property
    def intervals(self):
        """``self.set.intervals``: tuple of open ``(lo, hi)``."""
        return self.set.intervals

    @property
    def infimum(self):
        """Infimum of the set (``nan`` when empty)."""
        return self.set.infimum

    @property
    def is_empty(self):
        """True when no ``delta > 0`` works."""
        return self.set.is_empty

    def __contains__(self, delta):
        return delta in self.set

    @property
    def conservatism_note(self):
        """The comparison with the paper's bound in words."""
        b = self.paper_bound
        if is_discrete(self.dt):
            if self.set.is_empty:
                return "no delta > 0 works"
            hi = self.set.supremum
            return (f"discrete time: bounded, delta < {_fmt(hi)}; the paper's "
                    "bounds (17)/(23) are continuous-time (see coupling_bounds(..., "
                    "dt=) for the discrete disc bound)")
        if self.set.is_empty:
            return ("no delta > 0 works"
                    + ("" if math.isinf(b) else f"; the paper's bound {_fmt(b)} "
                       "does not apply to this gain"))
        if math.isinf(b):
            return "the paper gives no bound (its real part is <= 0)"
        if not self.paper_bound_valid:
            return (f"[{_fmt(b)}, inf) is NOT inside the admissible set: the "
                    "paper's bound needs the Riccati gain of eq. (16)")
        if self.exact_bound == 0:
            return (f"every delta in (0, {_fmt(self.set.intervals[-1][1])}) works; "
                    f"the paper asks for delta >= {_fmt(b)}")
        return (f"exact threshold {_fmt(self.exact_bound)} vs paper {_fmt(b)}: "
                f"the paper's bound is {self.conservatism:.4g} times too large")

    def __str__(self):
        name = {"group": "group consensus, sigma(L-hat)",
                "pattern": "Theorem 3 pattern, sigma(L) minus 0"}[self.kind]
        if is_discrete(self.dt):
            lines = [f"{name}: {self.set}", f"  ({self.conservatism_note})"]
        else:
            lines = [f"{name}: {self.set}",
                     f"  paper bound: delta >= {_fmt(self.paper_bound)}  "
                     f"({self.conservatism_note})"]
        for d, lam in self.boundaries:
            lines.append(f"  boundary {_fmt(d)} set by lambda = {_fmt_complex(lam)}")
        if self.uncertain:
            lines.append(f"  undecided in double precision: {self.uncertain}")
        return "\n".join(lines)



@dataclass(frozen=True, repr=False)
class AdmissibleCoupling(Result):
    """Exact coupling sets of a network: group consensus and Theorem 3's pattern.

    ``delta in result``, ``result.intervals``, ``result.paper_bound`` and
    ``result.conservatism`` refer to the group-consensus set
    (``result.group``); the pattern set is ``result.pattern``.

    Attributes
    ----------
    group : AdmissibleSet
        Over ``sigma(L-hat)`` (Theorem 1's condition).
    pattern : AdmissibleSet
        Over the nonzero eigenvalues of ``L`` (Theorem 3's final states).
    tol, eig_tol : float
        Tolerances used (``eig_tol`` None for the default rule).
    dt : 0, True or float
        Sampling time (0: continuous time, Hurwitz modes; otherwise
        discrete time, Schur modes).
    """

    group: AdmissibleSet
    pattern: AdmissibleSet
    tol: float
    eig_tol: object
    dt: object = 0

    _repr_fields = ("group", "pattern")

    @property
    def intervals(self):
        """Intervals of the group-consensus set."""
        return self.group.intervals

    @property
    def paper_bound(self):
        """Eq. (17)'s bound ``1 / (2 min Re lambda(L-hat))``."""
        return self.group.paper_bound

    @property
    def conservatism(self):
        """Conservatism of eq. (17) (see :class:`AdmissibleSet`)."""
        return self.group.conservatism

    def __contains__(self, delta):
        return delta in self.group

    def __str__(self):
        what = (f"Schur, dt = {self.dt}" if is_discrete(self.dt) else "Hurwitz")
        return (f"Exact admissible coupling strengths (A - delta*lambda*BK {what})\n"
                f"{self.group}\n{self.pattern}")


    def plot(self, ax=None, **kwargs):
        """Draw both sets on a delta axis with the paper's bounds.

        Delegates to :func:`gcons_control.plotting.coupling.plot_admissible_coupling`.
        """
        from ..plotting.coupling import plot_admissible_coupling

        return plot_admissible_coupling(self, ax=ax, **kwargs)


def _union(a, b):
    """Union of two interval sets (touching intervals joined)."""
    out = []
    for lo, hi in sorted(a.intervals + b.intervals):
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return CouplingIntervals(tuple(out))


def _difference(a, b):
    """``a`` minus ``b`` (open intervals; the endpoints of ``b`` dropped)."""
    out = []
    for lo, hi in a.intervals:
        cur = lo
        for c, d in b.intervals:
            if d <= cur or c >= hi:
                continue
            if c > cur:
                out.append((cur, c))
            cur = max(cur, d)
            if cur >= hi:
                break
        if cur < hi:
            out.append((cur, hi))
    return CouplingIntervals(tuple(out))


def _network_set(kind, results, paper_bound, dt=0):
    """Intersect per-mode sets; compare with the paper's bound (continuous
    time only: (17) and (23) are not discrete-time results)."""
    total = CouplingIntervals(((0.0, math.inf),))
    maybe = total
    for r in results:
        total = total.intersection(r.set)
        maybe = maybe.intersection(_union(r.set, r.uncertain))
    unc = _difference(maybe, total)
    bounds = []
    for e in sorted({e for iv in total for e in iv if 0 < e < math.inf}):
        lam = next((r.eigenvalue for r in results
                    if any(abs(c - e) <= 1e-12 * e for c in r.crossings)), complex("nan"))
        bounds.append((e, lam))
    if is_discrete(dt):
        return AdmissibleSet(kind, total, tuple(results), tuple(bounds), math.nan,
                             False, math.nan, math.nan, dt, unc)
    b = paper_bound
    last = total.intervals[-1] if total.intervals else None
    valid = (math.isinf(b) or
             (last is not None and last[1] == math.inf
              and (last[0] < b or (b == 0 and last[0] == 0))))
    if valid and math.isfinite(b) and last is not None:
        exact = last[0]
        if b == 0:
            cons = math.nan
        elif exact == 0:
            cons = math.inf
        else:
            cons = b / exact
    else:
        exact, cons = math.nan, math.nan
    return AdmissibleSet(kind, total, tuple(results), tuple(bounds), float(b),
                         bool(valid), float(exact), float(cons), 0, unc)


# ---------------------------------------------------------------------------
# the spectra, block by block: once per network
# ---------------------------------------------------------------------------

_memo = NetworkMemo()

#: Measured cost model of :func:`admissible_coupling` (seconds), for the
#: time estimate of its progress bar and of its size error: a dense
#: eigendecomposition with left and right vectors of an ``s x s`` block
#: costs about ``EIG_SECONDS_PER_CUBE * s^3``; one mode about
#: ``MODE_SECONDS * (1 + (2 n^2 / 8)^3 / 20)`` (a QZ of the ``2 n^2``
#: pencil, plus a few eigendecompositions of ``n x n`` matrices).
EIG_SECONDS_PER_CUBE = 2e-9
MODE_SECONDS = 1.2e-3


def _estimate_seconds(sizes, n_modes, n):
    """Estimated seconds of the block eigendecompositions and the mode sets."""
    sizes = np.asarray(sizes, dtype=float)
    eig = EIG_SECONDS_PER_CUBE * float(np.sum(sizes[sizes > 1] ** 3))
    return eig + n_modes * MODE_SECONDS * (1.0 + (2.0 * n * n / 8.0) ** 3 / 20.0)


def _block_spectrum(net, which, progress=False):
    """``spectrum_with_condition`` of L-hat or L_G computed on the diagonal
    blocks of its strong-component (block-triangular) form -- the blocks of
    :mod:`gcons_control.graph.spectral`, whose union of spectra is the
    spectrum -- with each block's condition numbers
    (:func:`gcons_control._grouping.eigenvalue_condition`) and the Lemma-1 zero
    counts per group of blocks
    (:func:`gcons_control._grouping.deflate_zeros_grouped`).  Kept per network.
    """
    def compute():
        b = _spectral.strong_component_blocks(net, which)
        M = b.matrix.tocsr()
        order = np.argsort(b.block, kind="stable")
        bounds = np.r_[0, np.cumsum(b.sizes)]
        ev = np.zeros(order.size, dtype=complex)
        cond = np.ones(order.size)
        owner = np.empty(order.size, dtype=np.intp)
        diag = M.diagonal()
        name = {"reduced": "sigma(L-hat)", "quotient": "sigma(L_G)"}[which]
        est = _estimate_seconds(b.sizes, 0, 1)
        with progress_bar(b.sizes.size, desc=f"{name}: {b.sizes.size} strong-component "
                          f"blocks (about {_fmt_seconds(est)})", unit="block",
                          enabled=progress) as bar:
            for k in range(b.sizes.size):
                lo, hi = bounds[k], bounds[k + 1]
                idx = order[lo:hi]
                owner[lo:hi] = k
                bar.update(1)
                if hi - lo == 1:
                    ev[lo] = diag[idx[0]]
                    continue
                sub = M[idx][:, idx].toarray()
                ev[lo:hi], cond[lo:hi] = _grouping.eigenvalue_condition(sub)
        zero = np.zeros(ev.size, dtype=bool)
        if ev.size:
            zero = _grouping.deflate_zeros_grouped(ev, b.group[owner], b.zeros)
            ev = np.where(zero, 0.0, ev)
        norm = float(sp_norm(M)) if M.nnz else 0.0
        for a in (ev, cond, zero):
            a.setflags(write=False)
        return ev, cond, zero, norm
    return _memo.get(net, ("block_spectrum", which), compute)


def sp_norm(M):
    """Frobenius norm of a sparse matrix."""
    return math.sqrt(float(np.sum(np.abs(M.data) ** 2)))


def _check_size(net, n, dense_limit):
    """The stated size limit of the group part: the largest strong-component
    block of L-hat (default ``dense_limit = 3000`` rows, as every dense
    route of the package)."""
    b = _spectral.strong_component_blocks(net, "reduced")
    limit = _tolerances.DENSE_LIMIT if dense_limit is None else int(dense_limit)
    big = int(b.sizes.max()) if b.sizes.size else 0
    if big > limit:
        est = _estimate_seconds(b.sizes, int(b.sizes.sum()), n)
        raise DenseTooLargeError(
            f"admissible_coupling needs sigma(L-hat) in full: its largest "
            f"strong-component block has {big} rows (L-hat: "
            f"{int(b.sizes.sum())} rows in {b.sizes.size} blocks), above "
            f"dense_limit={limit}; the dense eigendecomposition and the "
            f"{int(b.sizes.sum())} per-mode sets would take about "
            f"{_fmt_seconds(est)} and {big * big * 16 / 2**30:.2g} GiB. "
            "Alternatives: coupling_bounds(net) (the sufficient bounds (17) and "
            "(23); with dt= the discrete disc bound), and modal_stability(A, B, "
            "K, net, delta) at the deltas you consider (sparse, exact per "
            "delta); or pass a larger dense_limit")


def _fmt_seconds(t):
    if t < 120:
        return f"{t:.0f} s"
    if t < 7200:
        return f"{t / 60:.0f} min"
    return f"{t / 3600:.1f} h"


@honours_progress
def admissible_coupling(*args, dt=None, tol=None, eig_tol=None, dense_limit=None,
                        progress=True):
    r"""Exact sets of coupling strengths for group consensus and Theorem 3.

    The paper's bounds (17) and (23) are sufficient; the conditions behind
    them are exact.  This computes, for any gain ``K``,

    * ``group``: ``{delta > 0 : A - delta lambda BK Hurwitz for every lambda
      in sigma(L-hat)}`` -- group consensus for every ``x(0)`` (Theorem 1,
      error system (9));
    * ``pattern``: ``{delta > 0 : A - delta lambda BK Hurwitz for every
      nonzero lambda in sigma(L)}`` -- the set where ``x(t) - (Pi_0 (x)
      e^{At}) x(0) -> 0`` for every ``x(0)`` (``Pi_0`` the spectral
      projector of ``L`` at 0, equal to Theorem 3's ``Pi`` of eq. (24)
      under cluster spanning trees): the final states are Theorem 3's;

    each as a finite union of open intervals with exact endpoints, beside
    the paper's bound.

    In **discrete time** (``dt``, or a discrete `control.StateSpace` agent)
    the same sets hold with "Schur" in place of "Hurwitz"; they are bounded
    in general, and the paper's bounds (17), (23) do not apply
    (``paper_bound`` is nan; a sufficient discrete interval is
    :func:`~gcons_control.protocol.design.coupling_bounds` with ``dt``).

    ``sigma(L-hat)`` is computed once per network and kept with it; the
    pattern set costs only the ``N x N`` quotient ``L_G`` on top (Lemma 2).

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like
        Agent model (eq. (1)) and gain, shapes (n, n), (n, n_u), (n_u, n).
        Any ``K``; the paper's bounds are guarantees only for ``K = B^T P``.
        ``A`` may be a `control.StateSpace` agent (then ``B`` is None and
        its ``dt`` is used).
    net : ClusteredNetwork
        Equitable clustered network (Assumption 1).
    dt : None, 0, True or float, optional
        Sampling time with python-control's meaning: 0 (default) for
        continuous time (Hurwitz modes), ``True`` or a period for discrete
        time (Schur modes).
    tol : float, optional
        Hurwitz margin relative to each eigenvalue's own error bound,
        ``Re mu_i < -tol ||M||_F / s_i`` in the balanced mode matrix
        (default ``gcons_control._tolerances.HURWITZ_RTOL = 100 eps``).
    eig_tol : float, optional
        Eigenvalues of ``L-hat`` and ``L_G`` are the same mode when
        :func:`gcons_control._grouping.eigenvalue_groups` says so (relative
        part, default 1e-9).  The zero eigenvalues are known by count
        (Lemma 1), never by a tolerance, so the sets of ``(c W)`` are those
        of ``W`` scaled by ``1 / c``.
    dense_limit : int, optional
        Largest strong-component block of ``L-hat`` (or ``L_G``) whose
        eigenvalues are computed densely (default 3000).
    progress : bool, optional
        Show a progress bar over the modes (default True; it appears only
        for work longer than a few seconds).

    Returns
    -------
    AdmissibleCoupling
        ``.group`` and ``.pattern`` (:class:`AdmissibleSet`: ``.set``,
        ``.intervals``, ``.paper_bound``, ``.conservatism``, per-mode
        ``.modes``); ``delta in result`` tests the group set.

    Raises
    ------
    DimensionError
        If ``A``, ``B`` or ``K`` has an incompatible shape (named).
    NotEquitableError
        If the clustering violates Assumption 1.
    DenseTooLargeError
        If a strong-component block of ``L-hat`` or ``L_G`` has more than
        ``dense_limit`` rows; the message gives the size, the estimated
        time and the alternatives (:func:`coupling_bounds`,
        :func:`~gcons_control.protocol.modal.modal_stability`).
    TypeError, ValueError
        For a non-network ``net``, bad tolerances or ``dt``.

    Warns
    -----
    HurwitzWarning
        If ``A`` is Hurwitz (Schur in discrete time), the case the paper
        excludes.
    PrecisionWarning
        When some couplings cannot be decided in double precision in the
        given realization (``.group.uncertain``, ``.pattern.uncertain``;
        they are left out of the sets).

    See Also
    --------
    mode_coupling_set, gcons_control.protocol.region.consensus_region,
    gcons_control.protocol.pattern.asymptotic_pattern,
    gcons_control.protocol.design.coupling_bounds

    Notes
    -----
    In the paper: eqs. (9), (17), (23); Theorems 1 and 3.


    Examples
    --------
    The paper's example with its Riccati gain: every ``delta > 0`` works,
    although the paper asks for ``delta >= 0.4587`` and ``>= 2.5``:

    >>> import control
    >>> import numpy as np
    >>> from gcons_control import paper_network, harmonic_oscillator
    >>> A, B = harmonic_oscillator()
    >>> K = control.care(A, B, np.eye(2))[2]
    >>> res = admissible_coupling(A, B, K, paper_network())
    >>> print(res.group.set, "|", res.pattern.set)
    (0, inf) | (0, inf)
    >>> round(res.paper_bound, 4), res.conservatism, 0.01 in res
    (0.4587, inf, True)

    A gain not from the Riccati equation gives a bounded set: ``A - sigma
    BK`` is Hurwitz for real ``sigma`` in ``(0, 2)`` only, so ``delta <
    2 / max lambda(L-hat) = 2 / 2.1099``:

    >>> res = admissible_coupling(A, B, [[-0.5, 1.0]], paper_network())
    >>> print(res.group.set)
    (0, 0.947911)
    >>> res.group.paper_bound_valid
    False

    The oscillator sampled with a zero-order hold at ``h = 0.5`` and its
    discrete Riccati gain: the set is bounded, and the paper's
    ``delta = 2.5`` is outside it:

    >>> from gcons_control import consensus_gain
    >>> agent = control.c2d(control.ss(A, B, np.eye(2), 0), 0.5)
    >>> Kd, _, _ = consensus_gain(agent)
    >>> res = admissible_coupling(agent, None, Kd, paper_network())
    >>> print(res.group.set, "|", res.pattern.set)
    (0, 1.82872) | (0, 1.82872)
    >>> 2.5 in res, 0.4587 in res
    (False, True)
    """
    # Discrete time: the closed loop is x(k+1) = (I (x) A - delta L (x) BK) x(k)
    # and the error system (9) e(k+1) = (I (x) A - delta L-hat (x) BK) e(k);
    # Lemma 2's similarity and a Schur form U^H L-hat U make it block
    # triangular with diagonal blocks A - delta lambda BK, so group consensus
    # holds iff every such block is Schur (Theorem 1's argument with the unit
    # circle for the imaginary axis); the sets come from the Stein pencil of
    # mode_coupling_set.
    # At scale: the nonzero spectrum of L is sigma(L_G) U sigma(L-hat) minus
    # the zeros (Lemma 2), so the pattern set is the group set intersected
    # with the L_G modes' sets, none computed twice.  sigma(L-hat) is computed
    # block by block over the strong components of L-hat's pattern (the
    # block-triangular form of graph/spectral.py), with condition numbers, and
    # memoized per network; a progress bar runs over the modes, and above
    # dense_limit rows in one block DenseTooLargeError names the size, the
    # time estimate and the alternatives.
    port, (net,) = agent_arguments(args, ("net",), "admissible_coupling", dt=dt,
                                   strict_dtype=True)
    A, B, K, dt = port.A, port.B_w, port.C_z, port.dt
    check_network(net)
    tol = check_tol(tol, "tol", _tolerances.HURWITZ_RTOL)
    eig_tol = check_tol(eig_tol, "eig_tol", None)
    progress = check_progress(progress)
    discrete = is_discrete(dt)
    warn_if_stable(A, dt, tol)
    n = A.shape[0]
    net.check_equitable()
    _check_size(net, n, dense_limit)
    _spectral.check_block_size(_spectral.strong_component_blocks(net, "quotient"),
                               "admissible_coupling: sigma(L_G)", "coupling_bounds(net)",
                               dense_limit)
    A, B, K, BK = _balanced_agent(A, B, K)
    g_bound, p_bound, _, _ = (paper_bounds(net) if not discrete
                              else (math.nan, math.nan, None, None))
    red = _block_spectrum(net, "reduced", progress)
    quo = _block_spectrum(net, "quotient", progress)
    g_modes, g_mult = distinct_modes([red], eig_tol=eig_tol)
    q_modes, q_mult = distinct_modes([quo], eig_tol=eig_tol, keep_zero=False)
    if not discrete and not (q_modes or any(m != 0 for m in g_modes)):
        p_bound = 0.0
    common = dict(tol=tol, discrete=discrete)
    todo = list(zip(g_modes, g_mult)) + list(zip(q_modes, q_mult))
    est = _estimate_seconds([], len(todo), n)
    results = []
    unit = {}
    with progress_bar(len(todo), desc=f"admissible_coupling: {len(todo)} modes "
                      f"(about {_fmt_seconds(est)})", unit="mode",
                      enabled=progress) as bar:
        for lam, m in todo:
            if lam.imag == 0 and lam.real > 0:
                # A - d lam BK depends on d lam only: the set of lam is that
                # of lam = 1 divided by lam (computed once for every real mode)
                if "base" not in unit:
                    unit["base"] = _mode_set(A, B, K, BK, complex(1.0), 1, **common)
                results.append(_divided(unit["base"], lam, m))
            else:
                results.append(_mode_set(A, B, K, BK, lam, m, **common))
            bar.update(1)
    g_res = results[:len(g_modes)]
    p_res = [r for r in g_res if r.eigenvalue != 0] + results[len(g_modes):]
    group = _network_set("group", g_res, g_bound, dt)
    pattern = _network_set("pattern", p_res, p_bound, dt)
    _warn_uncertain("admissible_coupling", _union(group.uncertain, pattern.uncertain),
                    discrete)
    return AdmissibleCoupling(group, pattern, tol, eig_tol, dt)
