"""Zero and equal values (private): which computed numbers are one.

Zero eigenvalues by Lemma 1's count, never by a threshold
(:func:`deflate_zeros`); canonical groups from pairs or labels
(:func:`linked_groups`); single-linkage groups of close rows
(:func:`group_close`); groups of numerically equal eigenvalues from their
condition numbers (:func:`eigenvalue_groups`); the spread rule of
Assumption 1 (:func:`spread_exceeds`).
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from ._components import stable_order
from ._tolerances import EEP_RTOL, EIG_COND_FACTOR, EIG_RTOL, EPS, ZERO_RTOL
from .exceptions import ParameterError

__all__ = []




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


def linked_groups(n, pairs):
    """Canonical groups (connected components) of ``range(n)`` joined by ``pairs``.

    Each group sorted, groups ordered by their smallest member.

    Examples
    --------
    >>> linked_groups(5, [(3, 1), (4, 0)])
    ((0, 4), (1, 3), (2,))
    """
    return groups_from_labels(linked_labels(n, pairs))


def linked_labels(n, pairs):
    """One component label per item of ``range(n)`` joined by ``pairs``
    (the labels behind :func:`linked_groups`)."""
    n = int(n)
    if n == 0:
        return np.zeros(0, dtype=np.intp)
    pairs = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    G = sp.csr_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return csgraph.connected_components(G, directed=False)[1]


def groups_from_labels(labels):
    """Canonical groups from one label per item (same form as :func:`linked_groups`)."""
    return tuples_from_sets(*sets_from_labels(labels))


def sets_from_labels(labels):
    """The canonical groups of :func:`groups_from_labels` as arrays ``(flat,
    offsets)``: group g is ``flat[offsets[g]:offsets[g + 1]]`` (sorted,
    groups ordered by their smallest member), no Python object per group.

    Examples
    --------
    >>> flat, offsets = sets_from_labels([2, 0, 2, 1, 0])
    >>> flat.tolist(), offsets.tolist()
    ([0, 2, 1, 4, 3], [0, 2, 4, 5])
    """
    lab = np.asarray(labels)
    n = lab.size
    if n == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(1, dtype=np.intp)
    if lab.dtype.kind not in "iub" or lab.min() < 0 or lab.max() >= 4 * n:
        lab = np.unique(lab, return_inverse=True)[1].ravel()     # labels 0..G-1
    # the first item of each item's group; groups numbered by their first
    # items, which are in order
    first = np.empty(int(lab.max()) + 1, dtype=np.intp)
    item = np.arange(n)
    first[lab[::-1]] = item[::-1]               # (the last write, the smallest, stays)
    f = first[lab]
    is_first = f == item
    rank = np.cumsum(is_first)
    n_groups = int(rank[-1])
    if n_groups == n:                           # every item alone
        return item, np.arange(n + 1)
    rank -= 1
    g = rank[f]
    ptr = np.r_[0, np.cumsum(np.bincount(g, minlength=n_groups))]
    flat = np.empty(n, dtype=np.intp)
    flat[ptr[:-1]] = np.flatnonzero(is_first)
    # the other items of each group after its first, in order: by group,
    # then by item (a stable sort of the items in order), filling the rest
    rest = np.flatnonzero(~is_first)
    tail = np.ones(n, dtype=bool)
    tail[ptr[:-1]] = False
    flat[tail] = rest[stable_order(g[rest])]
    return flat, ptr


def tuples_from_sets(flat, ptr):
    """``tuple(tuple(flat[ptr[g]:ptr[g + 1]]) for each g)`` of int arrays,
    with the one-item case (every set a single item) in one C-level pass."""
    if flat.size == ptr.size - 1 and np.all(np.diff(ptr) == 1):
        return tuple(zip(flat.tolist()))
    flat, ptr = flat.tolist(), ptr.tolist()
    return tuple(tuple(flat[a:b]) for a, b in zip(ptr, ptr[1:]))


def lists_from_sets(flat, ptr, names=None):
    """The sets ``(flat, ptr)`` as a list of lists, each item ``names[i]``
    (an object array) when given, else the int ``i``."""
    fl = flat.tolist() if names is None else names[flat].tolist()
    if flat.size == ptr.size - 1 and np.all(np.diff(ptr) == 1):
        return [[x] for x in fl]
    ptr = ptr.tolist()
    return [fl[a:b] for a, b in zip(ptr, ptr[1:])]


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
    rng = np.random.default_rng(0x5EED)
    u = rng.standard_normal(points.shape[1])
    u /= np.abs(u).sum()                 # |u . x| <= ||x||_inf
    return _window_pairs(points @ u, radius)


def _window_pairs(p, radius):
    """Pairs ``(i, j)`` of indices with ``|p_i - p_j| <= radius``."""
    order = np.argsort(p)                 # (ties: the same pairs in any order)
    return order[_sorted_window_pairs(p[order], radius)]


def _sorted_window_pairs(ps, radius):
    """:func:`_window_pairs` of values ``ps`` sorted ascending (positions in ``ps``)."""
    out = []
    # window: for each i, the run of j > i with ps[j] <= ps[i] + radius,
    # searched for only where it holds i + 1 (sorted: else it is empty)
    top = ps + radius
    i0 = np.flatnonzero(ps[1:] <= top[:-1])
    hi = np.searchsorted(ps, top[i0], side="right")
    for k in range(1, int((hi - i0).max(initial=1))):
        ok = i0 + k < hi
        if not ok.any():
            break
        i = i0[ok]
        out.append(np.column_stack([i, i + k]))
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
    A scipy.sparse ``points`` (real) is compared row by row in its sparse
    form: the same rule, memory O(nnz).
    """
    return groups_from_labels(close_labels(points, atol, norm=norm))


