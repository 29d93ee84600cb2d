"""Spectra of L-hat, L_G and L for the protocol layer (private): conjugate
pairs folded exactly, zero eigenvalues by count (Lemma 1), distinct modes,
and the paper's bounds (17) and (23)."""

import numpy as np
import scipy.sparse as sp

from .. import _grouping, _riccati, _routes
from ..graph.spectral import lambda_underline, min_re_reduced_eigenvalue, zero_eigenvalue_count

__all__ = []


def dense(M):
    """Dense ndarray of a dense or scipy.sparse matrix."""
    return M.toarray() if sp.issparse(M) else np.asarray(M)


def fold_conjugates(eigs):
    """``(index, values, pair)``: one entry per mode of a real matrix's
    spectrum, each exact conjugate pair by its member with ``Im > 0`` (no
    tolerance: LAPACK returns them exactly); a lower member without its
    conjugate stands for its own pair, conjugated."""
    ev = np.asarray(eigs, dtype=complex).ravel()
    real = ev.imag == 0
    upper = np.flatnonzero(ev.imag > 0)
    avail = {}
    for i in upper:
        avail[ev[i]] = avail.get(ev[i], 0) + 1
    unmatched = []
    for i in np.flatnonzero(ev.imag < 0):
        z = np.conj(ev[i])
        if avail.get(z, 0):
            avail[z] -= 1
        else:
            unmatched.append(i)
    index = np.sort(np.r_[np.flatnonzero(real), upper,
                          np.asarray(unmatched, dtype=np.intp)]).astype(np.intp)
    values = ev[index]
    values = np.where(values.imag < 0, np.conj(values), values)
    return index, values, ~real[index]


def matrix_size(net, which):
    """Side of L-hat, L_G or L."""
    return {"reduced": net.nonrepresentatives.size, "quotient": net.n_clusters,
            "laplacian": net.n_agents}[which]


def dense_matrix(net, which, *, dense_limit=None):
    """Dense L-hat, L_G or L of ``net`` (after the dense-size guard)."""
    size = matrix_size(net, which)
    _routes.check_dense_size(size, what=f"the dense {which} Laplacian",
                             alternative="method='sparse'", dense_limit=dense_limit)
    if size == 0:
        return np.zeros((0, 0))
    M = {"reduced": net.reduced_laplacian_sparse, "quotient": lambda: net.quotient_laplacian,
         "laplacian": lambda: net.laplacian}[which]()
    return np.asarray(dense(M), dtype=float)


def spectrum_with_condition(net, which, *, dense_limit=None):
    """``(eigenvalues, condition, zero, norm)`` of L-hat, L_G or L: the
    Lemma-1 count of zeros set to exactly 0, reciprocal condition numbers
    and the Frobenius norm."""
    M = dense_matrix(net, which, dense_limit=dense_limit)
    w, s = _grouping.eigenvalue_condition(M)
    zero = np.zeros(w.size, dtype=bool)
    if w.size:
        zero[_grouping.deflate_zeros(w, zero_eigenvalue_count(net, which=which))[0]] = True
        w = np.where(zero, 0.0, w)
    return w, s, zero, float(np.linalg.norm(M)) if M.size else 0.0


