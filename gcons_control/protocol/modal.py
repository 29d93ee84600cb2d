r"""Mode-by-mode stability of the closed loop (4) and the error system (9).

``I (x) A - delta M (x) BK`` is Hurwitz iff ``A - delta lambda BK`` is
Hurwitz for every ``lambda`` in ``sigma(M)`` (the Kronecker argument of the
proof of Theorem 1): ``M = L-hat`` decides group consensus, ``M = L_G`` the
motion on the group consensus manifold, the nonzero ``sigma(L)`` the pattern
of Theorem 3.  Each mode gets a three-valued verdict (stable, unstable or
undecided in double precision); zero eigenvalues are known by their number
(Lemma 1).  In discrete time (``dt``) read Schur and the unit circle.  The
sparse route never forms L-hat densely (``docs/architecture.md``,
*Algorithms*).

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs", eqs. (4), (9), (17), (18), (23); Theorems 1 and 3.
"""

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import control

from .._progress import honours_progress
from .. import _grouping, _routes, _stability, _tolerances
from .._validation import (check_choice, check_delta, check_network, check_progress,
                           check_tol, is_discrete, warn_if_stable)
from .._results import Result, fmt_complex as _fmt_complex, readonly
from ..exceptions import ConvergenceError
from ..graph import topology
from .agent import agent_arguments, mode_system
from ..graph.spectral import eigenvalues, zero_eigenvalue_count
from ._spectra import fold_conjugates, matrix_size, triangular_eigenvectors

__all__ = ["modal_stability", "ModalStability"]

_MODES = ("reduced", "quotient", "laplacian")

#: Up to this many modes the poles come from python-control (one `control.StateSpace`
#: per mode), above it from one batched eigendecomposition (the same verdicts).
POLES_MODES = 32

#: Modes kept by the sparse route (the rightmost, discrete: largest, poles) and
#: ARPACK's count per run for ``modes="quotient"`` above the dense size.
ARPACK_K = 6


@dataclass(frozen=True, eq=False, repr=False)
class ModalStability(Result):
    """Stability of ``A - delta lambda BK`` for every mode ``lambda``.

    Attributes
    ----------
    modes : str
        ``"reduced"`` (sigma(L-hat)), ``"quotient"`` (nonzero sigma(L_G)) or
        ``"laplacian"`` (nonzero sigma(L)).
    delta : float
        Coupling strength.
    eigenvalues : ndarray of complex
        One entry per mode (a conjugate pair once, by its member with
        ``Im > 0``), sorted by real, then imaginary part.
    conjugate_pair : ndarray of bool
        True where the entry stands for a pair (its real ``2n x 2n`` mode).
    poles : tuple of ndarray
        Poles of each mode.
    abscissas : ndarray of float
        ``max Re`` of each mode's poles (discrete: spectral radius).
    hurwitz : ndarray of bool
        Each mode certified Hurwitz (discrete: Schur): every eigenvalue inside
        the boundary by more than its own error margin.
    is_stable : bool
        Every (computed) mode Hurwitz; True when there are none.
    uncertain : ndarray of bool
        Modes that double precision cannot decide (counted as not Hurwitz).
    abscissa : float
        Largest abscissa (discrete: radius); ``-inf`` (0) without modes.
    n_zero : int
        Number of zero eigenvalues (Lemma 1): left out for ``"quotient"`` and
        ``"laplacian"``, kept (mode ``A``) for ``"reduced"``.
    tol : float
        Stability margin used.
    method : str
        ``"dense"`` or ``"sparse"``.
    complete : bool
        Every eigenvalue used; False on the sparse route (the deciding modes).
    dt : 0, True or float
        Time domain (python-control's meaning).
    port : AgentPort
        The agent and its port.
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
        r"""The mode of ``lam`` as a `control.StateSpace`.

        The port loop closed by the gain ``delta * lam``: state matrix ``A -
        delta lam B_w C_z`` (for a complex ``lam`` the real realization of the
        pair).

        Parameters
        ----------
        lam : complex
            Any number.

        Returns
        -------
        control.StateSpace
            Inputs added at the port inputs, outputs the port outputs.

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
        """`control.damp` of every mode.

        Returns
        -------
        list of (wn, zeta, poles)
            One triple per entry of ``eigenvalues``.
        """
        return [control.damp(self.mode(lam), doprint=False) for lam in self.eigenvalues]

    _repr_fields = ("modes", "delta", "is_stable", "abscissa")

    @property
    def discrete(self):
        """True for discrete-time agents (``dt`` a period or True)."""
        return is_discrete(self.dt)

    def plot(self, ax=None, **kwargs):
        """Draw the poles of every mode (:func:`gcons_control.plotting.plot_modal_poles`)."""
        from ..plotting import plot_modal_poles

        return plot_modal_poles(self, ax=ax, **kwargs)

    @property
    def n_modes(self):
        """Number of modes (conjugate pairs counted once)."""
        return len(self.eigenvalues)

    @property
    def critical_eigenvalue(self):
        """Eigenvalue of the mode with the largest abscissa (None without modes)."""
        if self.n_modes == 0:
            return None
        return complex(self.eigenvalues[int(np.argmax(self.abscissas))])

    @property
    def unstable_eigenvalues(self):
        """Eigenvalues of the modes that are not Hurwitz."""
        return self.eigenvalues[~self.hurwitz]

    def all_poles(self):
        """Every mode's poles, concatenated (the Kronecker system's when ``complete``)."""
        return np.concatenate(self.poles) if self.poles else np.zeros(0, dtype=complex)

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
        lines = [head, f"{'lambda':>24} {'pair':>5} {what:>12} {rule:>8}"]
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


