r"""Asymptotic group pattern for any coupling strength (beyond Theorem 3).

The cluster states move as the quotient system ``(I_N (x) A - delta L_G (x)
BK)``, whose mode of an eigenvalue ``lambda`` of ``L_G`` decays iff ``A -
delta lambda BK`` is Hurwitz.  Clusters i and j end at the same state for
every initial condition iff rows i and j of ``P_u`` coincide, the spectral
projector of ``L_G`` onto the eigenvalues whose mode persists (also for a
defective ``L_G``); ``lambda = 0`` always persists, so the groups refine
Theorem 3's and equal them when every nonzero mode decays.  A group merges
at the rate of the slowest decaying mode whose projector rows differ on it.
In discrete time (``dt``) read Schur (rates ``-ln(radius) / h``).  Proof and
computation: ``docs/architecture.md``, *Algorithms*.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs", eqs. (7), (9), (23), (24); Theorem 3; Section IV-B.
"""

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

from .. import _grouping, _routes, _stability
from .._memo import NetworkMemo
from .._progress import honours_progress, progress_bar
from .._tolerances import EPS, HURWITZ_RTOL, PATTERN_ROW_RTOL
from .._validation import (check_delta, check_network, check_progress, check_tol, is_discrete, warn_if_stable)
from .._results import Result, fmt_complex as _fmt_complex, readonly
from ..exceptions import ParameterError, ParameterTypeError
from ..graph.spectral import eigenvalues, zero_eigenvalue_count
from .agent import agent_arguments
from .modal import balanced_modes, fold_recovered, mode_states, operator_modes
from ._spectra import dense_matrix, fold_conjugates, paper_bounds, triangular_eigenvectors

__all__ = [
    "AsymptoticPattern",
    "PatternSweep",
    "asymptotic_pattern",
    "pattern_vs_coupling",
    "quotient_spectral_projector",
]


# -- spectral projectors of L_G

def _equal_rows(P, group_tol):
    """Groups of rows of ``P`` within ``group_tol`` times its largest row norm (single linkage)."""
    scale = float(np.max(np.linalg.norm(P, axis=1), initial=0.0))
    return _grouping.group_close(P, group_tol * scale, norm="2")