def distinct_modes(parts, *, eig_tol=None, keep_zero=True):
    """``(modes, multiplicities)`` of :func:`spectrum_with_condition`
    results: one mode per group of numerically equal eigenvalues
    (:func:`gcons_control._grouping.eigenvalue_groups`), pairs once, real
    when the group has a real member, sorted; the zeros as one mode ``0``
    first when ``keep_zero``."""
    vals, conds, weights, n_zero = [], [], [], 0
    norms = [p[3] for p in parts]
    big = max(norms, default=0.0)
    for (w, s, zero, norm) in parts:
        n_zero += int(zero.sum())
        idx, v, pair = fold_conjugates(w[~zero])
        vals.append(v)
        # per-matrix error bounds eps ||M_k|| / s_i under one norm: rescale s
        conds.append(s[~zero][idx] * (big / norm if norm > 0 else 1.0))
        weights.append(np.where(pair, 2, 1))
    v = np.concatenate(vals) if vals else np.zeros(0, complex)
    s = np.concatenate(conds) if conds else np.zeros(0)
    wt = np.concatenate(weights) if weights else np.zeros(0, int)
    modes, mult = [], []
    for g in _grouping.eigenvalue_groups(v, s, big, eig_tol=eig_tol):
        g = list(g)
        z = v[g]
        real = z.imag == 0
        # a group with a real member is real (its weighted mean real part:
        # the trace of the cluster); else the mean of its upper members
        rep = (complex(np.average(z.real, weights=wt[g]), 0.0) if real.any()
               else complex(z.mean()))
        modes.append(rep)
        mult.append(int(wt[g].sum()))
    order = sorted(range(len(modes)), key=lambda k: (modes[k].real, modes[k].imag))
    modes = [modes[k] for k in order]
    mult = [mult[k] for k in order]
    if keep_zero and n_zero:
        modes.insert(0, 0j)
        mult.insert(0, n_zero)
    return modes, mult


def paper_bounds(net, *, method="auto", dense_limit=None, progress=True):
    """``(group, pattern, min_re_reduced, lambda_underline)``: the bounds
    (17) and (23) by :func:`gcons_control._riccati.coupling_bound` and the
    graph layer's ``SpectralValue`` objects they come from."""
    red = min_re_reduced_eigenvalue(net, method=method, dense_limit=dense_limit,
                                    progress=progress)
    low = lambda_underline(net, method=method, dense_limit=dense_limit, progress=progress)
    return _riccati.coupling_bound(red), _riccati.coupling_bound(low), red, low


def not_consensusable_message(net):
    """Why no coupling strength gives group consensus (Theorems 1 and 2)."""
    f_g = net.spanning_forest_size()
    f_q = net.quotient_spanning_forest_size()
    parts = [f"the spanning forest of G needs {f_g} directed trees but that of the "
             f"quotient graph only {f_q} (Theorem 1)"]
    unspanned = tuple(net.unspanned_clusters())
    if unspanned:
        parts.append(f"cluster(s) {list(unspanned)} are not spanned by a directed tree "
                     "of G (Theorem 2)")
    return ("the network is not group consensusable: " + "; ".join(parts)
            + ". L-hat then has a zero eigenvalue, A - delta*0*BK = A is not Hurwitz "
            "for any delta, so no coupling bound exists")


def triangular_eigenvectors(T, floor=0.0, left=False):
    """``Y`` unit upper triangular with ``T Y = Y diag(T)``, a divisor below
    ``floor`` replaced by ``floor`` (as LAPACK ``ztrevc``); with ``left`` also
    the left eigenvectors ``Yl`` (unit lower triangular)."""
    Y = _upper_eigenvectors(T, floor)
    if not left:
        return Y
    # left eigenvectors of T: right ones of T^H, upper triangular once reversed
    Yr = _upper_eigenvectors(T.conj().T[::-1, ::-1], floor)
    return Y, Yr[::-1, ::-1]


#: Rows of T per block of the blocked back substitution (one matrix
#: product with the rows below a block, then the block row by row).
_EIG_BLOCK = 64


def _upper_eigenvectors(T, floor):
    N = T.shape[0]
    t = np.diag(T)
    Y = np.eye(N, dtype=complex)
    with np.errstate(all="ignore"):
        for hi in range(N, 0, -_EIG_BLOCK):
            lo = max(0, hi - _EIG_BLOCK)
            # the rows below the block, for the columns right of its first row
            G = T[lo:hi, hi:] @ Y[hi:, lo + 1:]
            for i in range(hi - 1, lo - 1, -1):
                if i == N - 1:
                    continue
                acc = G[i - lo, i - lo:] + T[i, i + 1:hi] @ Y[i + 1:hi, i + 1:]
                den = t[i] - t[i + 1:]
                if floor > 0:
                    den = np.where(np.abs(den) < floor, floor, den)
                Y[i, i + 1:] = -acc / den
    return Y
