r"""Exact coupling sets, beyond the paper's bounds.

The paper's bounds (17) and (23) for the Riccati gain (16) are sufficient;
the conditions behind them are exact: group consensus holds iff ``A -
delta lambda BK`` is Hurwitz for every ``lambda`` in ``sigma(L-hat)`` (the
error system (9), Theorem 1).  :func:`admissible_coupling` gives, for any
gain, the exact sets of ``delta > 0`` over ``sigma(L-hat)`` and over the
nonzero ``sigma(L)`` (Theorem 3's final states) as finite unions of open
intervals; :func:`mode_coupling_set` the set of one ``lambda``.  Couplings
that double precision cannot decide are reported in ``.uncertain``, never
guessed (algorithm: ``docs/architecture.md``, *Algorithms*).

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs", eqs. (9), (16), (17), (23); Theorems 1 and 3.
"""

import math
import numbers
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .. import _grouping, _stability, _tolerances
from .._memo import NetworkMemo
from .._progress import honours_progress, progress_bar
from .._validation import check_network, check_progress, check_tol, is_discrete, warn_if_stable
from .._results import Result, fmt as _fmt, fmt_complex as _fmt_complex
from ..exceptions import (DenseTooLargeError, ParameterError, ParameterTypeError)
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

#: Candidates beyond ``DELTA_SEARCH_RANGE`` times the scale (:func:`_delta_scale`)
#: are not searched: there the QZ's infinite eigenvalues look like crossings.
DELTA_SEARCH_RANGE = 1e6

#: Generalized eigenvalues with ``|Im d| <= NEAR_REAL_RTOL |d|`` are also
#: tried (refined, then kept only when the mode confirms a crossing there).
NEAR_REAL_RTOL = 0.05

#: Refined candidates within this relative distance are one crossing.
_MERGE_RTOL = 1e-9


# -- argument checks (the shared ones are in gcons_control._validation)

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


# -- interval sets

@dataclass(frozen=True, repr=False)
class CouplingIntervals(Result):
    """A finite union of disjoint open intervals of ``(0, inf)``.

    Attributes
    ----------
    intervals : tuple of (float, float)
        Sorted, disjoint open intervals ``(lo, hi)``, ``0 <= lo < hi <= inf``;
        ``()`` is the empty set.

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


# -- one mode

@dataclass(frozen=True, repr=False)
class ModeCouplingSet(Result):
    """``{delta > 0 : A - delta lambda BK Hurwitz}`` for one eigenvalue.

    Attributes
    ----------
    eigenvalue : complex
        ``lambda`` (of a conjugate pair, the member with ``Im > 0``).
    multiplicity : int
        How many eigenvalues of the spectrum this mode stands for.
    set : CouplingIntervals
        The exact set.
    crossings : tuple of float
        Finite positive endpoints of ``set`` (an eigenvalue on the boundary).
    candidates : tuple of float
        Every refined candidate (crossings and spurious ones).
    method : str
        ``"pencil"``, or ``"constant"`` when the mode does not depend on delta.
    uncertain : CouplingIntervals
        Couplings that double precision cannot decide in the given
        realization (not part of ``set``).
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


_balanced_agent = _stability.balanced_agent


def _delta_scale(A, BK, lam):
    """``||A||_2 / (|lambda| ||BK||_2)``: the coupling where the two terms of
    ``A - d lambda BK`` are of one size (``A = 0``: ``1 / (|lambda| ||BK||)``)."""
    g = abs(lam) * np.linalg.norm(BK, 2)
    a = np.linalg.norm(A, 2)
    return (a if a > 0 else 1.0) / g


def _root_at_zero(A, G, d, tol, discrete):
    """Whether the candidate ``d`` is the root ``d = 0`` of a boundary
    eigenvalue of ``A`` (within the two eigenvalues' error margins)."""
    mu0, m0 = (x[0] for x in _stability.eigenvalue_margins(A[None], tol))
    on = np.abs(_stability.gap(mu0, discrete)) <= m0
    if not on.any():
        return False
    mu, _, m = _boundary_eigenvalue(A - d * G, tol, discrete)
    return bool(np.any(np.abs(mu - mu0[on]) <= m0[on] + m))


