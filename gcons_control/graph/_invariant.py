"""``min Re lambda(L-hat)`` at scale: exact pruning of L-hat's blocks (private).

Every eigenvalue of a block inside the quotient's strong component ``T`` has
real part at least ``g_T``, the least in-weight a cluster of ``T`` receives
from outside ``T`` (Gershgorin under Lemma 2; ``docs/architecture.md``,
*Algorithms*).  Small blocks go first by batched LAPACK; the others, in
increasing order of ``g_T`` and in batches, are skipped once ``g_T`` is not
below the best value so far, else solved densely or by one residual-checked
ARPACK run on the batch's block-diagonal union.
"""

import math
import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._routes import dense_route
from .._tolerances import ARPACK_RTOL
from .._progress import progress_bar
from ..exceptions import ConvergenceError

__all__ = []

#: Dense blocks up to this many rows: batched LAPACK first, never pruned.
SMALL_BLOCK = 64

#: ARPACK basis size of the first attempt (doubled, then tripled, on failure)
#: and its stopping tolerance (looser above ``_TOL_ROWS`` rows); the residual
#: is checked afterwards against ``ARPACK_RTOL * ||batch||_inf``.
_NCV = 40
_TOL = 1e-10
_TOL_ROWS = 100_000
_TOL_LARGE = 1e-8

#: Largest number of rows of one ARPACK batch (a larger block is alone).
BATCH_ROWS = 200_000

#: A dense batch holds blocks up to this sum of cubed sizes (about a
#: second), so that pruning acts between them.
_DENSE_BATCH_WORK = 1e9

#: ``method="auto"``: blocks above SMALL_BLOCK rows stay dense (up to
#: ``AUTO_DENSE_SIZE``) only while the sum of their cubed sizes -- the dense
#: work, about 1 s per 1e9 on one core -- stays below this.
DENSE_WORK = 2e10


def routes(method, sizes, dense_limit):
    """Dense (True) or ARPACK (False) per block."""
    dense = np.array([dense_route(method, int(s), dense_limit=dense_limit) == "dense"
                      for s in sizes.tolist()], dtype=bool)
    if method == "auto":
        mid = dense & (sizes > SMALL_BLOCK)
        if float((sizes[mid].astype(float) ** 3).sum()) > DENSE_WORK:
            dense &= ~mid
    return dense


def quotient_lower_bounds(net, q_labels, n_groups):
    """``g_T`` per strong component T of the quotient: the least in-weight a cluster of T receives from outside T."""
    A = net.csr.quotient_adjacency.tocoo()
    outside = q_labels[A.row] != q_labels[A.col]
    w = np.bincount(A.row[outside], weights=A.data[outside], minlength=net.n_clusters)
    g = np.full(n_groups, np.inf)
    np.minimum.at(g, q_labels, w)
    return g


def arpack_least_real(op, scale, *, k, ncv, tol, what):
    """``(value, eigenvalue, residual)`` of the least real part of ``op`` by ARPACK
    ``which="SR"``: three attempts with growing bases, the residual checked
    against ``ARPACK_RTOL * scale``."""
    n = op.shape[0]
    last = None
    for attempt in range(3):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                vals, vecs = spla.eigs(op, k=k, which="SR", ncv=min(n, ncv * (attempt + 1)),
                                       tol=tol, maxiter=50 * n)
        except spla.ArpackNoConvergence as exc:
            last = exc
            continue
        i = int(np.argmin(vals.real))
        v = vecs[:, i]
        res = float(np.linalg.norm(op @ v - vals[i] * v) / np.linalg.norm(v))
        if res <= ARPACK_RTOL * scale:
            return float(vals[i].real), complex(vals[i]), res
        last = f"eigenpair residual {res:.3g} exceeds {ARPACK_RTOL:g} x {scale:.3g}"
    raise ConvergenceError(
        f"ARPACK (scipy.sparse.linalg.eigs, which='SR') did not converge on {what} after "
        f"3 attempts ({last}); retry with method='dense' if it fits in memory")


def _arpack_union(M):
    """Least real part of the block-diagonal ``M`` by ARPACK, residual-checked."""
    n = M.shape[0]
    # two wanted Ritz values (a conjugate pair, or the least and the next)
    # and 40 basis vectors: measured fastest on blocks of 1e3 - 3e5 rows
    return arpack_least_real(M, float(abs(M).sum(axis=1).max(initial=0.0)),
                             k=min(2, n - 2), ncv=_NCV,
                             tol=_TOL if n <= _TOL_ROWS else _TOL_LARGE,
                             what=f"a {n} x {n} union of L-hat's blocks")


def pruned_least_real(b, lower, dense, dense_eigenvalues, *,
                      progress=True, desc="min Re lambda(L-hat)"):
    """``(value, eigenvalue, residual, route)``: the least real part over the blocks of ``b`` not excluded by ``lower``."""
    sizes = b.sizes
    nb = sizes.size
    best = (math.inf, complex(math.nan), 0.0, "dense")
    g = lower[b.group]
    small = dense & (sizes <= SMALL_BLOCK)
    with progress_bar(int(sizes.sum()), desc=desc, unit="rows", enabled=progress) as bar:
        if small.any():
            ev, _, _ = dense_eigenvalues(b, small)
            if ev.size:
                i = int(np.argmin(ev.real))
                best = (float(ev[i].real), complex(ev[i]), 0.0, "dense")
            bar.update(int(sizes[small].sum()))
        order = np.flatnonzero(~small)
        order = order[np.argsort(g[order], kind="stable")]
        M = None
        pos = 0
        while pos < order.size:
            order_left = order[pos:]
            keep = g[order_left] < best[0]
            bar.update(int(sizes[order_left[~keep]].sum()))
            order = np.r_[order[:pos], order_left[keep]]
            if pos >= order.size:
                break
            first = order[pos]
            is_dense = bool(dense[first])
            # a batch: consecutive blocks (by bound) of the same route, up to BATCH_ROWS
            end = pos + 1
            total = int(sizes[first])
            work = float(sizes[first]) ** 3
            while end < order.size:
                k = order[end]
                if bool(dense[k]) != is_dense or total + int(sizes[k]) > BATCH_ROWS:
                    break
                if is_dense and work + float(sizes[k]) ** 3 > _DENSE_BATCH_WORK:
                    break
                total += int(sizes[k])
                work += float(sizes[k]) ** 3
                end += 1
            batch = order[pos:end]
            pos = end
            if is_dense:
                sel = np.zeros(nb, dtype=bool)
                sel[batch] = True
                ev, _, _ = dense_eigenvalues(b, sel)
                i = int(np.argmin(ev.real))
                cand = (float(ev[i].real), complex(ev[i]), 0.0, "dense")
            else:
                if M is None:
                    M = b.matrix.tocoo()
                    inside = b.block[M.row] == b.block[M.col]
                    M = sp.csr_array((M.data[inside], (M.row[inside], M.col[inside])),
                                     shape=M.shape)
                in_batch = np.zeros(nb, dtype=bool)
                in_batch[batch] = True
                rows = np.flatnonzero(in_batch[b.block])
                val, ev, res = _arpack_union(sp.csr_array(M[rows][:, rows]))
                cand = (val, ev, res, "sparse")
            if cand[0] < best[0]:
                best = cand
            bar.update(total)
            bar.set_postfix_str(f"min so far {best[0]:.6g}")
    return best