class _QuotientModes:
    """Eigenvalue clusters of L_G (cluster 0 the zeros, by count) and their
    spectral projectors, from one complex Schur form ``Lq = Z T Z^H``."""

    def __init__(self, net, eig_tol):
        Lq = dense_matrix(net, "quotient")
        self.N = Lq.shape[0]
        fro = float(np.linalg.norm(Lq)) if self.N else 0.0
        # one real Schur form gives the eigenvalues (pairs exact), Z T Z^H and,
        # from T's triangular eigenvectors, the condition numbers
        T, Z, w = _complex_schur(Lq, eigenvalues=True)
        Y, Yl = triangular_eigenvectors(T, floor=EPS * fro, left=True)
        with np.errstate(over="ignore", invalid="ignore"):
            # x_j = Y[:, j], y_j = Yl[:, j] meet at index j only, where both are 1
            s = 1.0 / (np.linalg.norm(Y, axis=0) * np.linalg.norm(Yl, axis=0))
        s = np.where(np.isfinite(s), s, 0.0)
        zero = np.zeros(w.size, dtype=bool)
        if w.size:
            zero[_grouping.deflate_zeros(
                w, zero_eigenvalue_count(net, which="quotient"))[0]] = True
            w = np.where(zero, 0.0, w)
        label = np.full(w.size, -1, dtype=np.intp)
        members = []
        if zero.any():
            members.append(np.flatnonzero(zero))
        rest = np.flatnonzero(~zero)
        for g in _grouping.eigenvalue_groups(w[rest], s[rest], fro,
                                             eig_tol=eig_tol):
            members.append(rest[list(g)])
        centers = []
        for k, idx in enumerate(members):
            label[idx] = k
            z = w[idx]
            # a cluster with a real member, or closed under conjugation, is
            # real (w comes in exact conjugate pairs)
            real = bool(np.any(z.imag == 0)) or bool(np.isin(np.conj(z), z).all())
            c = 0j if zero[idx[0]] else complex(z.mean())
            centers.append(complex(c.real, 0.0) if real else c)
        order = sorted(range(len(centers)), key=lambda k: (centers[k].real,
                                                           centers[k].imag))
        rank = np.empty(len(order), dtype=np.intp)
        rank[order] = np.arange(len(order))
        self.centers = np.array([centers[k] for k in order], dtype=complex)
        self.mult = np.array([len(members[k]) for k in order], dtype=int)
        self._eig_label = rank[label] if label.size else label
        self._w = w
        self._T, self._Z, self._pos_label = T, Z, self._eig_label
        self._cache = {}
        self._proj = {}
        self._Lq, self._Y, self._V = Lq, Y, None

    @property
    def norm(self):
        """``||L_G||_2`` (computed on first use)."""
        if not hasattr(self, "_norm2"):
            self._norm2 = float(np.linalg.norm(self._Lq, 2)) if self.N else 0.0
        return self._norm2

    def assign(self, x):
        """The cluster whose centre is nearest ``x``."""
        return int(np.argmin(np.abs(self.centers - x)))

    def _reordered(self, sel):
        sel = frozenset(int(k) for k in sel)
        if sel not in self._cache:
            select = np.isin(self._pos_label, list(sel)).astype(np.int32)
            k = int(select.sum())
            if 0 < k < self.N:
                T, Z, _, m, _, _, info = lapack.ztrsen(select, self._T, self._Z, job="N")
                if info != 0 or m != k:  # pragma: no cover - LAPACK failure
                    raise RuntimeError(f"ztrsen failed (info={info}, m={m}, k={k})")
            else:
                T, Z = self._T, self._Z
            self._cache[sel] = (T, Z, k)
        return self._cache[sel]

    def projector(self, sel):
        """Spectral projector onto the clusters ``sel`` (real when the selection is
        closed under conjugation), kept per selection."""
        key = frozenset(int(k) for k in sel)
        if key not in self._proj:
            self._proj[key] = self._projector(key)
            if isinstance(self._proj[key], np.ndarray):
                self._proj[key].setflags(write=False)
        return self._proj[key]

    def _projector(self, sel):
        T, Z, k = self._reordered(sel)
        N = self.N
        if k == 0:
            return np.zeros((N, N))
        if k == N:
            return np.eye(N)
        T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
        R = _triangular_sylvester(T11, T22, T12)
        Z1, Z2 = Z[:, :k], Z[:, k:]
        P = Z1 @ (Z1.conj().T - R @ Z2.conj().T)
        chosen = np.isin(self._eig_label, list(sel))
        w = self._w
        if np.all(np.isin(np.conj(w[chosen]), w[chosen])):
            return P.real.copy()        # exact in exact arithmetic
        return P

    def rows_differ(self, k, rows, group_tol):
        """Whether rows ``rows`` of the projector onto cluster ``k`` differ (more
        than one group under :func:`_equal_rows`)."""
        v = self.vector(k)
        if v is None:
            P = self.projector([k])
            return len(_equal_rows(P[list(rows)], group_tol)) > 1
        v = v[list(rows)]
        scale = float(np.max(np.abs(v)))
        return len(_grouping.group_close(v[:, None], group_tol * scale, norm="2")) > 1

    def vector(self, k):
        """Right eigenvector of a simple eigenvalue cluster ``k`` (None for a
        multiple one): a column of ``Z Y``."""
        if self._V is None:
            self._V = self._Z @ self._Y
            # the position of each simple cluster (-1 for a multiple one or a
            # vector that is not finite)
            n = self.mult.size
            count = np.bincount(self._pos_label, minlength=n)
            pos = np.full(n, -1, dtype=np.intp)
            pos[self._pos_label] = np.arange(self.N)
            ok = np.all(np.isfinite(self._V), axis=0)
            self._simple = np.where((count == 1) & ok[np.maximum(pos, 0)], pos, -1)
        j = int(self._simple[k])
        return None if j < 0 else self._V[:, j]

    def jordan_index(self, k):
        """Size of the largest Jordan block of cluster ``k``
        (:func:`gcons_control._stability.nilpotency_index` relative to ``||L_G||``)."""
        if self.mult[k] == 1:
            return 1
        T, _, m = self._reordered({k})
        T11 = T[:m, :m]
        return _stability.nilpotency_index(T11 - self.centers[k] * np.eye(m), self.norm)