# -- the eigenvalues of the modes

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
    """``(eigenvalues, complete)`` of L-hat, L_G or L: dense, or the partial
    nonzero spectrum of L_G by :func:`_quotient_arpack`."""
    size = matrix_size(net, which)
    if _routes.dense_route(method, size, dense_limit=dense_limit) == "dense":
        return eigenvalues(net, which, nonzero=nonzero, dense_limit=dense_limit), True
    return _quotient_arpack(net), False


def _source_shift(net, c):
    """``c E``: Brauer's deflation moving the zero eigenvalue of each source
    component of the quotient to ``c``, every other eigenvalue unchanged."""
    q = topology.quotient_condensation(net)
    rows = np.flatnonzero(q.is_source[q.labels])
    first = np.full(q.n_components, -1, dtype=np.intp)
    first[q.labels[rows[::-1]]] = rows[::-1]
    N = net.n_clusters
    return sp.csr_array((np.full(rows.size, float(c)), (rows, first[q.labels[rows]])),
                        shape=(N, N))


def _quotient_arpack(net):
    """Nonzero eigenvalues of L_G (partial): ARPACK 'SR' on ``L_G + c E``
    (:func:`_source_shift`, ``c = 2 ||L_G||_1``) and 'LM' on L_G, values
    within ``ARPACK_RTOL ||L_G||_1`` merged."""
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


# -- the sparse route: rightmost (or largest) eigenvalues of the mode operator

#: Convergence tolerance of the Krylov-Schur iteration (Ritz residuals
#: relative to a bound of ``||L-hat||``); every returned pair is then
#: checked against ``_tolerances.ARPACK_RTOL`` times that bound.
OPERATOR_ARPACK_TOL = 1e-11


def _reduced_matrix(net):
    """L-hat for repeated products (sparse, or the sparse-plus-rank-N operator
    when the fill-in is large) and a bound of ``||L-hat||_2``."""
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
    """``max Re`` (discrete ``max |.|``) of the poles of ``A - delta theta BK`` per ``theta``, and the poles."""
    theta = np.asarray(theta, dtype=complex)
    ev = np.linalg.eigvals(A[None] - (delta * theta)[:, None, None] * BK[None])
    return (np.abs(ev) if discrete else ev.real).max(axis=1), ev


def _triangular_eigenvectors(S, idx):
    """Unit eigenvectors of the upper triangular ``S`` for the diagonal entries
    ``idx`` (a divisor below ``eps max|S|`` replaced by it: a repeated entry
    gets the nearest nonsingular shifted block)."""
    tiny = np.finfo(float).eps * max(np.abs(S).max(initial=0.0), np.finfo(float).tiny)
    X = triangular_eigenvectors(np.asarray(S, dtype=complex), tiny)[:, np.asarray(idx, dtype=np.intp)]
    return X / np.linalg.norm(X, axis=0)


def _cluster_means(S, kk, Q, beta, res_tol, theta):
    """The first ``kk`` Ritz values of ``S``, each replaced by the mean of its
    cluster of numerically equal Ritz values with residual ``<= res_tol``."""
    p = S.shape[0]
    X = _triangular_eigenvectors(S, np.arange(p))
    res = np.abs(beta * (Q[p - 1:p, :p] @ X)[0]) if beta else np.zeros(p)
    ok = np.flatnonzero(res <= res_tol)
    ok = np.union1d(ok, np.arange(kk))
    diag = np.diag(S)[ok]
    w, cond = _grouping.eigenvalue_condition(S[np.ix_(ok, ok)])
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