def _real_candidates(M0, M1, dmin, dmax):
    """Finite generalized eigenvalues of ``(M0, M1)`` (homogeneous QZ) within
    ``[dmin, dmax]`` with ``|Im d| <= NEAR_REAL_RTOL |d|``, real parts sorted."""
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
    """Discrete time: real positive roots ``d`` of ``det(M (x) conj(M) - I)``,
    ``M = A - d lambda BK`` (``mu_i conj(mu_j) = 1``), from the companion
    pencil of that quadratic in ``d`` (QZ, size ``2 n^2``)."""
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


def _boundary_eigenvalue(M, tol, discrete):
    """``(mu, gap, margin)`` of the eigenvalue of ``M`` nearest the boundary
    relative to its own error margin."""
    mu, margin = (x[0] for x in _stability.eigenvalue_margins(M[None], tol))
    g = _stability.gap(mu, discrete)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = int(np.argmin(np.abs(g) / np.where(margin > 0, margin, np.inf)))
    return mu[k], float(g[k]), float(margin[k])


def _refine(A, G, d0, discrete=False):
    """Newton steps on the gap to the boundary of the eigenvalue of ``A - d G``
    nearest it (``mu' = -y^H G x / y^H x``); the best ``d`` within ``1e-3``
    of ``d0``."""
    def gap(mu):
        return _stability.gap(mu, discrete)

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
    """Whether ``A - d G`` has an eigenvalue on the boundary within ``_CONFIRM_MARGINS`` margins."""
    _, g, margin = _boundary_eigenvalue(A - d * G, tol, discrete)
    return abs(g) <= _CONFIRM_MARGINS * margin


#: Every interval is also tested on a log grid of ``GRID_PER_DECADE`` points per
#: decade up to ``GRID_TOP`` above the scale: a crossing pair the pencil lost
#: shows as a disagreement there.
GRID_PER_DECADE = 4
GRID_TOP = 1e3


def _search_window(A, BK, lam, s):
    """``(lo, hi)``: ``DELTA_SEARCH_RANGE`` either side of ``s`` and of the
    coordinate-free ``rho(A) / (|lambda| rho(BK))`` (when ``rho(BK)`` is not
    negligible)."""
    scales = [s]
    with np.errstate(all="ignore"):
        rb = float(np.max(np.abs(np.linalg.eigvals(BK)))) if BK.size else 0.0
        ra = float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
    if rb > 1e3 * _tolerances.EPS * float(np.linalg.norm(BK)) and ra > 0:
        scales.append(ra / (abs(lam) * rb))
    return min(scales) / DELTA_SEARCH_RANGE, max(scales) * DELTA_SEARCH_RANGE


def _interior_points(lo, hi, s, window=None):
    """Test points inside ``(lo, hi)``: a few spread geometrically about the
    scale ``s`` (out to the window's top for the unbounded interval) and the
    log grid (:data:`GRID_PER_DECADE`) inside the interval."""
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
    """A point in ``(a, b)`` where the verdict changes from ``sa`` (geometric bisection)."""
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
    """The ``label`` side of the edge between ``a`` (not ``label``) and ``b`` (``label``)."""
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
    """``(set, crossings, points, uncertain)``: the intervals between candidates
    where ``A - d G`` is certified stable, and those double precision cannot
    decide.  Each interval is tested at its interior points; where two
    disagree the missed change is found by bisection and added."""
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
            # the verdict holds from where it is certified (an endpoint within
            # ENDPOINT_RTOL of it is kept as the refined crossing)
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
        # the set of lam is that of lam / |lam| divided by |lam|: every decision
        # on matrices that a scaling of the weights leaves unchanged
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
    # also the pencil in A's balanced real Schur basis when that is better
    # scaled (mixed state sizes no diagonal balancing fixes); its candidates
    # are refined and confirmed in the realization above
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
    """The mode set of ``lam`` from that of ``lam / |lam|``, divided by ``|lam|``."""
    c = float(abs(lam))
    ivs = CouplingIntervals(tuple((lo / c, hi / c) for lo, hi in base.set.intervals))
    unc = CouplingIntervals(tuple((lo / c, hi / c) for lo, hi in base.uncertain.intervals))
    return ModeCouplingSet(lam, mult, ivs, tuple(x / c for x in base.crossings),
                           tuple(x / c for x in base.candidates), base.method, unc)


