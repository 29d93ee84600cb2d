"""Solves with nonsingular M-matrices through their block-triangular form (private).

Theorem 3's final states solve ``L_G,F U_F = -L_G,FR U_R`` (eq. (24b)) and the
left null vectors of source blocks.  :func:`msolve` orders the strong
components topologically and solves block row by block row: runs of small
blocks directly, a large block by Jacobi-BiCGSTAB, then ILU-GMRES; every
block's normwise backward error must meet ``SOLVE_RTOL`` (relative: scaling
``M`` and ``b`` changes no decision), else ConvergenceError.
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._components import (ranges, stable_order, strong_components, topological_components,
                           unique_ints)
from .._tolerances import SOLVE_RTOL
from .._progress import progress_bar
from ..exceptions import ConvergenceError

__all__ = []

#: Strong-component blocks up to this many rows are solved directly.
DIRECT_BLOCK = 256

#: A run of direct blocks up to this many rows is solved by dense LAPACK.
_DENSE_ROWS = 64

#: BiCGSTAB iterations per sweep (three sweeps, then ILU-GMRES); a column stops
#: at ``_AIM * rtol`` or after ``_STAGNATION`` iterations without halving.
_BICGSTAB_ITER = 400
_AIM = 0.01
_STAGNATION = 25
_CHECK_EVERY = 4

#: ILU-GMRES restart length and largest number of restart cycles.
_RESTART = 40
_MAX_CYCLES = 60


def topological_order(M, components=None):
    """``(n_blocks, labels)`` of ``M``'s strong components (edge k -> l for
    ``M[l, k] != 0``), every edge between blocks from a smaller to a larger label."""
    # scipy's labels usually come in such an order: checked in one O(E) pass
    M = sp.csr_array(M)
    nb, lab = strong_components(M) if components is None else components
    if nb <= 1:
        return nb, lab
    rows = np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
    a, b = lab[M.indices], lab[rows]
    if np.all(a <= b):
        return nb, lab
    if np.all(a >= b):
        return nb, (nb - 1) - lab
    return topological_components(M)


def _ratio(num, den):
    return 0.0 if num == 0.0 else (num / den if den > 0 else np.inf)


def _backward_error(M, x, b, norm_M):
    """``||b - M x||_inf / (||M||_inf ||x||_inf + ||b||_inf)``."""
    return _ratio(np.abs(b - M @ x).max(initial=0.0),
                  norm_M * np.abs(x).max(initial=0.0) + np.abs(b).max(initial=0.0))


def _inf_norm(M):
    # (the row sums of |M| in M's order of entries, as scipy's
    # ``abs(M).sum(axis=1)`` adds them for a canonical M)
    has = np.flatnonzero(np.diff(M.indptr))
    if not has.size:
        return 0.0
    return float(np.add.reduceat(np.abs(M.data), M.indptr[has]).max(initial=0.0))


def _direct(A, B):
    """Solve a run of small blocks (block lower triangular as given)."""
    n = A.shape[0]
    if n <= _DENSE_ROWS:
        return np.linalg.solve(A.toarray(), B)
    lu = spla.splu(sp.csc_array(A), permc_spec="NATURAL", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True})
    return lu.solve(B)


def _safe_div(a, b):
    out = np.zeros_like(a)
    np.divide(a, b, out=out, where=b != 0)
    return out


def _bicgstab(As, b, x, d, norm_A, rtol, maxiter):
    """BiCGSTAB on ``As = D^-1 A`` for the rows of ``b``, ``x`` (k, n) at once
    (``d`` the diagonal of A); the caller checks ``rtol``."""
    k = b.shape[0]

    def apply(V, out):
        for j in range(k):
            out[j] = As @ V[j]
        return out

    def dots(a, c):
        return np.einsum("ij,ij->i", a, c)[:, None]

    x = x.copy()
    r = b - apply(x, np.empty_like(b))
    rhat = r.copy()
    rho, alpha, omega = np.ones((k, 1)), np.ones((k, 1)), np.ones((k, 1))
    v, p = np.zeros_like(b), np.zeros_like(b)
    s, t, tmp = np.empty_like(b), np.empty_like(b), np.empty_like(b)
    db = np.abs(d * b).max(axis=1)

    def size():
        # ||D r||_inf / (||A||_inf ||x||_inf + ||b||_inf), per right-hand side
        num = np.abs(d * r).max(axis=1)
        out = np.where(num > 0, np.inf, 0.0)
        return np.divide(num, norm_A * np.abs(x).max(axis=1) + db, out=out,
                         where=num > 0)

    eta = size()
    best, since = eta.copy(), np.zeros(k, dtype=np.intp)
    active = ~(eta <= _AIM * rtol)
    for it in range(1, maxiter + 1):
        if not active.any():
            break
        on = active[:, None]
        rho_new = dots(rhat, r)
        beta = _safe_div(rho_new, rho) * _safe_div(alpha, omega) * on
        np.multiply(v, omega, out=tmp)
        p -= tmp
        p *= beta
        p += r
        apply(p, v)
        alpha = _safe_div(rho_new, dots(rhat, v)) * on
        np.multiply(v, alpha, out=tmp)
        np.subtract(r, tmp, out=s)
        apply(s, t)
        omega = _safe_div(dots(t, s), dots(t, t)) * on
        np.multiply(p, alpha, out=tmp)
        x += tmp
        np.multiply(s, omega, out=tmp)
        x += tmp
        np.multiply(t, omega, out=tmp)
        np.subtract(s, tmp, out=r)
        rho = np.where(on, rho_new, rho)
        # a breakdown (rho or omega at 0) freezes a column: the check decides
        active &= (rho_new[:, 0] != 0) & (omega[:, 0] != 0)
        if it % _CHECK_EVERY == 0 or not active.any():
            if not np.all(np.isfinite(x)):
                break
            eta = size()
            better = eta < 0.5 * best
            best = np.where(better, eta, best)
            since = np.where(better, 0, since + _CHECK_EVERY)
            active &= ~(eta <= _AIM * rtol) & (since < _STAGNATION)
    return x


def _ilu_gmres(A, b, x, norm_A, rtol):
    """Fallback: restarted GMRES with an incomplete-LU preconditioner."""
    n = A.shape[0]
    try:
        ilu = spla.spilu(sp.csc_array(A), drop_tol=1e-6, fill_factor=20,
                         permc_spec="COLAMD", diag_pivot_thresh=0.0,
                         options={"SymmetricMode": True})
    except RuntimeError:            # singular incomplete factor
        return x
    P = spla.LinearOperator((n, n), matvec=ilu.solve, dtype=np.float64)
    out = x.copy()
    for j in range(b.shape[1]):
        bj, xj = b[:, j], out[:, j]
        for _ in range(3):
            atol = rtol * (norm_A * float(np.abs(xj).max(initial=0.0))
                           + float(np.abs(bj).max(initial=0.0)))
            xj, _info = spla.gmres(A, bj, x0=xj, rtol=0.0, atol=atol,
                                   restart=min(n, _RESTART), maxiter=_MAX_CYCLES, M=P)
            if _backward_error(A, xj, bj, norm_A) <= rtol:
                break
        out[:, j] = xj
    return out


def _canonical(A):
    """``A`` with sorted rows and no repeated column (a summed copy if need be)."""
    if A.has_canonical_format:
        return A
    A = sp.csr_array(A, copy=True)
    A.sum_duplicates()
    return A


def _row_scaled(A, s):
    """``diag(s) @ A`` for a canonical ``A``, as scipy's sparse product gives
    it (each row's entries in reverse order, zero products dropped): by one
    gather (by that product if a product vanishes)."""
    ptr = A.indptr
    cnt = np.diff(ptr)
    rev = np.repeat(ptr[:-1] + ptr[1:] - 1, cnt)     # entry k -> its row's mirror
    rev -= np.arange(rev.size, dtype=rev.dtype)
    data = A.data[rev]
    data *= np.repeat(s, cnt)
    if data.all():
        return sp.csr_array((data, A.indices[rev], ptr.copy()), shape=A.shape)
    return sp.csr_array(sp.diags_array(s) @ A)


def _krylov(A, B, rtol, what):
    """A strongly connected block, every column of ``B`` at once, checked
    (on ``A`` in canonical form)."""
    A = _canonical(A)
    n = A.shape[0]
    norm_A = _inf_norm(A)
    d = A.diagonal()
    As = _row_scaled(A, 1.0 / d)
    bs = np.ascontiguousarray((B / d[:, None]).T)        # (k, n): one row per rhs
    x = bs.copy()
    for _ in range(3):
        x = _bicgstab(As, bs, x, d, norm_A, rtol, _BICGSTAB_ITER)
        eta = _backward_error(A, x.T, B, norm_A)
        if eta <= rtol:
            return x.T
        if not np.all(np.isfinite(x)):
            x = bs.copy()
            break
    x = _ilu_gmres(A, B, x.T, norm_A, rtol)
    eta = _backward_error(A, x, B, norm_A)
    if eta <= rtol:
        return x
    _fail(f"{what}: the iterative solve (Jacobi-BiCGSTAB, then ILU-GMRES) did not reach "
          f"the backward error SOLVE_RTOL = {rtol:g} on a strongly connected block of "
          f"{n} rows: ||b - M x||_inf / (||M||_inf ||x||_inf + ||b||_inf) = {eta:.3g} "
          "after ILU-GMRES", n, eta)


def _fail(message, rows, eta):
    err = ConvergenceError(message)
    err.block_size, err.residual = rows, float(eta)
    raise err


def _check_direct(eta, rtol, what, rows):
    """ConvergenceError unless a direct run's backward error ``eta`` meets ``rtol``."""
    if not eta <= rtol:
        _fail(f"{what}: the direct solve of a block-triangular run of {rows} rows has "
              f"backward error {eta:.3g} > SOLVE_RTOL = {rtol:g} (is the matrix a "
              "nonsingular M-matrix?)", rows, eta)


def _segments(M, direct_block, components=None):
    """``(order, Mp, segments)``: ``M`` permuted to topological block order and its
    segments ``(lo, hi, big)``, a block above ``direct_block`` alone, small runs
    together; ``order`` None and ``Mp`` ``M`` itself if it is in that order already
    (sorted indices: the permuted copy would be the same arrays)."""
    nb, lab = topological_order(M, components)
    in_order = M.has_sorted_indices and bool(np.all(lab[1:] >= lab[:-1]))
    order = None if in_order else stable_order(lab)
    sizes = np.bincount(lab, minlength=nb)
    bounds = np.r_[0, np.cumsum(sizes)]
    big = sizes > direct_block
    cut = np.flatnonzero(big | np.r_[True, big[:-1]])
    lo = bounds[cut]
    hi = np.r_[lo[1:], M.shape[0]]
    Mp = M if in_order else _permuted(M, order)
    return order, Mp, list(zip(lo.tolist(), hi.tolist(), big[cut].tolist()))


def _permuted(M, order):
    """``M[order][:, order]`` (CSR): the rows gathered, their columns renumbered
    in place (each row's entries in ``M``'s order, as the fancy index keeps them)."""
    inv = np.empty(M.shape[0], dtype=M.indices.dtype)
    inv[order] = np.arange(M.shape[0], dtype=M.indices.dtype)
    R = sp.csr_array(M[order])
    return sp.csr_array((R.data, inv[R.indices], R.indptr), shape=M.shape)


def _block_rows(Mp, lo, hi):
    """``(left, A)``: the entries of rows ``lo:hi`` of the block lower
    triangular ``Mp`` left of column ``lo`` (``(hi - lo, lo)``, None if ``lo``
    is 0) and their diagonal block (``Mp`` itself for all of it), each row's
    entries in ``Mp``'s order, as its slices would hold them."""
    if lo == 0 and hi == Mp.shape[0]:
        return None, Mp
    a, b = int(Mp.indptr[lo]), int(Mp.indptr[hi])
    ptr = Mp.indptr[lo:hi + 1] - a
    col, val = Mp.indices[a:b], Mp.data[a:b]
    if lo == 0:
        return None, sp.csr_array((val.copy(), col.copy(), ptr), shape=(hi, hi))
    inside = col >= lo                 # (no column at or past hi: lower triangular)
    n_in = np.r_[0, np.cumsum(inside)]
    ptr_in = n_in[ptr]
    A = sp.csr_array((val[inside], col[inside] - lo, ptr_in), shape=(hi - lo, hi - lo))
    out = ~inside
    left = sp.csr_array((val[out], col[out], ptr - ptr_in), shape=(hi - lo, lo))
    return left, A


def msolve(M, B, *, what="M-matrix solve", rtol=None, direct_block=None, progress=True,
           components=None):
    """Solve ``M X = B`` for a nonsingular M-matrix ``M`` (sparse, square).

    ``B`` is ``(n,)``, ``(n, k)`` or sparse (then ``X`` is CSR, each block solved
    only for the columns that reach it); ``what`` names the solve in errors and
    the progress bar; ``rtol`` is the backward-error target per block (default
    ``SOLVE_RTOL``); blocks above ``direct_block`` rows (default
    :data:`DIRECT_BLOCK`) are solved iteratively; ``components``: the caller's
    ``(n_blocks, labels)`` of ``M``'s strong components.  Raises
    ConvergenceError (attributes ``block_size``, ``residual``) when a block
    misses ``rtol``.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> M = sp.csr_array(np.array([[2., 0, 0], [-1, 3, -1], [0, -1, 3]]))
    >>> msolve(M, sp.csr_array(np.array([[2., 0], [0, 1], [0, 2]])), progress=False).toarray()
    array([[1.   , 0.   ],
           [0.375, 0.625],
           [0.125, 0.875]])
    """
    rtol = SOLVE_RTOL if rtol is None else float(rtol)
    direct_block = DIRECT_BLOCK if direct_block is None else int(direct_block)
    M = sp.csr_array(M, dtype=np.float64)
    if sp.issparse(B):
        return _msolve_sparse(M, B, what, rtol, direct_block, progress, components)
    B = np.asarray(B, dtype=np.float64)
    n = M.shape[0]
    B2 = B.reshape(n, -1)
    X = np.zeros_like(B2)
    if n == 0:
        return X.reshape(B.shape)
    order, Mp, segments = _segments(M, direct_block, components)
    Bp = B2 if order is None else B2[order]
    Xp = np.zeros_like(B2)
    with progress_bar(n, desc=what, unit="rows", enabled=progress) as bar:
        for lo, hi, is_big in segments:
            left, A = _block_rows(Mp, lo, hi)
            rhs = Bp[lo:hi]
            if lo:
                rhs = rhs - left @ Xp[:lo]
            if is_big:
                x = _krylov(A, rhs, rtol, what)
            else:
                x = _direct(A, rhs)
                A = _canonical(A)
                _check_direct(_backward_error(A, x, rhs, _inf_norm(A)), rtol, what, hi - lo)
            Xp[lo:hi] = x
            bar.update(hi - lo)
    if order is None:
        return Xp.reshape(B.shape)
    X[order] = Xp
    return X.reshape(B.shape)


#: Sparse right-hand sides: a run of small blocks is solved at once on its dense
#: active columns when those hold at most ``_DENSE_FILL`` x the nonzeros of the
#: right-hand side or ``_DENSE_ENTRIES`` entries, else level by level.
_DENSE_FILL = 4
_DENSE_ENTRIES = 1 << 16


def _csr_max(X):
    return float(np.abs(X.data).max(initial=0.0)) if X.nnz else 0.0


def _sparse_backward_error(A, X, B, norm_A):
    """:func:`_backward_error` for sparse ``X`` and ``B``."""
    return _ratio(_csr_max(sp.csr_array(B - A @ X)), norm_A * _csr_max(X) + _csr_max(B))


def _dense_on_columns(solve, rhs):
    """``solve`` on the dense nonzero columns of sparse ``rhs``, scattered back as CSR."""
    rhs = sp.csr_array(rhs)
    n, k = rhs.shape
    act = unique_ints(rhs.indices)
    if act.size == 0:
        return sp.csr_array((n, k))
    x = solve(rhs[:, act].toarray())
    nz = x != 0
    # (row by row, columns ascending: the canonical CSR directly)
    ptr = np.r_[0, np.cumsum(np.count_nonzero(nz, axis=1))]
    return sp.csr_array((x[nz], act[np.nonzero(nz)[1]], ptr), shape=(n, k))


def block_levels(A, lab, nb, edges=None):
    """The level of each block in the block DAG of ``A`` (``lab`` topological;
    ``edges``: the caller's ``(a, b)`` inter-block edges, ``a < b``)."""
    if edges is None:
        rows = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr))
        a, b = lab[A.indices], lab[rows]          # edge block a -> block b, a <= b
        keep = a < b
        a, b = a[keep], b[keep]
    else:
        a, b = edges
    level = np.zeros(nb, dtype=np.intp)
    if a.size == 0:
        return level
    indeg = np.bincount(b, minlength=nb)
    if np.all(indeg[a] == 0):
        return (indeg > 0).astype(np.intp)      # every edge leaves a source: two levels
    # Kahn's peeling, one vectorised pass per level: each edge touched once
    D = sp.csr_array((np.ones(a.size), (a, b)), shape=(nb, nb))     # (duplicates summed)
    indeg = np.bincount(D.indices, minlength=nb)
    frontier = np.flatnonzero(indeg == 0)
    k = 0
    while frontier.size:
        level[frontier] = k
        lo, hi = D.indptr[frontier], D.indptr[frontier + 1]
        cnt = hi - lo
        if cnt.sum() == 0:
            break
        idx = ranges(lo, cnt)
        tgt = D.indices[idx]
        indeg -= np.bincount(tgt, minlength=nb)
        done = tgt[indeg[tgt] == 0]
        if 8 * done.size > nb:               # a large frontier: a mask, not a sort
            mark = np.zeros(nb, dtype=bool)
            mark[done] = True
            frontier = np.flatnonzero(mark)
        else:
            frontier = unique_ints(done)
        k += 1
    return level