def operator_modes(A, BK, net, delta, *, discrete, progress=True, v0=None):
    r"""Rightmost (discrete: largest) eigenvalues of the error system's operator
    ``I (x) A - delta L-hat (x) BK``, L-hat applied sparse.

    A Krylov-Schur iteration on L-hat whose restarts keep the ``ARPACK_K``
    Ritz values with the rightmost (largest) poles, started in the range of
    L-hat (so no zero eigenvalue appears), each kept pair checked by its
    residual against ``ARPACK_RTOL ||L-hat||``.  Returns ``(lambdas, mus,
    lam_accuracy, vector)``: the eigenvalues of L-hat of the kept modes, their
    critical poles, the accuracy and the critical Ritz vector.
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
    # a defective eigenvalue of L-hat appears as a tight cluster of Ritz
    # values, each only ~eps^(1/k) accurate; their mean is accurate
    theta = _cluster_means(S[:p_eff, :p_eff], kk, Q, H[p_eff, p_eff - 1] if p_eff == p
                           else 0.0, _tolerances.ARPACK_RTOL * normL, theta)
    score, ev = _mode_score(A, BK, delta, theta, discrete)
    key = np.abs(ev) if discrete else ev.real
    mus = ev[np.arange(theta.size), key.argmax(axis=1)]
    start = Y[:, int(np.argmax(score))]
    return theta, mus, _tolerances.ARPACK_RTOL * normL, start


def fold_recovered(lams, acc):
    """Distinct recovered eigenvalues of L-hat (real when ``|Im| <= acc``), each
    pair with its conjugate restored for :func:`fold_conjugates`."""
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
    """``(eigenvalues, n_zero, route, complete)`` of the chosen spectrum: dense,
    or on the sparse route the operator's deciding modes (:func:`operator_modes`)
    and, for ``"laplacian"``, the nonzero sigma(L_G)."""
    n_zero = zero_eigenvalue_count(net, which=modes, method="combinatorial")
    route = _routes.dense_route(method, matrix_size(net, modes), dense_limit=dense_limit)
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
    """Real mode matrices ``A - delta lam BK`` of the real ``lam`` and the
    ``2n x 2n`` realizations ``[[Ar, Ai], [-Ai, Ar]]`` of the pairs."""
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

    A conjugate pair is one mode (its real ``2n x 2n`` realization); the union
    of the modes' poles is the spectrum of the Kronecker system.  Each
    eigenvalue of a mode must be inside the boundary by more than its own error
    bound in the balanced mode matrix, so the verdict depends neither on the
    state units nor on the scaling ``(c W, delta / c)`` (Theorem 1, eq. (9)).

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
        ``"reduced"`` (default): sigma(L-hat), the error dynamics (9) (its
        zero eigenvalues kept, mode ``A``); ``"quotient"``: nonzero sigma(L_G)
        (eq. (7)); ``"laplacian"``: nonzero sigma(L) (Theorem 3's pattern).
        Zero eigenvalues are left out by their number (``n_zero``).
    method : {"auto", "dense", "sparse"}, optional
        ``"dense"``: every eigenvalue (LAPACK); ``"sparse"``: only the
        ``ARPACK_K`` intra-cluster modes with the rightmost (discrete:
        largest) poles, by a Krylov method on L-hat (``complete=False``);
        ``"auto"``: dense up to ``AUTO_DENSE_SIZE`` eigenvalues.
    tol : float, optional
        Stability margin, a multiple of each eigenvalue's first-order error
        bound (default ``HURWITZ_RTOL = 100 eps``).
    dense_limit : int, optional
        The dense-size guard (default ``DENSE_LIMIT``).
    dt : None, 0, True or float, optional
        Time domain (python-control's meaning; discrete: Schur, radii).
        Default: the agent's ``dt`` for a `control.StateSpace`, else 0.
    progress : bool, optional
        Progress bar on the sparse route; False for none.

    Returns
    -------
    ModalStability
        Per-mode eigenvalues, poles, abscissas and verdicts; ``.is_stable``
        and ``.abscissa`` (worst mode); ``.uncertain`` marks the modes double
        precision cannot decide.

    Raises
    ------
    DimensionError, ParameterError, NotEquitableError
        As :func:`gcons_control.protocol.closedloop.closed_loop`;
        ParameterError also for an unknown ``modes`` or ``method``.
    ConvergenceError
        The sparse route did not converge or failed its residual check.

    Warns
    -----
    HurwitzWarning
        If ``A`` is Hurwitz (discrete: Schur).
    PrecisionWarning
        If some mode is undecided and none is certainly unstable.

    See Also
    --------
    gcons_control.protocol.closedloop.error_system,
    gcons_control.protocol.design.coupling_bounds,
    gcons_control.protocol.admissible.admissible_coupling

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control.graph.network import ClusteredNetwork
    >>> W = np.zeros((4, 4))
    >>> W[1, 0] = W[3, 2] = 1.0; W[2, 0] = W[3, 0] = 0.5
    >>> net = ClusteredNetwork(W, [(0, 1), (2, 3)])
    >>> A, B, K = [[1.0]], [[1.0]], [[2.0]]   # unstable scalar agent
    >>> ms = modal_stability(A, B, K, net, 0.4)
    >>> ms.is_stable, ms.eigenvalues.real.round(3)
    (False, array([1. , 1.5]))
    >>> modal_stability(A, B, K, net, 0.6).is_stable
    True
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
        _stability.warn_undecided(
            f"modal_stability at delta = {delta:.6g}", f"{int(uncertain.sum())} mode(s) "
            f"(e.g. lambda = {_fmt_complex(lam[uncertain][0])})",
            "is_stable is False, uncertain marks them (a delta further from the boundary "
            "may decide them)", discrete=discrete)
    worst = float(np.max(absc)) if absc.size else (0.0 if discrete else -math.inf)
    return ModalStability(
        modes=modes, delta=delta, eigenvalues=lam, conjugate_pair=pair,
        poles=tuple(poles), abscissas=absc, hurwitz=hur,
        is_stable=bool(np.all(hur)), abscissa=worst,
        n_zero=int(n_zero), tol=tol, method=route, complete=bool(complete), dt=dt,
        port=port, uncertain=uncertain)


def _modes_and_agent(net, modes, method, dense_limit, A, B, K, delta, discrete, tol,
                     progress):
    """``((lam, pair, n_zero, route, complete), (Ab, BKb, fixed))``: the sorted
    modes and the agent's balanced realization (:func:`balanced_modes`)."""
    eigs, n_zero, route, complete = _mode_eigenvalues(
        net, modes, method, dense_limit, A, B @ K, delta, discrete, progress)
    _, lam, pair = fold_conjugates(eigs)
    order = np.lexsort((lam.imag, lam.real))
    return (lam[order], pair[order], n_zero, route, complete), balanced_modes(A, B, K, tol,
                                                                          discrete)