def _warn_uncertain(who, unc, discrete):
    if unc:
        _stability.warn_undecided(who, str(unc), "these couplings are left out of the set "
                                  "(see .uncertain)", discrete=discrete)


def mode_coupling_set(*args, dt=None, tol=None):
    r"""Exact set ``{delta > 0 : A - delta lambda BK Hurwitz}`` for one ``lambda``.

    In discrete time (``dt``) Schur in place of Hurwitz; the set is then
    bounded in general.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like
        Agent model (eq. (1)) and gain: shapes (n, n), (n, n_u), (n_u, n).
    lam : complex
        An eigenvalue (of ``L-hat``, ``L_G`` or ``L``), any complex number.
    dt : None, 0, True or float, optional
        Sampling time, python-control's meaning (default: the agent's, else 0).
    tol : float, optional
        Stability margin relative to each eigenvalue's own error bound
        (default ``100 eps``).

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
        When some couplings cannot be decided (``.uncertain``).

    See Also
    --------
    admissible_coupling, gcons_control.protocol.region.consensus_region

    Examples
    --------
    ``A - d BK`` is the companion matrix of ``s^3 + d s^2 + d s + 3d - 2``,
    Hurwitz exactly for ``d`` in ``(2/3, 1) U (2, inf)`` (Routh):

    >>> A = [[0, 1, 0], [0, 0, 1], [2, 0, 0]]
    >>> B = [[0], [0], [1]]
    >>> K = [[3, 1, 1]]
    >>> print(mode_coupling_set(A, B, K, 1.0))
    lambda = 1 (x1): (0.666667, 1) U (2, inf)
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


# -- the two network sets

@dataclass(frozen=True, repr=False)
class AdmissibleSet(Result):
    r"""The exact coupling set over one spectrum, beside the paper's bound.

    Attributes
    ----------
    kind : str
        ``"group"``: every ``lambda`` in ``sigma(L-hat)`` (group consensus,
        Theorem 1).  ``"pattern"``: every nonzero ``lambda`` in ``sigma(L)``
        (Lemma 2) -- where ``x(t) - (Pi_0 (x) e^{At}) x(0) -> 0``, ``Pi_0`` the
        spectral projector of ``L`` at 0 (Theorem 3's ``Pi``, eq. (24), under
        cluster spanning trees).
    set : CouplingIntervals
        The exact set (open intervals).
    modes : tuple of ModeCouplingSet
        One per distinct mode; ``set`` is their intersection.
    boundaries : tuple of (float, complex)
        Each finite positive endpoint of ``set`` with the eigenvalue whose
        mode crosses the boundary there.
    paper_bound : float
        Eq. (17) (``"group"``) or (23) (``"pattern"``); ``inf`` when the
        defining real part is ``<= 0``, 0 for an empty spectrum, ``nan`` in
        discrete time.
    uncertain : CouplingIntervals
        Couplings outside ``set`` that double precision cannot decide.
    paper_bound_valid : bool
        ``[paper_bound, inf)`` lies inside ``set``.
    exact_bound : float
        Infimum of the component of ``set`` containing ``[paper_bound, inf)``
        (``nan`` unless ``paper_bound_valid`` and finite).
    conservatism : float
        ``paper_bound / exact_bound`` (``inf`` when ``exact_bound == 0``,
        ``nan`` when undefined).
    dt : 0, True or float
        Sampling time.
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
        """``self.set.intervals``."""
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

    ``delta in result``, ``.intervals``, ``.paper_bound`` and ``.conservatism``
    refer to the group set.

    Attributes
    ----------
    group : AdmissibleSet
        Over ``sigma(L-hat)``.
    pattern : AdmissibleSet
        Over the nonzero eigenvalues of ``L``.
    tol, eig_tol : float
        Tolerances used (``eig_tol`` None for the default rule).
    dt : 0, True or float
        Sampling time.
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
        """Draw both sets with the paper's bounds (:func:`gcons_control.plotting.coupling.plot_admissible_coupling`)."""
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
    """Intersect per-mode sets and compare with the paper's bound (continuous time)."""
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


# -- the spectra, block by block: once per network

_memo = NetworkMemo()