def _run_by_levels(A, rhs):
    """A run of small blocks solved level by level of its block DAG (sparse ``rhs``)."""
    nb, lab = topological_order(A)
    level = block_levels(A, lab, nb)
    node_level = level[lab]
    order = stable_order(node_level)
    bounds = np.searchsorted(node_level[order], np.arange(level.max(initial=0) + 2))
    sizes = np.bincount(lab, minlength=nb)
    d = A.diagonal()
    A = sp.csr_array(A)
    X = sp.csr_array(rhs.shape)
    for lo, hi in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
        rows = order[lo:hi]
        sub = sp.csr_array(A[rows])
        r = sp.csr_array(rhs[rows])
        if lo:
            r = sp.csr_array(r - sub @ X)
        single = sizes[lab[rows]] == 1
        # 1 x 1 blocks: x = r / a_ll (a row scaling of the sparse rhs)
        xs = sp.csr_array(sp.diags_array(np.where(single, 1.0 / d[rows], 0.0)) @ r)
        pieces = [sp.coo_array(xs)]
        for blk in unique_ints(lab[rows[~single]]).tolist():
            loc = np.flatnonzero(lab[rows] == blk)
            Ab = sub[loc][:, rows[loc]].toarray()
            xb = sp.coo_array(_dense_on_columns(lambda b, Ab=Ab: np.linalg.solve(Ab, b), r[loc]))
            pieces.append(sp.coo_array((xb.data, (loc[xb.row], xb.col)), shape=r.shape))
        xl = sp.coo_array(sp.csr_array(sum(pieces[1:], pieces[0])))
        part = sp.coo_array((xl.data, (rows[xl.row], xl.col)), shape=rhs.shape)
        X = sp.csr_array(X + part)
    return X