def balanced_modes(A, B, K, tol, discrete):
    """``(Ab, BKb, fixed)``: the agent's balanced realization and its fixed
    boundary eigenvalues, where every verdict on a mode is taken."""
    Ab, _, _, BKb = _stability.balanced_agent(A, B, K)
    return Ab, BKb, _stability.boundary_eigenvalues(Ab, tol, discrete=discrete, G=BKb)


def mode_states(balanced, delta, lams, tol, discrete):
    """Three-valued verdicts and abscissas of ``A - delta lam BK`` for each of
    ``lams`` (complex: its pair), the rule of :func:`modal_stability`."""
    Ab, BKb, fixed = balanced
    lam = np.asarray(lams, dtype=complex).ravel()
    state, absc, _ = _batched_verdict(Ab, BKb, delta, lam, lam.imag != 0, tol, discrete,
                                      fixed, with_poles=False)
    return _zero_modes(state, lam, Ab, tol, discrete), absc


def _zero_modes(state, lam, Ab, tol, discrete):
    """The mode of ``lambda = 0`` is ``A``: its boundary eigenvalues are fixed."""
    z = (lam == 0) & (state == _stability.UNCERTAIN)
    if z.any():
        state[z] = _stability.stability_state(
            Ab, tol, discrete=discrete,
            fixed=_stability.boundary_eigenvalues(Ab, tol, discrete=discrete))
    return state


def unstable_error_modes(A, B, K, net, delta, discrete):
    """``(unstable, abscissa)`` of the error modes (eq. (12)) by the batched
    verdict; ``unstable`` counts only certified-unstable modes."""
    tol = _tolerances.HURWITZ_RTOL
    (lam, pair, *_), (Ab, BKb, fixed) = _modes_and_agent(
        net, "reduced", "auto", None, A, B, K, delta, discrete, tol, False)
    state, absc, _ = _batched_verdict(Ab, BKb, delta, lam, pair, tol, discrete, fixed)
    return bool(np.any(state == _stability.UNSTABLE)), float(np.max(absc, initial=-np.inf))


def _poles_verdict(port, delta, lam, pair, tol, discrete, fixed=None, balanced=None):
    """Per-mode poles from python-control's `control.StateSpace` of each mode;
    the verdicts in the agent's balanced realization."""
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
        # the verdict in the balanced realization, where every decision is taken
        Mr, Mp = _mode_matrices(Ab, BKb, delta, lam[k:k + 1], pair[k:k + 1])
        M = (Mp if pair[k] else Mr)[0]
        state[k] = _stability.stability_state(M, tol, discrete=discrete, fixed=fixed)
        poles[k] = p
    return state, absc, poles


def _batched_verdict(A, BK, delta, lam, pair, tol, discrete, fixed=None, with_poles=True):
    """Per-mode verdicts from one batched call on the stacked mode matrices
    (and their poles when ``with_poles``)."""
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