#: Cost model (seconds) of the time estimates: an ``s x s`` block's
#: eigendecomposition ``EIG_SECONDS_PER_CUBE s^3``, a mode ``MODE_SECONDS (1 +
#: (2 n^2 / 8)^3 / 20)`` (the QZ of the ``2 n^2`` pencil).
EIG_SECONDS_PER_CUBE = 2e-9
MODE_SECONDS = 1.2e-3


def _estimate_seconds(sizes, n_modes, n):
    """Estimated seconds of the block eigendecompositions and the mode sets."""
    sizes = np.asarray(sizes, dtype=float)
    eig = EIG_SECONDS_PER_CUBE * float(np.sum(sizes[sizes > 1] ** 3))
    return eig + n_modes * MODE_SECONDS * (1.0 + (2.0 * n * n / 8.0) ** 3 / 20.0)


def _block_spectrum(net, which, progress=False):
    """``spectrum_with_condition`` of L-hat or L_G from the diagonal blocks of
    its strong-component form, zeros by count per group of blocks; kept per
    network."""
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
        norm = math.sqrt(float(np.sum(np.abs(M.data) ** 2))) if M.nnz else 0.0
        for a in (ev, cond, zero):
            a.setflags(write=False)
        return ev, cond, zero, norm
    return _memo.get(net, ("block_spectrum", which), compute)


def _check_size(net, n, dense_limit):
    """Refuse an L-hat whose largest strong-component block exceeds ``dense_limit``."""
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

    ``group``: ``{delta > 0 : A - delta lambda BK Hurwitz for every lambda in
    sigma(L-hat)}`` (Theorem 1, error system (9)); ``pattern``: the same over
    the nonzero ``sigma(L)``, where the final states are Theorem 3's (eq.
    (24)).  Each is a finite union of open intervals with exact endpoints,
    beside the paper's bound (17) or (23).  In discrete time Schur in place of
    Hurwitz; the paper's bounds do not apply there.  ``sigma(L-hat)`` is
    computed once per network and kept.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like
        Agent model (eq. (1)) and any gain, shapes (n, n), (n, n_u), (n_u, n).
    net : ClusteredNetwork
        Equitable clustered network (Assumption 1).
    dt : None, 0, True or float, optional
        Sampling time, python-control's meaning (default: the agent's, else 0).
    tol : float, optional
        Stability margin relative to each eigenvalue's own error bound
        (default ``100 eps``).
    eig_tol : float, optional
        Relative part of the equal-eigenvalue rule (default 1e-9); zero
        eigenvalues are known by count (Lemma 1).
    dense_limit : int, optional
        Largest strong-component block of ``L-hat`` or ``L_G`` computed densely
        (default 3000).
    progress : bool, optional
        Progress bar over the modes; False for none.

    Returns
    -------
    AdmissibleCoupling
        ``.group`` and ``.pattern`` (:class:`AdmissibleSet`); ``delta in
        result`` tests the group set.

    Raises
    ------
    DimensionError
        If ``A``, ``B`` or ``K`` has an incompatible shape (named).
    NotEquitableError
        If the clustering violates Assumption 1.
    DenseTooLargeError
        If a strong-component block exceeds ``dense_limit`` (the message gives
        the estimated cost and the alternatives).
    TypeError, ValueError
        For a non-network ``net``, bad tolerances or ``dt``.

    Warns
    -----
    HurwitzWarning
        If ``A`` is Hurwitz (Schur in discrete time).
    PrecisionWarning
        When some couplings cannot be decided (``.uncertain``).

    See Also
    --------
    mode_coupling_set, gcons_control.protocol.region.consensus_region,
    gcons_control.protocol.pattern.asymptotic_pattern,
    gcons_control.protocol.design.coupling_bounds

    Examples
    --------
    With the Riccati gain every ``delta > 0`` works, although the paper asks
    for ``delta >= 0.4587``; another gain gives a bounded set:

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
    >>> print(admissible_coupling(A, B, [[-0.5, 1.0]], paper_network()).group.set)
    (0, 0.947911)
    """
    # the nonzero spectrum of L is sigma(L_G) U sigma(L-hat) minus the zeros
    # (Lemma 2): the pattern set is the group set cut by the L_G modes' sets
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