def _complex_schur(M, eigenvalues=False):
    """Complex Schur form ``M = Z T Z^H`` of a real matrix from its real one
    (``rsf2csf``); with ``eigenvalues`` also ``w``, ``w[j]`` the eigenvalue at
    ``T[j, j]`` read exactly from the real form."""
    N = M.shape[0]
    if N == 0:
        e = np.zeros((0, 0), complex)
        return (e, e, np.zeros(0, complex)) if eigenvalues else (e, e)
    Tr, Zr = sla.schur(np.asarray(M, dtype=float), output="real")
    T, Z = sla.rsf2csf(Tr, Zr)
    if not eigenvalues:
        return T, Z
    w = np.diag(Tr).astype(complex)
    sub = np.flatnonzero(np.diag(Tr, -1) != 0)           # block (j, j + 1)
    a = np.diag(Tr)[sub]
    im = np.sqrt(np.abs(Tr[sub, sub + 1])) * np.sqrt(np.abs(Tr[sub + 1, sub]))
    up, lo = a + 1j * im, a - 1j * im
    t = np.diag(T)
    flip = np.abs(t[sub] - lo) + np.abs(t[sub + 1] - up) < \
        np.abs(t[sub] - up) + np.abs(t[sub + 1] - lo)
    w[sub] = np.where(flip, lo, up)
    w[sub + 1] = np.where(flip, up, lo)
    return T, Z, w


def _triangular_sylvester(T11, T22, T12):
    """``R`` with ``T11 R - R T22 = -T12`` (LAPACK ``ztrsyl``)."""
    x, scale, info = lapack.ztrsyl(T11, T22, -T12, isgn=-1)
    if info < 0:  # pragma: no cover - LAPACK argument error
        raise RuntimeError(f"ztrsyl failed (info={info})")
    return x / scale


def quotient_spectral_projector(net, eigenvalues, *, eig_tol=None):
    r"""Spectral projector of ``L_G`` onto the generalized eigenspaces of the given
    eigenvalues, along the others (reliable for a defective ``L_G``).

    Parameters
    ----------
    net : ClusteredNetwork
        Equitable clustered network.
    eigenvalues : sequence of complex
        Each selects the nearest eigenvalue cluster of ``L_G`` (whole
        multiplicity).
    eig_tol : float, optional
        As in :func:`asymptotic_pattern`.

    Returns
    -------
    ndarray, shape (N, N)
        Real when the selection is closed under conjugation.

    Raises
    ------
    NotEquitableError
        If the clustering violates Assumption 1.

    See Also
    --------
    asymptotic_pattern

    Examples
    --------
    The projector of the paper's ``L_G`` at 0 gives Theorem 3's weights (eq. (24)):

    >>> from gcons_control import paper_network
    >>> P = quotient_spectral_projector(paper_network(), [0.0])
    >>> P.round(6) + 0.0
    array([[0.5 , 0.  , 0.  , 0.5 , 0.  ],
           [0.5 , 0.  , 0.  , 0.5 , 0.  ],
           [0.  , 0.  , 1.  , 0.  , 0.  ],
           [0.5 , 0.  , 0.  , 0.5 , 0.  ],
           [0.25, 0.  , 0.5 , 0.25, 0.  ]])
    """
    check_network(net)
    eig_tol = check_tol(eig_tol, "eig_tol", None)
    qm = _QuotientModes(net, eig_tol)
    sel = {qm.assign(complex(z)) for z in np.atleast_1d(eigenvalues)}
    return qm.projector(sel).copy()


# -- the pattern at one delta

