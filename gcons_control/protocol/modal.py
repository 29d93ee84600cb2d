r"""Mode-by-mode stability of the closed loop (4) and the error system (9).

By the Kronecker property used in the proof of Theorem 1, ``I (x) A -
delta M (x) BK`` is Hurwitz iff ``A - delta lambda BK`` is Hurwitz for every
``lambda`` in ``sigma(M)`` (triangularize ``M`` by a Schur transform): the
``n L`` poles of the network are those of ``L`` blocks of size ``n``.
:func:`modal_stability` answers the stability questions of the paper this
way -- group consensus (``M = L-hat``, Theorem 1), the motion on the group
consensus manifold (``M = L_G``) and the final-state pattern (nonzero
``sigma(L)``, Theorem 3) -- with one three-valued rule
(:func:`gcons_control._stability.stability_states`: stable, unstable or
undecided, each eigenvalue against its own error bound) and the zero eigenvalues known by their number (Lemma 1), never by a
threshold.

In discrete time (``dt`` a period or True; e.g. agents sampled by
`control.c2d`) the same holds with the unit circle in place of the
imaginary axis: under Assumption 1 the network reaches group consensus for
every ``x(0)`` iff ``A - delta lambda BK`` is Schur for every ``lambda`` in
``sigma(L-hat)`` (a discrete Theorem 1), and Theorem 3's final states are
``(Pi (x) A^k) x(0)``.  The sparse route (``method="sparse"``, and ``"auto"`` above the
dense size) never forms L-hat densely: a Krylov-Schur iteration on L-hat
keeps the Ritz values whose modes are rightmost, each checked by its
residual, and a failure is a ``ConvergenceError``, never a silent answer
(argument and algorithm: ``docs/architecture.md``, *Algorithms*).

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs", eqs. (4), (9), (17), (18), (23); Theorems 1 and 3.
"""

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import control

from .._progress import honours_progress
from .. import _grouping, _routes, _stability, _tolerances
from .._validation import (
    check_choice,
    check_delta,
    check_network,
    check_progress,
    check_tol,
    is_discrete,
    warn_if_stable,
)
from .._results import Result, fmt_complex as _fmt_complex, readonly
from ..exceptions import ConvergenceError, PrecisionWarning
from ..graph import topology
from .agent import agent_arguments, mode_system
from ..graph.spectral import eigenvalues, zero_eigenvalue_count
from ._spectra import fold_conjugates

__all__ = ["modal_stability", "ModalStability"]

_MODES = ("reduced", "quotient", "laplacian")

#: Up to this many modes the verdict comes from python-control: each mode
#: as a `control.StateSpace` (:meth:`ModalStability.mode`) and its
#: ``poles()``; above it one batched eigendecomposition of the stacked
#: mode matrices (the same rule: :func:`gcons_control._stability.eigenvalue_margins`).
POLES_MODES = 32

#: Modes kept by the sparse route of ``method="sparse"``: the eigenvalues of
#: L-hat whose poles are the rightmost (discrete: largest) -- and, for
#: ``modes="quotient"`` above the dense size, ARPACK's count per run.
ARPACK_K = 6