def close_labels(points, atol, *, norm="inf"):
    """One label per row of ``points``: the single-linkage components of
    :func:`group_close` (its rule, as labels)."""
    if sp.issparse(points):
        return _close_labels_sparse(points, atol, norm)
    X = np.asarray(points)
    if X.ndim == 1:
        X = X[:, None]
    if np.iscomplexobj(X):
        X = np.concatenate([X.real, X.imag], axis=1)
    X = np.asarray(X, dtype=float)
    n = X.shape[0]
    if n == 0 or X.shape[1] == 0:
        return np.zeros(n, dtype=np.intp)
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
    return linked_labels(n, np.concatenate([same, first[cand].reshape(-1, 2)]))


def _close_labels_sparse(points, atol, norm):
    X = sp.csr_array(points, dtype=float)
    if not (X.has_canonical_format and X.data.all()):      # (else read as it is)
        X = sp.csr_array(X, copy=True)
        X.sum_duplicates()
        X.eliminate_zeros()
        X.sort_indices()
    n = X.shape[0]
    if n == 0 or X.shape[1] == 0:
        return np.zeros(n, dtype=np.intp)
    # the difference of two rows has at most 2 k nonzeros (k the most in a
    # row), so |u . (x - y)| <= (the sum of the 2 k largest |u_c|) ||x - y||_inf
    # (<= ||x - y||_2): a projection with entries of order one keeps distinct
    # sparse rows apart in any dimension (the dense rule's ||u||_1 = 1 would
    # crowd them in a window of many)
    k = int(np.diff(X.indptr).max(initial=0))
    rng = np.random.default_rng(0x5EED)
    u = rng.uniform(-1.0, 1.0, X.shape[1])
    proj = X @ u
    # (plus the rounding of two computed projections, each a sum of k terms
    # of size at most max|x|)
    slack = 4 * k * k * EPS * float(np.abs(X.data).max(initial=0.0))

    def radius(v):
        a = np.abs(v)
        if a.size > 2 * k:
            a = np.partition(a, a.size - 2 * k)[a.size - 2 * k:] if k else a[:0]
        return float(a.sum()) * atol + slack
    order = np.argsort(proj)             # (ties: in any order)
    p = proj[order]
    # identical rows have identical projections: neighbours in this order
    # with equal projections and equal entries are one row, so a large group
    # of equal rows costs one sort, not O(n^2) candidate pairs (equal rows
    # split by another of the same projection stay apart here and are
    # linked below, at distance 0)
    new = np.ones(n, dtype=bool)
    t = np.flatnonzero(p[1:] == p[:-1])
    if t.size:
        new[t + 1] = ~_equal_rows(X, order[t], order[t + 1])
    rep = np.flatnonzero(new)                    # distinct rows, by projection
    rid = np.cumsum(new) - 1                     # each sorted row's among them
    cand = _sorted_window_pairs(p[rep], radius(u))
    if cand.shape[0] > rep.size:
        # rows crowding in this projection: a second one, the same necessary
        # bound, leaves the few pairs to compare entry by entry
        u2 = rng.uniform(-1.0, 1.0, X.shape[1])
        q = (X @ u2)[order[rep]]
        cand = cand[np.abs(q[cand[:, 0]] - q[cand[:, 1]]) <= radius(u2)]
    if cand.size:
        D = sp.csr_array(X[order[rep[cand[:, 0]]]] - X[order[rep[cand[:, 1]]]])
        a = np.abs(D.data) if norm == "inf" else D.data * D.data
        has = np.flatnonzero(np.diff(D.indptr))
        d = np.zeros(cand.shape[0])
        if has.size:
            red = np.maximum if norm == "inf" else np.add
            d[has] = red.reduceat(a, D.indptr[has])
        if norm != "inf":
            d = np.sqrt(d)
        cand = cand[d <= atol]
    if cand.size:                            # close distinct rows: their components
        rid = linked_labels(rep.size, cand)[rid]
    lab = np.empty(n, dtype=np.intp)
    lab[order] = rid
    return lab