@dataclass(frozen=True, eq=False, repr=False)
class AsymptoticPattern(Result):
    r"""Which clusters end at a common state, for one coupling strength.

    Attributes
    ----------
    delta : float
        Coupling strength.
    groups : tuple of tuple of int
        Clusters with a common asymptotic state for every initial condition
        (sorted, ordered by first cluster); clusters of different groups stay
        apart for generic ``x(0)``.
    group_consensus : bool
        Every ``A - delta lambda BK``, ``lambda`` in ``sigma(L-hat)``, is
        Hurwitz (Theorem 1); when False the groups describe the motion on the
        group-consensus manifold only.
    group_consensus_uncertain : bool
        Some of those modes are undecided in double precision.
    group_consensus_rate : float
        Decay rate of the intra-cluster errors (``inf`` without ``L-hat``).
    merge_rates : tuple of float
        Per group: decay rate of the slowest decaying mode of ``L_G`` whose
        projector rows differ on it (``nan`` for a single cluster).
    merge_eigenvalues : tuple of complex
        Per group: that mode's eigenvalue of ``L_G``.
    merge_jordan_index : tuple of int
        Per group: its Jordan index (0 for a single cluster).
    quotient_eigenvalues : ndarray of complex
        Distinct eigenvalues of ``L_G``.
    multiplicities : ndarray of int
        Their algebraic multiplicities.
    abscissas : ndarray of float
        ``max Re sigma(A - delta lambda BK)`` per distinct eigenvalue.
    persisting : ndarray of bool
        The mode is not certified Hurwitz.
    uncertain : ndarray of bool
        The modes double precision cannot decide (counted as persisting).
    persisting_projector : ndarray, shape (N, N)
        ``P_u``; clusters merge iff their rows coincide.
    theorem3_groups : tuple or None
        :meth:`ClusteredNetwork.final_state_groups`, None when the network is
        not group consensusable.
    tol, eig_tol, group_tol : float
        Tolerances used (``eig_tol`` None for the default rule).
    dt : 0, True or float
        Time domain; discrete: radii and rates ``-ln(radius) / h``.
    cluster_names : tuple or None
        The user's cluster names, by index.
    """

    delta: float
    groups: tuple
    group_consensus: bool
    group_consensus_rate: float
    merge_rates: tuple
    merge_eigenvalues: tuple
    merge_jordan_index: tuple
    quotient_eigenvalues: np.ndarray
    multiplicities: np.ndarray
    abscissas: np.ndarray
    persisting: np.ndarray
    persisting_projector: np.ndarray
    theorem3_groups: object
    tol: float
    eig_tol: object
    group_tol: float
    dt: object = 0
    cluster_names: tuple = None
    uncertain: np.ndarray = None
    group_consensus_uncertain: bool = False

    _dict_add = ("n_groups", "slowest_merge_rate", "group_names")
    _repr_fields = ("delta", "groups", "group_consensus")

    @property
    def n_groups(self):
        """Number of distinct asymptotic states."""
        return len(self.groups)

    @property
    def n_clusters(self):
        """Number of clusters N."""
        return self.persisting_projector.shape[0]

    def _slowest(self):
        rates = [(r, k) for k, r in enumerate(self.merge_rates) if not math.isnan(r)]
        return min(rates) if rates else (math.nan, None)

    @property
    def slowest_merge_rate(self):
        """Smallest merge rate over the groups (``nan`` if no cluster merges)."""
        return self._slowest()[0]

    @property
    def slowest_merge_eigenvalue(self):
        """Eigenvalue of ``L_G`` setting :attr:`slowest_merge_rate`."""
        k = self._slowest()[1]
        return complex("nan") if k is None else self.merge_eigenvalues[k]

    @property
    def merge_time_constant(self):
        """``1 / slowest_merge_rate`` (``nan`` if no merge)."""
        r = self.slowest_merge_rate
        return math.nan if math.isnan(r) else (math.inf if r == 0 else 1.0 / r)

    @property
    def matches_theorem3(self):
        """The groups are Theorem 3's (None if Theorem 3 does not apply)."""
        if self.theorem3_groups is None:
            return None
        return tuple(self.groups) == tuple(self.theorem3_groups)

    def _names(self):
        return (tuple(range(self.n_clusters)) if self.cluster_names is None
                else tuple(self.cluster_names))

    @property
    def group_names(self):
        """``groups`` with the user's cluster names in place of indices."""
        names = self._names()
        return tuple(tuple(names[i] for i in g) for g in self.groups)

    def group_of(self, cluster):
        """Index of the group containing the cluster named ``cluster``."""
        names = self._names()
        if cluster in names:
            i = names.index(cluster)
            return next(k for k, g in enumerate(self.groups) if i in g)
        raise ParameterError(f"cluster {cluster!r} is not one of the cluster names "
                             f"{list(names[:10])}{' ...' if len(names) > 10 else ''}")

    def __str__(self):
        gc = ("yes" if self.group_consensus else "NO") + \
             f" (rate {self.group_consensus_rate:.4g} 1/s)"
        lines = [f"Asymptotic pattern at delta = {self.delta:.6g}: "
                 f"{self.n_groups} group(s) of {self.n_clusters} clusters; "
                 f"group consensus: {gc}"]
        if self.theorem3_groups is not None:
            lines.append("Theorem 3's pattern: " + ("yes" if self.matches_theorem3
                                                    else "no") +
                         f" {self.theorem3_groups}")
        lines.append(f"{'group':<28} {'merge rate':>11} {'time const':>11} "
                     f"{'lambda(L_G)':>16} {'Jordan':>6}")
        names = self._names()
        for g, r, lam, q in zip(self.groups, self.merge_rates,
                                self.merge_eigenvalues, self.merge_jordan_index):
            g = "{" + ", ".join(str(names[i]) for i in g) + "}"
            if math.isnan(r):
                lines.append(f"{str(g):<28} {'-':>11} {'-':>11} {'-':>16} {'-':>6}")
            else:
                tc = f"{1 / r:.4g}" if r > 0 else "inf"
                lines.append(f"{str(g):<28} {r:>11.4g} {tc:>11} "
                             f"{_fmt_complex(lam):>16} {q:>6d}")
        lines.append(f"{'lambda(L_G)':>16} {'mult':>4} {'abscissa':>11} {'mode':>10}")
        unc = (np.zeros(len(self.persisting), bool) if self.uncertain is None
               else self.uncertain)
        for lam, m, a, p, u in zip(self.quotient_eigenvalues, self.multiplicities,
                                   self.abscissas, self.persisting, unc):
            mode = "undecided" if u else ("persists" if p else "decays")
            lines.append(f"{_fmt_complex(lam):>16} {m:>4d} {a:>11.4g} {mode:>10}")
        return "\n".join(lines)