@dataclass(frozen=True, eq=False, repr=False)
class ModalStability(Result):
    """Stability of ``A - delta lambda BK`` for every mode ``lambda``.

    Attributes
    ----------
    modes : str
        ``"reduced"`` (sigma(L-hat): group consensus, Theorem 1),
        ``"quotient"`` (nonzero sigma(L_G)) or ``"laplacian"`` (nonzero
        sigma(L): the pattern of Theorem 3).
    delta : float
        Coupling strength.
    eigenvalues : ndarray of complex
        One entry per mode: each real eigenvalue, and each conjugate pair
        once, by its member with positive imaginary part.  Sorted by real,
        then imaginary part.
    conjugate_pair : ndarray of bool
        True where the entry stands for a conjugate pair ``lambda, conj
        lambda``.  Its poles are those of the real ``2n x 2n`` realization,
        i.e. the poles of both members of the pair.
    poles : tuple of ndarray
        Poles of each mode (``n`` for a real eigenvalue, ``2n`` for a pair).
    abscissas : ndarray of float
        Spectral abscissa ``max Re`` of each mode's poles (in discrete
        time the spectral radius ``max |.|``).
    hurwitz : ndarray of bool
        Every eigenvalue ``mu_i`` of the mode left of the imaginary axis by
        more than its own error margin, ``Re mu_i < -tol ||M||_F / s_i`` in
        the balanced mode matrix ``M`` (``s_i`` its reciprocal condition
        number), the rule of :func:`gcons_control._stability.hurwitz_margin`;
        in discrete time Schur, ``|mu_i| < 1 - tol ||M||_F / s_i``
        (:func:`gcons_control._stability.schur_margin`).
    is_stable : bool
        Every mode Hurwitz (True when there are no modes).  For a partial
        spectrum (``complete=False``): every *computed* mode.
    uncertain : ndarray of bool
        Modes that double precision cannot decide: an eigenvalue within
        its own error margin of the boundary (neither certified inside nor
        outside; :func:`gcons_control._stability.stability_states`).  They
        count as not Hurwitz, and a ``PrecisionWarning`` says so when no
        other mode is certainly unstable.
    abscissa : float
        Largest abscissa (discrete: spectral radius) over the modes
        (``-inf``, discrete 0, when there are none).  On the sparse route
        it is that of the rightmost (largest) pole found by the Krylov
        iteration.
    n_zero : int
        Number of zero eigenvalues (Lemma 1: ``f - f_G``, ``f_G`` or ``f``):
        left out for ``"quotient"`` and ``"laplacian"`` (their mode is ``A``
        itself), kept -- and Hurwitz only if ``A`` is -- for ``"reduced"``.
    tol : float
        Hurwitz margin used.
    method : str
        ``"dense"`` (every eigenvalue, LAPACK) or ``"sparse"`` (iterative:
        the modes of the rightmost, or largest, poles).
    complete : bool
        True when every eigenvalue was used, so the poles are the whole
        spectrum of the Kronecker matrix; False for ``method="sparse"``,
        which uses the modes of the rightmost (discrete: largest) poles of
        the error system only -- the ones that decide ``is_stable`` and
        ``abscissa``.
    dt : 0, True or float
        Time domain (python-control's meaning).
    port : AgentPort
        The agent and its port (:func:`gcons_control.agent_port`); the
        mode of any ``lambda`` is :meth:`mode`.
    """

    modes: str
    delta: float
    eigenvalues: np.ndarray
    conjugate_pair: np.ndarray
    poles: tuple
    abscissas: np.ndarray
    hurwitz: np.ndarray
    is_stable: bool
    abscissa: float
    n_zero: int
    tol: float
    method: str = "dense"
    complete: bool = True
    dt: object = 0
    port: object = field(default=None, repr=False)
    uncertain: np.ndarray = None

    def mode(self, lam):
        r"""The mode of the eigenvalue ``lam`` as a `control.StateSpace`.

        The agent's port loop closed by the gain ``delta * lam``
        (`control.feedback`): state matrix ``A - delta lam B_w C_z``; for a
        complex ``lam`` the real ``2n x 2n`` realization of the pair ``lam,
        conj lam``.  ``lam`` may be any number, not only an eigenvalue of
        the network.

        Parameters
        ----------
        lam : complex

        Returns
        -------
        control.StateSpace
            Inputs: a reference added at the port inputs; outputs: the
            port outputs; the agent's ``dt``.

        Examples
        --------
        >>> import gcons_control as gc
        >>> A, B = gc.harmonic_oscillator()
        >>> ms = gc.modal_stability(A, B, [[1.0, 1.0]], gc.paper_network(), 2.0)
        >>> ms.mode(0.5).poles().round(4)     # s^2 + s + 2: A - 2 * 0.5 * BK
        array([-0.5+1.3229j, -0.5-1.3229j])
        """
        return mode_system(self.port, self.delta * complex(lam))

    def damp(self):
        """Natural frequency, damping ratio and poles of every mode, as
        `control.damp` defines them (discrete poles through ``log(p) / dt``).

        Returns
        -------
        list of (wn, zeta, poles)
            One `control.damp` triple per entry of ``eigenvalues``.
        """
        return [control.damp(self.mode(lam), doprint=False) for lam in self.eigenvalues]

    _repr_fields = ("modes", "delta", "is_stable", "abscissa")

    @property
    def discrete(self):
        """True for discrete-time agents (``dt`` a period or True)."""
        return is_discrete(self.dt)

    def plot(self, ax=None, **kwargs):
        """Draw the poles of every mode; see
        :func:`gcons_control.plotting.plot_modal_poles`."""
        from ..plotting import plot_modal_poles

        return plot_modal_poles(self, ax=ax, **kwargs)

    @property
    def n_modes(self):
        """Number of modes (conjugate pairs counted once)."""
        return len(self.eigenvalues)

    @property
    def critical_eigenvalue(self):
        """Eigenvalue of the mode with the largest abscissa (None if no
        modes)."""
        if self.n_modes == 0:
            return None
        return complex(self.eigenvalues[int(np.argmax(self.abscissas))])

    @property
    def unstable_eigenvalues(self):
        """Eigenvalues of the modes that are not Hurwitz."""
        return self.eigenvalues[~self.hurwitz]

    def all_poles(self):
        """Concatenation of every mode's poles (the spectrum of the
        corresponding Kronecker system, e.g. ``error_system`` for
        ``modes="reduced"``, when ``complete``)."""
        if not self.poles:
            return np.zeros(0, dtype=complex)
        return np.concatenate(self.poles)

    def __str__(self):
        verdict = "stable" if self.is_stable else "NOT stable"
        unc = self.uncertain if self.uncertain is not None else np.zeros(self.n_modes, bool)
        if not self.is_stable and np.all(self.hurwitz | unc):
            verdict = "undecided in double precision"
        part = "" if self.complete else ", partial spectrum: the deciding modes"
        what, rule = ("radius", "Schur") if self.discrete else ("abscissa", "Hurwitz")
        dom = f", discrete time dt={self.dt}" if self.discrete else ""
        head = (f"Modal stability of A - delta*lambda*BK over {self.modes} "
                f"modes, delta = {self.delta:.6g}{dom}: {verdict} "
                f"({what} {self.abscissa:.6g}{part})")
        lines = [head, f"{'lambda':>24} {'pair':>5} {what:>12} "
                       f"{rule:>8}"]
        for lam, pair, a, h, u in zip(self.eigenvalues, self.conjugate_pair,
                                      self.abscissas, self.hurwitz, unc):
            lam_s = (f"{lam.real:.6g}" if not pair
                     else f"{lam.real:.6g}±{abs(lam.imag):.6g}j")
            lines.append(f"{lam_s:>24} {('yes' if pair else ''):>5} "
                         f"{a:>12.6g} {('yes' if h else 'no'):>8}"
                         + ("  (within the error bound)" if not h and u else ""))
        if self.n_zero and self.modes != "reduced":
            lines.append(f"({self.n_zero} zero eigenvalue(s) left out: their "
                         "mode is A itself)")
        return "\n".join(lines)



# ---------------------------------------------------------------------------
# the eigenvalues of the modes
# ---------------------------------------------------------------------------

_SIZE = {"reduced": lambda net: net.nonrepresentatives.size,
         "quotient": lambda net: net.n_clusters,
         "laplacian": lambda net: net.n_agents}