def diagonal_solve(d, B, *, what="M-matrix solve", rtol=None, rows=None, share=False):
    """``X = diag(d)^-1 B`` for a nonzero ``d`` and a canonical CSR ``B``
    (sorted, no duplicates): CSR without zeros, the backward error checked as
    a direct block's; ``rows``: the row of each entry of ``B``, if the caller
    has them; ``share``: ``X`` keeps ``B``'s index arrays (the caller's own
    ``B``)."""
    rtol = SOLVE_RTOL if rtol is None else float(rtol)
    n = B.shape[0]
    if rows is None:
        rows = np.repeat(np.arange(n), np.diff(B.indptr))
    dr = d[rows]
    x = B.data * (1.0 / dr)
    _check_direct(_ratio(float(np.abs(B.data - dr * x).max(initial=0.0)),
                         float(np.abs(d).max(initial=0.0)) * float(np.abs(x).max(initial=0.0))
                         + _csr_max(B)), rtol, what, n)
    X = sp.csr_array((x, B.indices if share else B.indices.copy(),
                      B.indptr if share else B.indptr.copy()), shape=B.shape)
    if not x.all():
        X.eliminate_zeros()
    return X


def _msolve_sparse(M, B, what, rtol, direct_block, progress, components=None):
    """:func:`msolve` for a sparse ``B``, each segment solved only for its active columns."""
    n = M.shape[0]
    B = sp.csr_array(B, dtype=np.float64)
    if B.ndim != 2 or B.shape[0] != n:
        raise ValueError(f"B must have {n} rows, got shape {B.shape}")
    k = B.shape[1]
    if n == 0:
        return sp.csr_array((0, k))
    d = M.diagonal()
    if np.count_nonzero(M.data) == np.count_nonzero(d) and d.all():
        # a diagonal M (every block 1 x 1, no edge between them): one row scaling
        if not B.has_canonical_format:
            B = sp.csr_array(B, copy=True)             # (the caller's B untouched)
            B.sum_duplicates()
        return diagonal_solve(d, B, what=what, rtol=rtol)
    order, Mp, segments = _segments(M, direct_block, components)
    Bp = B if order is None else sp.csr_array(B[order])
    solved = []                      # CSR blocks of X (permuted), one per segment
    Xp = sp.csr_array((0, k))
    with progress_bar(n, desc=what, unit="rows", enabled=progress) as bar:
        for lo, hi, is_big in segments:
            left, A = _block_rows(Mp, lo, hi)
            rhs = sp.csr_array(Bp[lo:hi])
            if lo:
                rhs = sp.csr_array(rhs - left @ Xp)
            rhs.eliminate_zeros()
            if is_big:
                x = _dense_on_columns(lambda b, A=A: _krylov(A, b, rtol, what), rhs)
            else:
                active = unique_ints(rhs.indices).size
                if (hi - lo) * active <= max(_DENSE_FILL * rhs.nnz, _DENSE_ENTRIES):
                    x = _dense_on_columns(lambda b, A=A: _direct(A, b), rhs)
                else:
                    x = _run_by_levels(A, rhs)
                A = _canonical(A)
                _check_direct(_sparse_backward_error(A, x, rhs, _inf_norm(A)), rtol, what,
                              hi - lo)
            solved.append(sp.csr_array(x))
            Xp = sp.csr_array(sp.vstack(solved, format="csr"))
            bar.update(hi - lo)
    if order is None:
        return Xp
    inv = np.empty(n, dtype=np.intp)
    inv[order] = np.arange(n)
    return sp.csr_array(Xp[inv])