_memo = NetworkMemo()


def _rate(value, discrete, dt):
    """Decay rate from an abscissa (``-a``) or a spectral radius (``-ln(r) / h``)."""
    if not discrete:
        return float(-value)
    h = 1.0 if dt is True else float(dt)
    return float(-np.log(value) / h) if value > 0 else math.inf


class _PatternEngine:
    """Everything delta-independent, shared by a sweep: the quotient modes (kept
    per network), the balanced agent and, on the dense route, sigma(L-hat)."""

    def __init__(self, A, B, K, net, tol, eig_tol, group_tol, dt=0, method="auto",
                 dense_limit=None, progress=True):
        self.A, self.BK = A, B @ K
        self.balanced = balanced_modes(A, B, K, tol, is_discrete(dt))
        self.net = net
        self.tol, self.eig_tol, self.group_tol = tol, eig_tol, group_tol
        self.dt, self.discrete = dt, is_discrete(dt)
        self.progress = progress
        self.qm = _memo.get(net, ("quotient_modes", eig_tol),
                            lambda: _QuotientModes(net, eig_tol))
        m = net.nonrepresentatives.size
        self.route = _routes.dense_route(method, m, dense_limit=dense_limit)
        if self.route == "dense":
            # every eigenvalue (no eigenvectors needed), zeros exact and kept
            self.red_modes = fold_conjugates(
                eigenvalues(net, "reduced", dense_limit=dense_limit))[1]
            self.red_zero = 0
        else:
            self.red_modes = None
            self.red_zero = zero_eigenvalue_count(net, which="reduced",
                                                  method="combinatorial")
        self.theorem3 = net.final_state_groups() if net.is_consensusable() else None
        self._jordan = {}

    def _modes(self, lams, delta):
        """Verdicts and abscissas of ``A - delta lambda BK``, as :func:`modal_stability`."""
        return mode_states(self.balanced, delta, lams, self.tol, self.discrete)

    def _group_consensus(self, delta):
        """``(all intra-cluster modes decay, worst abscissa, some undecided)``."""
        if self.route == "dense":
            if not self.red_modes.size:
                return True, None, False
            ev = self.red_modes
        else:
            # a fresh generic start each delta (an eigenvector of L-hat from the
            # previous delta would span an invariant subspace and hide the rest)
            lams, _, acc, _ = operator_modes(self.A, self.BK, self.net, delta,
                                              discrete=self.discrete, progress=False)
            ev = fold_recovered(lams, acc)
            if self.red_zero:
                ev = np.r_[np.zeros(1, complex), ev[np.abs(ev) > acc]]
        st, ra = self._modes(ev, delta)
        # undecided only while no mode is certainly unstable (modal_stability's rule)
        return (bool(np.all(st == _stability.STABLE)), float(np.max(ra)),
                bool(np.any(st == _stability.UNCERTAIN)
                     and not np.any(st == _stability.UNSTABLE)))

    def _merge_modes(self, groups, decaying):
        """``{group index: first mode of decaying whose projector rows differ on
        it}`` for the groups of several clusters, all groups scanned together."""
        qm = self.qm
        todo = [gi for gi, g in enumerate(groups) if len(g) > 1]
        found = {}
        for k in decaying:
            if not todo:
                break
            vec = qm.vector(k)
            if vec is None:
                cand = todo
            else:
                rows = np.concatenate([groups[gi] for gi in todo])
                starts = np.cumsum([0] + [len(groups[gi]) for gi in todo])[:-1]
                v = vec[rows]
                first = np.repeat(v[starts], np.diff(np.r_[starts, rows.size]))
                dist = np.maximum.reduceat(np.abs(v - first), starts)
                scale = np.maximum.reduceat(np.abs(v), starts)
                cand = [gi for gi, dd, sc in zip(todo, dist, scale)
                        if dd > self.group_tol * sc]
            hit = {gi for gi in cand if qm.rows_differ(k, groups[gi], self.group_tol)}
            for gi in hit:
                found[gi] = k
            todo = [gi for gi in todo if gi not in hit]
        return found

    def jordan(self, k):
        if k not in self._jordan:
            self._jordan[k] = self.qm.jordan_index(k)
        return self._jordan[k]

    def at(self, delta):
        qm = self.qm
        state, absc = self._modes(qm.centers, delta)
        hur = state == _stability.STABLE
        uncertain = state == _stability.UNCERTAIN
        persisting = ~hur
        Pu = qm.projector(np.flatnonzero(persisting))
        groups = _equal_rows(Pu, self.group_tol)
        # merge time scales: slowest distinguishing decaying mode per group
        decaying = sorted(np.flatnonzero(hur), key=lambda k: -absc[k])
        found = self._merge_modes(groups, decaying)
        rates, lams, jidx = [], [], []
        for gi in range(len(groups)):
            k = found.get(gi)
            if k is None:   # a single cluster (rows of I always differ)
                rates.append(math.nan)
                lams.append(complex("nan"))
                jidx.append(0)
            else:
                rates.append(_rate(absc[k], self.discrete, self.dt))
                lams.append(complex(qm.centers[k]))
                jidx.append(int(self.jordan(k)))
        gc, worst, gc_unc = self._group_consensus(delta)
        gc_rate = math.inf if worst is None else _rate(worst, self.discrete, self.dt)
        centers = qm.centers.copy()
        mult = qm.mult.copy()
        readonly(absc, persisting, uncertain, Pu, centers, mult)
        return AsymptoticPattern(
            delta=float(delta), groups=groups, group_consensus=gc,
            group_consensus_rate=gc_rate, merge_rates=tuple(rates),
            merge_eigenvalues=tuple(lams), merge_jordan_index=tuple(jidx),
            quotient_eigenvalues=centers, multiplicities=mult, abscissas=absc,
            persisting=persisting, persisting_projector=Pu,
            theorem3_groups=self.theorem3, tol=self.tol,
            eig_tol=self.eig_tol, group_tol=self.group_tol, dt=self.dt,
            cluster_names=tuple(self.net.cluster_names), uncertain=uncertain,
            group_consensus_uncertain=gc_unc)