def _arpack(op, size, k, which):
    k = max(1, min(k, size - 2))
    try:
        return spla.eigs(op, k=k, which=which, return_eigenvectors=False,
                         ncv=min(size, max(2 * k + 1, 20)), maxiter=50 * size)
    except spla.ArpackNoConvergence as exc:
        raise ConvergenceError(
            f"ARPACK (scipy.sparse.linalg.eigs, which={which!r}, k={k}) did not "
            f"converge on the {size} x {size} matrix ({exc}); retry with "
            "method='dense' if it fits") from None


def _spectrum(net, which, nonzero, method, dense_limit):
    """``(eigenvalues, complete)`` of L-hat, L_G or L.

    Dense (every eigenvalue, zeros exact by count) on the dense route;
    otherwise (only ``which="quotient"``, ``nonzero=True`` takes it) the
    partial nonzero spectrum of L_G by :func:`_quotient_arpack`.
    """
    size = _SIZE[which](net)
    if _routes.dense_route(method, size, dense_limit=dense_limit) == "dense":
        return eigenvalues(net, which, nonzero=nonzero, dense_limit=dense_limit), True
    return _quotient_arpack(net), False


def _source_shift(net, c):
    """``c E``: Brauer's deflation of every source component of the quotient.

    A source component ``S`` of the quotient graph receives no edge from
    outside, so its rows of L_G are zero outside its columns: L_G is block
    triangular with ``L_G[S, S]`` a diagonal block, whose one zero
    eigenvalue (Lemma 1) has the right eigenvector ``1_S``.  Adding ``c 1_S
    e_r^T`` (``r`` the first cluster of ``S``) keeps that block form and
    moves this zero to ``c e_r^T 1_S = c`` (Brauer), every other eigenvalue
    unchanged: ``L_G + c E`` has the nonzero spectrum of L_G and ``f_G``
    copies of ``c``.
    """
    q = topology.quotient_condensation(net)
    rows = np.flatnonzero(q.is_source[q.labels])
    first = np.full(q.n_components, -1, dtype=np.intp)
    first[q.labels[rows[::-1]]] = rows[::-1]
    N = net.n_clusters
    return sp.csr_array((np.full(rows.size, float(c)), (rows, first[q.labels[rows]])),
                        shape=(N, N))


def _quotient_arpack(net):
    """Nonzero eigenvalues of L_G by ARPACK's 'SR' and 'LM' runs (partial).

    The ``f_G`` zeros (Lemma 1) are moved out of the way before ARPACK
    runs, so nothing is removed from its output: 'SR' runs on ``L_G + c E``
    (:func:`_source_shift`, ``c = 2 ||L_G||_1``, right of every eigenvalue),
    'LM' on L_G itself (the zeros are its smallest in modulus), each asking
    for at most the ``N - f_G`` nonzero eigenvalues.  Values of the two
    runs within ARPACK's accepted residual (``ARPACK_RTOL ||L_G||_1``) of
    each other are one.
    """
    size = net.n_clusters
    Lq = sp.csr_array(net.quotient_laplacian)
    norm = float(abs(Lq).sum(axis=0).max()) if Lq.nnz else 0.0   # >= |lambda|
    k = min(ARPACK_K, size - zero_eigenvalue_count(net, which="quotient",
                                                   method="combinatorial"))
    if k <= 0:
        return np.zeros(0, dtype=complex)
    sr = _arpack(sp.csr_array(Lq + _source_shift(net, 2.0 * norm)), size, k, "SR")
    lam = np.concatenate([sr, _arpack(Lq, size, k, "LM")])
    groups = _grouping.group_close(lam, _tolerances.ARPACK_RTOL * norm)
    return np.array([lam[g[0]] for g in groups], dtype=complex)


# ---------------------------------------------------------------------------
# the sparse route: rightmost (or largest) eigenvalues of the mode operator
# ---------------------------------------------------------------------------

#: Convergence tolerance of the Krylov-Schur iteration (Ritz residuals
#: relative to a bound of ``||L-hat||``); every returned pair is then
#: checked against ``_tolerances.ARPACK_RTOL`` times that bound.
OPERATOR_ARPACK_TOL = 1e-11


def _reduced_matrix(net):
    """L-hat for repeated products: the sparse matrix when its fill-in is
    small (at most 4 times the parts of :func:`reduced_laplacian_parts`),
    else the sparse-plus-rank-N operator ``L~ v - R (Gamma v)``; with a
    bound of ``||L-hat||_2`` (``sqrt(||.||_1 ||.||_inf)`` of the parts)."""
    from ..graph.quotient import reduced_laplacian_parts

    Lt, G, R = reduced_laplacian_parts(net)
    sizes = np.bincount(np.asarray(net.labels)[net.nonrepresentatives],
                        minlength=net.n_clusters)
    fill = int(Lt.nnz + np.dot(sizes, np.diff(sp.csr_array(G).indptr)))
    parts = Lt.nnz + G.nnz + R.nnz
    absL = abs(sp.csr_array(Lt)) + abs(sp.csr_array(R)) @ abs(sp.csr_array(G))
    n1 = float(absL.sum(axis=0).max()) if absL.nnz else 0.0
    ninf = float(absL.sum(axis=1).max()) if absL.nnz else 0.0
    norm = math.sqrt(n1 * ninf)
    if fill <= 4 * max(parts, 1):
        return sp.csr_array(net.reduced_laplacian_sparse()), norm
    return net.reduced_laplacian_operator(), norm


def _mode_score(A, BK, delta, theta, discrete):
    """``max Re`` (continuous) or ``max |.|`` (discrete) of the poles of
    ``A - delta theta BK`` for each ``theta`` (complex)."""
    theta = np.asarray(theta, dtype=complex)
    ev = np.linalg.eigvals(A[None] - (delta * theta)[:, None, None] * BK[None])
    return (np.abs(ev) if discrete else ev.real).max(axis=1), ev