def _equal_rows(X, a, b):
    """Whether rows ``a[i]`` and ``b[i]`` of the canonical CSR ``X`` hold the
    same entries (columns and values), for each i; O(their nnz)."""
    length = np.diff(X.indptr)
    same = length[a] == length[b]
    i = np.flatnonzero(same)
    cnt = length[a[i]]
    total = int(cnt.sum())
    if not total:
        return same
    off = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    ia = np.repeat(X.indptr[a[i]], cnt) + off
    ib = np.repeat(X.indptr[b[i]], cnt) + off
    bad = (X.indices[ia] != X.indices[ib]) | (X.data[ia] != X.data[ib])
    same[i[np.bincount(np.repeat(np.arange(i.size), cnt)[bad], minlength=i.size) > 0]] = False
    return same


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


def cap_clustered_errors(ev, err, norm, factor=EIG_COND_FACTOR):
    """The Hoelder cap of :func:`eigenvalue_groups` (see there): for an
    eigenvalue whose first-order disk holds other computed eigenvalues, the
    smallest ``k >= 2`` whose disk of radius ``100 eps^(1/k) norm`` holds at
    least ``k`` of them (itself included) -- a cluster of ``k`` eigenvalues
    as close as a ``k``-fold defective one computed in double precision."""
    err = err.copy()
    floor = factor * EPS * norm
    for i in np.flatnonzero(err > floor):
        d = np.abs(ev - ev[i])
        if np.count_nonzero(d <= err[i]) <= 1:
            continue                      # isolated: the first-order bound holds
        for k in range(2, ev.size + 1):
            cap = factor * EPS ** (1.0 / k) * norm
            if cap >= err[i]:
                break
            if np.count_nonzero(d <= cap) >= k:
                err[i] = cap
                break
    return err


def eigenvalue_groups(eigenvalues, condition, norm, *, eig_tol=None):
    """Groups of computed eigenvalues that are numerically one eigenvalue.

    ``lambda_i`` and ``lambda_j`` are equal when ``|lambda_i - lambda_j| <=
    eig_tol * max(|lambda_i|, |lambda_j|) + 100 eps norm (1/s_i +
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
    rtol = EIG_RTOL if eig_tol is None else eig_tol
    ev = np.asarray(eigenvalues, dtype=complex).ravel()
    n = ev.size
    if n == 0:
        return ()
    s = np.asarray(condition, dtype=float).ravel()
    with np.errstate(divide="ignore"):
        err = np.where(s > 0, EIG_COND_FACTOR * EPS * float(norm) / s, np.inf)
    err = np.where(np.isfinite(err), err, float(norm) if norm > 0 else 0.0)
    err = cap_clustered_errors(ev, err, float(norm))
    mag = np.abs(ev)
    radius = float(2 * err.max() + rtol * mag.max())
    cand = _candidate_pairs(np.column_stack([ev.real, ev.imag]), radius)
    if cand.size:
        i, j = cand[:, 0], cand[:, 1]
        ok = np.abs(ev[i] - ev[j]) <= rtol * np.maximum(mag[i], mag[j]) + err[i] + err[j]
        cand = cand[ok]
    return linked_groups(n, cand)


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