def _warn_undecided(pats):
    """One PrecisionWarning for the patterns with undecided modes."""
    bad = [p for p in pats if p.uncertain.any() or p.group_consensus_uncertain]
    if bad:
        p = bad[0]
        what = ("a quotient mode counts as persisting (uncertain marks it), so clusters "
                "of different groups may still merge" if p.uncertain.any() else
                "whether the clusters reach consensus inside is undecided "
                "(group_consensus_uncertain)")
        _stability.warn_undecided(
            "asymptotic_pattern", f"{len(bad)} coupling strength(s) (e.g. delta = "
            f"{p.delta:.6g})", what, discrete=is_discrete(p.dt))


def _tolerances(tol, eig_tol, group_tol):
    return (check_tol(tol, "tol", HURWITZ_RTOL),
            check_tol(eig_tol, "eig_tol", None),
            check_tol(group_tol, "group_tol", PATTERN_ROW_RTOL))


def asymptotic_pattern(*args, tol=None, eig_tol=None,
                       group_tol=None, dt=None, method="auto", dense_limit=None):
    r"""Which clusters share a state as ``t -> inf``, for any ``delta > 0``.

    Clusters ``i`` and ``j`` end at the same state for every initial condition
    iff rows ``i`` and ``j`` of the spectral projector of ``L_G`` onto the
    eigenvalues whose mode ``A - delta lambda BK`` is not Hurwitz coincide.
    Theorem 3 (eq. (24)) is the case where only ``lambda = 0`` persists.  A
    mode double precision cannot decide counts as persisting (``.uncertain``).

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like
        Agent model (eq. (1)) and gain, shapes (n, n), (n, n_u), (n_u, n).
    net : ClusteredNetwork
        Equitable clustered network (Assumption 1).
    delta : float
        Coupling strength, finite and > 0.
    tol, eig_tol, group_tol : float, optional
        Stability margin (``100 eps``, per eigenvalue), relative part of the
        equal-eigenvalue rule (1e-9) and projector-row tolerance (1e-7).
    dt : None, 0, True or float, optional
        Time domain, python-control's meaning.  Default: the agent's ``dt``
        for a `control.StateSpace`, else 0.
    method : {"auto", "dense", "sparse"}, optional
        How ``group_consensus`` is decided: from sigma(L-hat) in full
        (``"dense"``, kept per network) or from the error system's rightmost
        poles without forming L-hat (``"sparse"``); ``"auto"`` dense up to
        ``AUTO_DENSE_SIZE``.  The groups need only ``L_G``.
    dense_limit : int, optional
        The dense-size guard.

    Returns
    -------
    AsymptoticPattern
        ``.groups``, ``.n_groups``, ``.merge_rates``, ``.slowest_merge_rate``,
        ``.group_consensus``; ``.uncertain`` marks the quotient modes and
        ``.group_consensus_uncertain`` the consensus verdict double precision
        cannot decide.

    Raises
    ------
    DimensionError
        If ``A``, ``B`` or ``K`` has an incompatible shape (named).
    NotEquitableError
        If the clustering violates Assumption 1.
    TypeError, ValueError
        For a non-network ``net``, a bad ``delta`` or tolerance.

    Warns
    -----
    HurwitzWarning
        If ``A`` is Hurwitz (then every state tends to 0).
    PrecisionWarning
        If some mode is undecided.

    See Also
    --------
    pattern_vs_coupling, gcons_control.protocol.admissible.admissible_coupling,
    gcons_control.graph.network.ClusteredNetwork.final_state_groups

    Examples
    --------
    The paper's example at ``delta = 0.4587``: Theorem 3's three groups, C1, C2
    and C4 merging through the 3 x 3 Jordan block at ``lambda = 0.2``:

    >>> import control
    >>> import numpy as np
    >>> from gcons_control import paper_network, harmonic_oscillator
    >>> A, B = harmonic_oscillator()
    >>> K = control.care(A, B, np.eye(2))[2]
    >>> pat = asymptotic_pattern(A, B, K, paper_network(), 0.4587)
    >>> pat.groups, pat.group_consensus
    (((0, 1, 3), (2,), (4,)), True)
    >>> round(pat.slowest_merge_rate, 4), pat.merge_jordan_index[0]
    (0.062, 3)
    """
    port, (net, delta) = agent_arguments(args, ("net", "delta"), "asymptotic_pattern", dt=dt,
                                   strict_dtype=True)
    A, B, K, dt = port.A, port.B_w, port.C_z, port.dt
    check_network(net)
    delta = check_delta(delta)
    tols = _tolerances(tol, eig_tol, group_tol)
    _routes.dense_route(method, 0)        # validates method
    warn_if_stable(A, dt, tols[0])
    pat = _PatternEngine(A, B, K, net, *tols, dt=dt, method=method,
                         dense_limit=dense_limit).at(delta)
    _warn_undecided([pat])
    return pat