def _triangular_eigenvectors(S, idx):
    """Unit eigenvectors of the upper triangular ``S`` for its diagonal
    entries ``idx`` (back substitution; a repeated diagonal entry gets the
    nearest nonsingular perturbation of the shifted block)."""
    import scipy.linalg as sla

    p = S.shape[0]
    X = np.zeros((p, len(idx)), dtype=complex)
    tiny = np.finfo(float).eps * max(np.abs(S).max(initial=0.0), np.finfo(float).tiny)
    for c, j in enumerate(idx):
        j = int(j)
        x = np.zeros(p, dtype=complex)
        x[j] = 1.0
        if j:
            T = S[:j, :j] - S[j, j] * np.eye(j)
            d = np.diag(T).copy()
            d[np.abs(d) < tiny] = tiny
            T[np.diag_indices(j)] = d
            x[:j] = sla.solve_triangular(T, -S[:j, j])
        X[:, c] = x / np.linalg.norm(x)
    return X


def _cluster_means(S, kk, Q, beta, res_tol, theta):
    """The kept Ritz values ``theta`` (the first ``kk`` of the Schur form
    ``S``) replaced by the mean of their cluster of numerically equal Ritz
    values (:func:`gcons_control._grouping.eigenvalue_groups`); only Ritz
    values with residual ``<= res_tol`` take part."""
    p = S.shape[0]
    X = _triangular_eigenvectors(S, np.arange(p))
    res = np.abs(beta * (Q[p - 1:p, :p] @ X)[0]) if beta else np.zeros(p)
    ok = np.flatnonzero(res <= res_tol)
    ok = np.union1d(ok, np.arange(kk))
    diag = np.diag(S)[ok]
    w, cond = _grouping.eigenvalue_condition(_sub(S, ok))
    # eigenvalue_condition returns LAPACK's order: match it to diag(S)[ok]
    from scipy.optimize import linear_sum_assignment

    r, c = linear_sum_assignment(np.abs(diag[:, None] - w[None, :]))
    label = np.empty(ok.size, dtype=np.intp)
    groups = _grouping.eigenvalue_groups(w, cond, float(np.linalg.norm(S)))
    glabel = np.empty(w.size, dtype=np.intp)
    for g, members in enumerate(groups):
        glabel[list(members)] = g
    label[r] = glabel[c]
    out = theta.copy()
    for j in range(kk):
        pos = int(np.flatnonzero(ok == j)[0])
        members = np.flatnonzero(label == label[pos])
        if members.size > 1:
            out[j] = complex(diag[members].mean())
    return out


def _sub(S, idx):
    """The Ritz values ``diag(S)[idx]`` as the diagonal of a triangular
    matrix with the couplings of ``S`` among them (a principal submatrix of
    a triangular matrix has exactly those eigenvalues)."""
    return S[np.ix_(idx, idx)]