# -- sweep over delta

@dataclass(frozen=True, eq=False, repr=False)
class PatternSweep(Result):
    """The asymptotic pattern over a grid of coupling strengths.

    Attributes
    ----------
    deltas : ndarray
        The coupling strengths (as given).
    n_groups : ndarray of int
        Number of distinct asymptotic states per delta.
    slowest_merge_rate : ndarray of float
        :attr:`AsymptoticPattern.slowest_merge_rate` per delta.
    group_consensus : ndarray of bool
        Theorem 1's condition per delta.
    group_consensus_rate : ndarray of float
        Decay rate of the intra-cluster errors per delta.
    groups : tuple
        The groups per delta.
    patterns : tuple of AsymptoticPattern
        Full results per delta.
    paper_group_bound, paper_pattern_bound : float
        The bounds (17) and (23).
    theorem3_n_groups : int or None
        Number of groups of Theorem 3's pattern.
    """

    deltas: np.ndarray
    n_groups: np.ndarray
    slowest_merge_rate: np.ndarray
    group_consensus: np.ndarray
    group_consensus_rate: np.ndarray
    groups: tuple
    patterns: tuple
    paper_group_bound: float
    paper_pattern_bound: float
    theorem3_n_groups: object

    _dict_omit = ("patterns",)
    _repr_fields = ("deltas", "n_groups", "paper_group_bound")

    def __len__(self):
        return len(self.deltas)

    def __str__(self):
        lines = [f"Asymptotic pattern over {len(self.deltas)} coupling strengths "
                 f"(paper bounds: group {self.paper_group_bound:.4g}, "
                 f"pattern {self.paper_pattern_bound:.4g})",
                 f"{'delta range':<25} {'groups':>6} {'consensus':>9} "
                 f"{'merge rate':>21}  pattern"]
        order = np.argsort(self.deltas, kind="stable")
        start = 0
        keys = [(self.groups[k], bool(self.group_consensus[k])) for k in order]
        for i in range(1, len(order) + 1):
            if i == len(order) or keys[i] != keys[start]:
                ks = order[start:i]
                d0, d1 = self.deltas[ks[0]], self.deltas[ks[-1]]
                r = self.slowest_merge_rate[ks]
                r = r[~np.isnan(r)]
                rs = (f"{r.min():.4g} .. {r.max():.4g}" if r.size else "-")
                lines.append(f"[{d0:.4g}, {d1:.4g}]".ljust(25) +
                             f" {len(keys[start][0]):>6} "
                             f"{'yes' if keys[start][1] else 'no':>9} {rs:>21}  "
                             f"{keys[start][0]}")
                start = i
        return "\n".join(lines)

    def plot(self, ax=None, **kwargs):
        """Number of groups and decay rates against delta (:func:`gcons_control.plotting.coupling.plot_pattern_vs_coupling`)."""
        from ..plotting.coupling import plot_pattern_vs_coupling

        return plot_pattern_vs_coupling(self, ax=ax, **kwargs)