def operator_modes(A, BK, net, delta, *, discrete, progress=True, v0=None):
    r"""Rightmost (continuous) or largest-modulus (discrete) eigenvalues of
    the mode operator ``T: X -> X A^T - delta L-hat X (BK)^T`` on ``X`` of
    size ``(L - N) x n`` (``vec`` row-major: ``T = I (x) A - delta L-hat (x)
    BK``, the state matrix of the error system (9)), with L-hat applied
    sparse (never dense).

    The Krylov space of ``T`` from a start ``v (x) w`` lies in ``K_p(L-hat,
    v) (x) R^n``, and on it ``T`` is ``I (x) A - delta H_p (x) BK`` with
    ``H_p`` the Arnoldi matrix of L-hat: the Ritz values of ``T`` are the
    poles of ``A - delta theta BK`` over the Ritz values ``theta`` of
    L-hat.  So ``T`` is solved by a Krylov-Schur iteration on L-hat (size
    ``L - N``, not ``(L - N) n``) whose restarts keep the ``ARPACK_K``
    Ritz values ``theta`` with the rightmost (largest) poles -- ARPACK's
    ``which="LR"`` (``"LM"``) on ``T`` with the Kronecker structure used.
    Each kept eigenpair is checked by its residual: ``||L-hat y - theta
    y|| <= ARPACK_RTOL ||L-hat||``, so ``(y (x) w, mu)`` has residual at
    most ``delta ||BK|| ARPACK_RTOL ||L-hat||`` on ``T``.

    The start is ``L-hat g`` for a fixed generic (seeded random) ``g``: it
    lies in the range of L-hat, which is the invariant complement of the
    null space (0 is a semisimple eigenvalue of L -- its ``f`` zeros have
    ``f`` independent right null vectors, one per source component -- and
    so of L-hat, whose minimal polynomial divides that of L by the block
    triangular form of Lemma 2), so the Krylov space is the cyclic
    subspace of L-hat there.  It holds every distinct
    nonzero eigenvalue and none of the ``f - f_G`` zeros (Lemma 1), which
    therefore never take a Ritz value and are never removed from the
    output; an early breakdown (an invariant subspace) gives the nonzero
    eigenvalues exactly.  When L-hat is zero there is no nonzero
    eigenvalue and the result is empty.  A start ``v0`` given by the
    caller should lie in that range too.

    Returns ``(lambdas, mus, lam_accuracy, vector)``: the eigenvalues of
    L-hat of the kept modes, their critical poles, the accuracy
    ``ARPACK_RTOL ||L-hat||`` and the critical Ritz vector.
    """
    from scipy.linalg import lapack
    import scipy.linalg as sla

    from .._progress import progress_bar

    Lh, normL = _reduced_matrix(net)
    m = Lh.shape[0]
    if v0 is None:
        v0 = Lh @ np.random.default_rng(0).standard_normal(m)
    if not np.any(v0):
        empty = np.zeros(0, dtype=complex)
        return empty, empty, _tolerances.ARPACK_RTOL * normL, np.zeros(m, dtype=complex)
    k = max(1, min(ARPACK_K, m - 2))
    p = min(m, max(2 * k + 10, 30))
    conv_tol = OPERATOR_ARPACK_TOL * max(normL, np.finfo(float).tiny)
    V = np.zeros((m, p + 1), dtype=complex)
    H = np.zeros((p + 1, p), dtype=complex)
    V[:, 0] = v0 / np.linalg.norm(v0)
    j0 = 0
    maxit = max(300, 10 * m // p)
    with progress_bar(None, desc=f"Krylov-Schur on the {m * A.shape[0]}-state error "
                                 "system", unit="restart", enabled=progress) as bar:
        for it in range(maxit):
            for j in range(j0, p):
                w = Lh @ V[:, j]
                for _ in range(2):          # classical Gram-Schmidt, twice
                    c = (w.conj() @ V[:, :j + 1]).conj()     # V^H w, no copy of V
                    w = w - V[:, :j + 1] @ c
                    H[:j + 1, j] += c
                beta = np.linalg.norm(w)
                H[j + 1, j] = beta
                if beta <= conv_tol * 1e-3:     # invariant subspace: exact Ritz values
                    p_eff = j + 1
                    break
                V[:, j + 1] = w / beta
            else:
                p_eff = p
            S, Q = sla.schur(H[:p_eff, :p_eff], output="complex")
            theta = np.diag(S)
            score, _ = _mode_score(A, BK, delta, theta, discrete)
            order = np.argsort(-score, kind="stable")
            kk = min(k, p_eff)
            # residuals of the k wanted Ritz pairs: |h_{p+1,p}| |last entry|
            if p_eff == p:
                Xs = _triangular_eigenvectors(S, order[:kk])
                last = (Q[p_eff - 1:p_eff, :] @ Xs)[0]
                done = bool(np.all(np.abs(H[p_eff, p_eff - 1] * last) <= conv_tol))
            else:
                done = True
            bar.update(1)
            # keep the wanted ones and a buffer (so that no wanted conjugate
            # pair or near tie is cut at the boundary)
            keep = min(p_eff - 1, kk + max(4, kk)) if not done else kk
            select = np.zeros(p_eff, dtype=np.int32)
            select[order[:keep]] = 1
            if 0 < keep < p_eff:
                S, Q, _, mm, _, _, info = lapack.ztrsen(select, S, Q, job="N")
                if info != 0:       # pragma: no cover - LAPACK failure
                    raise ConvergenceError(f"ztrsen failed (info={info})")
            if done:
                break
            b = H[p_eff, p_eff - 1] * Q[p_eff - 1, :keep]
            kk = keep
            # Krylov-Schur restart: keep the k wanted Schur vectors
            Vk = V[:, :p] @ Q[:, :kk]
            vnext = V[:, p].copy()
            V[:] = 0
            H[:] = 0
            V[:, :kk] = Vk
            V[:, kk] = vnext
            H[:kk, :kk] = S[:kk, :kk]
            H[kk, :kk] = b
            j0 = kk
        else:
            raise ConvergenceError(
                f"the Krylov-Schur iteration on L-hat ({m} x {m}) for the "
                f"{'largest' if discrete else 'rightmost'} poles of the error system "
                f"did not converge in {maxit} restarts; retry with method='dense' if "
                "it fits")
    # eigenpairs of the kept block, each checked by its true residual
    Sk = S[:kk, :kk]
    theta = np.diag(Sk).copy()
    X = _triangular_eigenvectors(Sk, np.arange(kk))
    Y = V[:, :p_eff] @ (Q[:, :kk] @ X)
    Y /= np.linalg.norm(Y, axis=0)
    res = np.linalg.norm(Lh @ Y - Y * theta[None, :], axis=0)
    if np.any(res > _tolerances.ARPACK_RTOL * normL):
        raise ConvergenceError(
            f"eigenpair residual {res.max():.3g} of L-hat exceeds ARPACK_RTOL * "
            f"||L-hat|| = {_tolerances.ARPACK_RTOL * normL:.3g}; retry with method='dense' "
            "if it fits")
    # a defective eigenvalue of L-hat (a k x k Jordan block) appears as a
    # tight cluster of k Ritz values, each only ~eps^(1/k) accurate; their
    # mean is accurate.  Clusters by the one rule of _grouping.eigenvalue_groups
    # (relative to the Ritz values' condition), among the Ritz values that
    # pass the residual check.
    theta = _cluster_means(S[:p_eff, :p_eff], kk, Q, H[p_eff, p_eff - 1] if p_eff == p
                           else 0.0, _tolerances.ARPACK_RTOL * normL, theta)
    score, ev = _mode_score(A, BK, delta, theta, discrete)
    key = np.abs(ev) if discrete else ev.real
    mus = ev[np.arange(theta.size), key.argmax(axis=1)]
    start = Y[:, int(np.argmax(score))]
    return theta, mus, _tolerances.ARPACK_RTOL * normL, start


def fold_recovered(lams, acc):
    """Distinct recovered eigenvalues of L-hat, one per conjugate pair
    (``Im >= 0``; real when ``|Im| <= acc``), as a complex array with
    conjugates restored so that :func:`fold_conjugates` pairs them."""
    z = np.asarray(lams, dtype=complex)
    z = np.where(np.abs(z.imag) <= acc, z.real + 0j, z)
    z = np.where(z.imag < 0, np.conj(z), z)
    groups = _grouping.group_close(z, acc) if z.size else []
    reps = [z[g[0]] for g in groups]
    out = []
    for r in reps:
        out.append(r)
        if r.imag != 0:
            out.append(np.conj(r))
    return np.array(out, dtype=complex)


def _mode_eigenvalues(net, modes, method, dense_limit, A, BK, delta, discrete,
                      progress):
    """``(eigenvalues, n_zero, route, complete)`` of the chosen spectrum.

    Dense route: every eigenvalue (zeros exact, by their Lemma-1 count).
    Sparse route for ``"reduced"`` and ``"laplacian"``: the intra-cluster
    modes are those of the operator of :func:`operator_modes` (its
    rightmost, or in discrete time largest, eigenvalues: the ones that
    decide), the quotient modes of ``"laplacian"`` from sigma(L_G)
    without its ``f_G`` zeros (:func:`_spectrum`).
    """
    n_zero = zero_eigenvalue_count(net, which=modes, method="combinatorial")
    route = _routes.dense_route(method, _SIZE[modes](net), dense_limit=dense_limit)
    if route == "dense" or modes == "quotient":
        ev, complete = _spectrum(net, modes, modes != "reduced", method, dense_limit)
        return ev, n_zero, "dense" if complete else "sparse", complete
    # the Krylov iteration runs in the range of L-hat: no zero eigenvalue
    # among its output, whose f - f_G zeros (Lemma 1) are known by count
    lams, _, acc, _ = operator_modes(A, BK, net, delta, discrete=discrete,
                                      progress=progress)
    ev = fold_recovered(lams, acc)
    if modes == "reduced" and zero_eigenvalue_count(net, which="reduced",
                                                    method="combinatorial"):
        ev = np.r_[np.zeros(1, complex), ev]      # their mode is A itself
    if modes == "laplacian":
        evq, _ = _spectrum(net, "quotient", True, "auto", dense_limit)
        ev = np.r_[evq, ev]
    return ev, n_zero, "sparse", False


def _mode_matrices(A, BK, delta, lam, pair):
    """Real matrices of the modes: ``A - delta lam BK`` for a real ``lam``
    (``n x n``), the real ``2n x 2n`` realization
    ``[[A - d Re(l) BK, d Im(l) BK], [-d Im(l) BK, A - d Re(l) BK]]``
    (spectrum ``sigma(M) U sigma(conj M)``, same 2-norm as ``M``) for a
    pair."""
    real_l = lam[~pair].real
    Mr = A[None] - delta * real_l[:, None, None] * BK[None]
    Ar = A[None] - delta * lam[pair].real[:, None, None] * BK[None]
    Ai = delta * lam[pair].imag[:, None, None] * BK[None]
    Mp = np.concatenate([np.concatenate([Ar, Ai], axis=2),
                         np.concatenate([-Ai, Ar], axis=2)], axis=1)
    return Mr, Mp


@honours_progress
def modal_stability(*args, modes="reduced", method="auto", tol=None, dense_limit=None,
                    dt=None, progress=True):
    r"""Stability of ``A - delta lambda BK`` for every eigenvalue ``lambda``.

    By the Kronecker property (proof of Theorem 1), ``I (x) A - delta M (x)
    BK`` is Hurwitz iff ``A - delta lambda BK`` is Hurwitz for every
    ``lambda`` in ``sigma(M)``.  A conjugate pair ``lambda, conj(lambda)``
    is one mode, reported once, with the real ``2n x 2n`` realization
    ``[[A - delta Re(lambda) BK, delta Im(lambda) BK], [-delta Im(lambda)
    BK, A - delta Re(lambda) BK]]``; the union of the modes' poles is the
    spectrum of the Kronecker system (``error_system(...).poles()`` for
    ``modes="reduced"``).  Each eigenvalue of a mode must be left of the
    axis by more than its own error bound in the balanced mode matrix, so
    the verdict does not depend on the state units and is the same for
    ``(c W, delta / c)`` as for ``(W, delta)``.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like
        Agent model (eq. (1)) and gain, shapes (n, n), (n, n_u), (n_u, n).
    net : ClusteredNetwork
        Equitable clustered network.
    delta : float
        Coupling strength, finite and > 0.
    modes : {"reduced", "quotient", "laplacian"}, optional
        Which spectrum: ``"reduced"`` (default) sigma(L-hat), the error
        dynamics (9) (group consensus iff all Hurwitz, Theorem 1); its
        ``f - f_G`` zero eigenvalues (a network that is not group
        consensusable) are kept: their mode is ``A``.  ``"quotient"`` the
        nonzero eigenvalues of L_G (eq. (7), the motion on the group
        consensus manifold); ``"laplacian"`` the nonzero eigenvalues of L
        (all Hurwitz = the pattern of Theorem 3).  The ``f_G`` and ``f``
        zero eigenvalues of the last two (Lemma 1) are left out by their
        number, never by a threshold, and counted in ``n_zero``.
    method : {"auto", "dense", "sparse"}, optional
        ``"dense"``: every eigenvalue by LAPACK (``DenseTooLargeError``
        above ``dense_limit``).  ``"sparse"``: only the intra-cluster modes
        that decide the verdict and the abscissa (the rightmost, discrete:
        largest, ``ARPACK_K = 6`` of them, by a Krylov method on L-hat;
        ``complete=False``), the quotient modes from the dense sigma(L_G).  ``"auto"``: dense up
        to ``gcons_control._tolerances.AUTO_DENSE_SIZE = 1500`` eigenvalues,
        sparse above.  ``modes="quotient"`` is dense up to the dense size
        (ARPACK on L_G above it, a partial spectrum).
    tol : float, optional
        Stability margin, a multiple of each eigenvalue's first-order error
        bound (default ``gcons_control._tolerances.HURWITZ_RTOL = 100 eps``):
        Hurwitz ``Re mu_i < -tol ||M||_F / s_i``, Schur ``|mu_i| < 1 - tol
        ||M||_F / s_i``, in the balanced mode matrix.
    dense_limit : int, optional
        The dense-size guard (default ``gcons_control._tolerances.DENSE_LIMIT``).
    dt : None, 0, True or float, optional
        Time domain with python-control's meaning: 0 continuous (Hurwitz),
        ``True`` or a period ``h > 0`` discrete (Schur; ``abscissa`` and
        ``abscissas`` are then spectral radii).  Default: the agent's
        ``dt`` when ``A`` is a python-control ``StateSpace`` agent model
        (then ``B`` must be None; a given ``dt`` must agree), else 0.
    progress : bool, optional
        Progress bar (matrix-vector products of ARPACK) on the sparse
        route, shown after a few seconds; False for none.

    Returns
    -------
    ModalStability
        Per-mode eigenvalues, poles, abscissas and Hurwitz flags;
        ``.is_stable`` and ``.abscissa`` (worst mode).

    Raises
    ------
    DimensionError, ParameterError, NotEquitableError
        As :func:`gcons_control.protocol.closedloop.closed_loop`;
        ParameterError also for an unknown ``modes`` or ``method``.
    ConvergenceError
        ARPACK did not converge, or an eigenpair failed its residual check
        (``method="sparse"``).

    Warns
    -----
    HurwitzWarning
        If ``A`` is Hurwitz (in discrete time: Schur).

    See Also
    --------
    gcons_control.protocol.closedloop.error_system,
    gcons_control.protocol.design.coupling_bounds,
    gcons_control.protocol.admissible.admissible_coupling

    Notes
    -----
    In the paper: eqs. (9), (17), (18), (23); Theorems 1 and 3.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control.graph.network import ClusteredNetwork
    >>> from gcons_control.protocol.modal import modal_stability
    >>> W = np.zeros((4, 4))
    >>> W[1, 0] = W[3, 2] = 1.0; W[2, 0] = W[3, 0] = 0.5
    >>> net = ClusteredNetwork(W, [(0, 1), (2, 3)])
    >>> A, B, K = [[1.0]], [[1.0]], [[2.0]]   # unstable scalar agent
    >>> ms = modal_stability(A, B, K, net, 0.4)
    >>> ms.is_stable, ms.eigenvalues.real.round(3)
    (False, array([1. , 1.5]))
    >>> modal_stability(A, B, K, net, 0.6).is_stable
    True
    >>> modal_stability(A, B, K, net, 0.6, modes="laplacian").is_stable
    False

    A sampled agent carries its ``dt`` (``control.c2d``, zero-order hold);
    the paper's ``delta = 2.5`` fails at ``h = 0.5``:

    >>> import control
    >>> from gcons_control import paper_network, harmonic_oscillator
    >>> Ad = control.c2d(control.ss(*harmonic_oscillator(), np.eye(2), 0), 0.5)
    >>> P = control.dare(Ad.A, Ad.B, np.eye(2), np.eye(1))[0]
    >>> Kd = np.linalg.solve(1 + Ad.B.T @ P @ Ad.B, Ad.B.T @ P @ Ad.A)
    >>> ms = modal_stability(Ad, None, Kd, paper_network(), 2.5)
    >>> ms.is_stable, round(ms.abscissa, 3)
    (False, 1.724)
    """
    port, (net, delta) = agent_arguments(args, ("net", "delta"), "modal_stability", dt=dt)
    A, B, K, dt = port.A, port.B_w, port.C_z, port.dt
    delta = check_delta(delta)
    check_network(net)
    check_choice(modes, "modes", _MODES)
    check_choice(method, "method", ("auto", "dense", "sparse"))
    tol = check_tol(tol, "tol", _tolerances.HURWITZ_RTOL)
    progress = check_progress(progress)
    discrete = is_discrete(dt)
    warn_if_stable(A, dt, tol)
    (lam, pair, n_zero, route, complete), (Ab, BKb, fixed) = _modes_and_agent(
        net, modes, method, dense_limit, A, B, K, delta, discrete, tol, progress)
    if lam.size <= POLES_MODES:
        state, absc, poles = _poles_verdict(port, delta, lam, pair, tol, discrete, fixed,
                                            (Ab, BKb))
    else:
        state, absc, poles = _batched_verdict(Ab, BKb, delta, lam, pair, tol, discrete,
                                              fixed)
    state = _zero_modes(state, lam, Ab, tol, discrete)
    hur = state == _stability.STABLE
    uncertain = state == _stability.UNCERTAIN
    readonly(lam, pair, absc, hur, uncertain, *poles)
    if uncertain.any() and not np.any(state == _stability.UNSTABLE):
        warnings.warn(
            f"modal_stability at delta = {delta:.6g}: undecided in double precision: "
            f"{int(uncertain.sum())} mode(s) have an eigenvalue within its own error "
            f"bound of the {'unit circle' if discrete else 'imaginary axis'} (e.g. "
            f"lambda = {_fmt_complex(lam[uncertain][0])}); is_stable is False, "
            "uncertain marks them.  A better-conditioned realization of the agent "
            "(or a delta further from the boundary) decides it", PrecisionWarning,
            stacklevel=3)
    worst = float(np.max(absc)) if absc.size else (0.0 if discrete else -math.inf)
    return ModalStability(
        modes=modes, delta=delta, eigenvalues=lam, conjugate_pair=pair,
        poles=tuple(poles), abscissas=absc, hurwitz=hur,
        is_stable=bool(np.all(hur)), abscissa=worst,
        n_zero=int(n_zero), tol=tol, method=route, complete=bool(complete), dt=dt,
        port=port, uncertain=uncertain)


def _modes_and_agent(net, modes, method, dense_limit, A, B, K, delta, discrete, tol,
                     progress):
    """What every verdict of this module starts from: the modes ``(lam, pair,
    n_zero, route, complete)`` (one of each conjugate pair, sorted) and the
    agent's balanced realization with its fixed boundary eigenvalues
    ``(Ab, BKb, fixed)``."""
    eigs, n_zero, route, complete = _mode_eigenvalues(
        net, modes, method, dense_limit, A, B @ K, delta, discrete, progress)
    _, lam, pair = fold_conjugates(eigs)
    order = np.lexsort((lam.imag, lam.real))
    return (lam[order], pair[order], n_zero, route, complete), balanced_modes(A, B, K, tol,
                                                                          discrete)


def balanced_modes(A, B, K, tol, discrete):
    """``(Ab, BKb, fixed)``: the agent's balanced realization
    (:func:`gcons_control._stability.balanced_agent`) and its fixed boundary
    eigenvalues (:func:`gcons_control._stability.boundary_eigenvalues`),
    where every verdict on a mode is taken."""
    Ab, _, _, BKb = _stability.balanced_agent(A, B, K)
    return Ab, BKb, _stability.boundary_eigenvalues(Ab, tol, discrete=discrete, G=BKb)


def mode_states(balanced, delta, lams, tol, discrete):
    """Three-valued verdicts (``_stability.STABLE``, ``UNCERTAIN``,
    ``UNSTABLE``) and abscissas (discrete: radii) of ``A - delta lam BK``
    for each of ``lams`` (a complex one stands for its conjugate pair), by
    the rule of :func:`modal_stability` in the balanced realization
    ``balanced`` of :func:`balanced_modes`."""
    Ab, BKb, fixed = balanced
    lam = np.asarray(lams, dtype=complex).ravel()
    state, absc, _ = _batched_verdict(Ab, BKb, delta, lam, lam.imag != 0, tol, discrete,
                                      fixed, with_poles=False)
    return _zero_modes(state, lam, Ab, tol, discrete), absc


def _zero_modes(state, lam, Ab, tol, discrete):
    """The mode of ``lambda = 0`` is ``A`` itself: every boundary eigenvalue
    of ``A`` is one that no coupling moves."""
    z = (lam == 0) & (state == _stability.UNCERTAIN)
    if z.any():
        state[z] = _stability.stability_state(
            Ab, tol, discrete=discrete,
            fixed=_stability.boundary_eigenvalues(Ab, tol, discrete=discrete))
    return state


def unstable_error_modes(A, B, K, net, delta, discrete):
    """``(unstable, abscissa)`` of the error modes ``A - delta lambda BK``,
    ``lambda`` in sigma(L-hat) (eq. (12)), by the batched verdict of
    :func:`modal_stability` (no python-control system per mode): the cheap
    check of :func:`gcons_control.protocol.simulation.simulate`.
    ``unstable`` counts only certified-unstable modes."""
    tol = _tolerances.HURWITZ_RTOL
    (lam, pair, *_), (Ab, BKb, fixed) = _modes_and_agent(
        net, "reduced", "auto", None, A, B, K, delta, discrete, tol, False)
    state, absc, _ = _batched_verdict(Ab, BKb, delta, lam, pair, tol, discrete, fixed)
    return bool(np.any(state == _stability.UNSTABLE)), float(np.max(absc, initial=-np.inf))


def _poles_verdict(port, delta, lam, pair, tol, discrete, fixed=None, balanced=None):
    """Per-mode poles from python-control: each mode's `control.StateSpace`
    (:func:`gcons_control.protocol.agent.mode_system`) and its ``poles()``;
    the verdicts by :func:`gcons_control._stability.stability_state` on the
    same mode in the agent's balanced realization (each eigenvalue against
    its own error margin, as every stability decision)."""
    state = np.zeros(lam.size, dtype=int)
    absc = np.zeros(lam.size)
    poles = [None] * lam.size
    if balanced is None:
        Ab, _, _, BKb = _stability.balanced_agent(port.A, port.B_w, port.C_z)
    else:
        Ab, BKb = balanced
    for k, z in enumerate(lam):
        sys = mode_system(port, delta * z)
        p = np.asarray(sys.poles(), dtype=complex)
        absc[k] = np.abs(p).max() if discrete else p.real.max()
        # the verdict from the mode in the agent's balanced realization (the
        # one admissible_coupling decides in; python-control's poles of the
        # user's realization may be less accurate than their margins there)
        Mr, Mp = _mode_matrices(Ab, BKb, delta, lam[k:k + 1], pair[k:k + 1])
        M = (Mp if pair[k] else Mr)[0]
        state[k] = _stability.stability_state(M, tol, discrete=discrete, fixed=fixed)
        poles[k] = p
    return state, absc, poles


def _batched_verdict(A, BK, delta, lam, pair, tol, discrete, fixed=None, with_poles=True):
    """Per-mode verdicts from one batched eigenvalue call on the stacked
    mode matrices (:func:`gcons_control._stability.stability_states`); the
    poles of the given realization too when ``with_poles``."""
    Mr, Mp = _mode_matrices(A, BK, delta, lam, pair)
    state = np.zeros(lam.size, dtype=int)
    absc = np.zeros(lam.size)
    poles = [None] * lam.size
    for sel, Ms in ((~pair, Mr), (pair, Mp)):
        idx = np.flatnonzero(sel)
        if idx.size:
            state[idx], absc[idx] = _stability.stability_states(Ms, tol, discrete=discrete,
                                                                fixed=fixed)
            if with_poles:
                for k, p in zip(idx, np.linalg.eigvals(Ms)):
                    poles[k] = p.astype(complex)
    return state, absc, poles