@honours_progress
def pattern_vs_coupling(*args, tol=None, eig_tol=None,
                        group_tol=None, dt=None, method="auto", dense_limit=None,
                        progress=True):
    r"""The asymptotic pattern (:func:`asymptotic_pattern`) over a delta grid.

    One Schur form of ``L_G`` serves every delta (and is kept per network); on
    the dense route sigma(L-hat) is computed once too.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K, net
        As in :func:`asymptotic_pattern`.
    deltas : array_like of float
        Nonempty 1-D coupling strengths, each finite and > 0.
    tol, eig_tol, group_tol, dt, method, dense_limit : optional
        As in :func:`asymptotic_pattern`.
    progress : bool, optional
        Progress bar over the deltas; False for none.

    Returns
    -------
    PatternSweep
        ``.n_groups``, ``.slowest_merge_rate``, ``.group_consensus`` over
        ``.deltas``; ``.plot()``.

    Raises
    ------
    DimensionError, NotEquitableError, TypeError, ValueError
        As :func:`asymptotic_pattern`; ValueError for a bad ``deltas``.

    Warns
    -----
    HurwitzWarning, PrecisionWarning
        As :func:`asymptotic_pattern` (one warning for the whole grid).

    See Also
    --------
    asymptotic_pattern, gcons_control.plotting.plot_pattern_vs_coupling

    Examples
    --------
    >>> import control
    >>> import numpy as np
    >>> from gcons_control import paper_network, harmonic_oscillator
    >>> A, B = harmonic_oscillator()
    >>> K = control.care(A, B, np.eye(2))[2]
    >>> sw = pattern_vs_coupling(A, B, K, paper_network(), np.geomspace(0.01, 100, 9))
    >>> sw.n_groups.tolist()
    [3, 3, 3, 3, 3, 3, 3, 3, 3]
    """
    port, (net, deltas) = agent_arguments(args, ("net", "deltas"), "pattern_vs_coupling", dt=dt,
                                   strict_dtype=True)
    A, B, K, dt = port.A, port.B_w, port.C_z, port.dt
    check_network(net)
    _routes.dense_route(method, 0)        # validates method
    progress = check_progress(progress)
    try:
        d = np.array(deltas, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterTypeError("deltas must be an array_like of real numbers") from None
    if d.size == 0:
        raise ParameterError("deltas must contain at least one coupling strength")
    if not np.all(np.isfinite(d)) or np.any(d <= 0):
        raise ParameterError("deltas (coupling strengths) must all be finite and > 0, "
                         f"got min {np.nanmin(d)!r}")
    tols = _tolerances(tol, eig_tol, group_tol)
    warn_if_stable(A, dt, tols[0])
    eng = _PatternEngine(A, B, K, net, *tols, dt=dt, method=method,
                         dense_limit=dense_limit)
    pats = []
    with progress_bar(d.size, desc="asymptotic pattern over delta", unit="delta",
                      enabled=progress) as bar:
        for x in d:
            pats.append(eng.at(float(x)))
            bar.update(1)
    pats = tuple(pats)
    _warn_undecided(pats)
    gb, pb, _, _ = paper_bounds(net, dense_limit=dense_limit)
    arrays = dict(
        n_groups=np.array([p.n_groups for p in pats], dtype=int),
        slowest_merge_rate=np.array([p.slowest_merge_rate for p in pats], dtype=float),
        group_consensus=np.array([p.group_consensus for p in pats], dtype=bool),
        group_consensus_rate=np.array([p.group_consensus_rate for p in pats],
                                      dtype=float))
    readonly(d, *arrays.values())
    return PatternSweep(
        deltas=d, groups=tuple(p.groups for p in pats), patterns=pats,
        paper_group_bound=gb, paper_pattern_bound=pb,
        theorem3_n_groups=(None if eng.theorem3 is None else len(eng.theorem3)),
        **arrays)
