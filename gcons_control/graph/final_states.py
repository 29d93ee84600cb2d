"""Section III: reaches, the Frobenius form (19)-(20) and Theorem 3's final states (24).

With cluster spanning trees (Theorem 2) the MAS (4) converges, for delta
large enough, to ``x(t) -> (Pi (x) e^{At}) x(0)`` with ``Pi = U V^T``
(Theorem 3, eq. (24)): column p of ``V`` is the left zero-eigenvector
``nu_p`` of the p-th block of the Frobenius form, column p of ``U`` is
``mu_p``, 1 on that block and given by eq. (24b) on the common part F.
``U`` is constant on clusters: under Assumption 1, ``L H = H L_G`` for the
cluster indicator H, so ``U = H U-bar`` with ``U-bar`` (N, m) the
final-state weights of the clusters, from one N x N solve.

This module imports numpy and scipy only.
"""

import contextlib
import gc
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from .._progress import honours_progress
from .._components import first_node_of, ranges, stable_order, unique_ints
from .._grouping import close_labels, linked_labels, sets_from_labels, tuples_from_sets
from .._memo import NetworkMemo
from .._results import Result, read_only, readonly
from .._routes import check_dense_size
from .._tolerances import ROW_RTOL, SOLVE_RTOL
from .._validation import check_bool, check_choice, check_network, check_progress, check_tol
from ..exceptions import ConvergenceError, NotConsensusableError
from . import topology
from ._msolve import block_levels, diagonal_solve, msolve, topological_order

__all__ = ["Reaches", "reaches", "final_state_factors", "final_state_matrix",
           "final_state_groups"]

_memo = NetworkMemo()


@dataclass(frozen=True, repr=False)
class Reaches(Result):
    """Reaches of the quotient graph (Section III-B, Caughman & Veerman).

    Attributes
    ----------
    reaches : tuple of tuple of int
        ``R_p``: the clusters reachable from the p-th root component of the
        quotient graph; reaches are numbered by their smallest root cluster.
    exclusive : tuple of tuple of int
        ``V_p = R_p minus the union of the other reaches``.
    common : tuple of int
        ``F``: clusters in two or more reaches.
    roots : tuple of tuple of int
        The clusters of each reach's root (source strong component).
    frobenius_order : (L,) int ndarray
        Node permutation bringing L into the Frobenius form of eq. (20):
        the nodes of V_1, ..., V_m, then those of F.
    blocks : tuple of (k,) int ndarray
        Node indices of each block ``C-bar_p`` of eq. (20), in
        ``frobenius_order`` (the last entry is ``F``'s nodes, possibly empty).
    cluster_blocks : (N,) int ndarray
        The block of each cluster: p for a cluster of ``V_p``, m for ``F``.
    membership : (N, m) bool scipy.sparse.csr_array
        ``membership[i, p]``: cluster i lies in ``R_p`` (the sparsity
        pattern of Theorem 3's cluster weights).
    """

    # the block of eq. (20) of each cluster: its reach if exclusive, m for F
    cluster_blocks: np.ndarray
    membership: object = field(repr=False, compare=False)
    # the clusters of each root, flat, and where each root's run starts
    root_sets: tuple = field(repr=False, compare=False)
    # the network's nodes in cluster order and the cluster of each node (the
    # node-level Frobenius order is built from them when first read)
    nodes: tuple = field(repr=False, compare=False)

    _dict_omit = ("cluster_blocks", "root_sets", "nodes", "membership")
    _dict_add = ("reaches", "exclusive", "common", "roots")
    _repr_fields = ("reaches", "common")

    def _to_dict(self, d):
        return {k: d[k] for k in ("reaches", "exclusive", "common", "roots")}

    def sets(self, kind):
        """One kind of set as arrays, without a Python object per set.

        Parameters
        ----------
        kind : {"reaches", "exclusive", "common", "roots"}

        Returns
        -------
        flat, offsets : int ndarray
            Set p is ``flat[offsets[p]:offsets[p + 1]]`` (the same clusters,
            in the same order, as the attribute of that name; ``"common"``
            is one set).

        Examples
        --------
        >>> import numpy as np
        >>> from gcons_control import ClusteredNetwork
        >>> W = np.zeros((6, 6))
        >>> W[0, 1] = W[1, 0] = W[2, 3] = W[3, 2] = W[4, 5] = W[5, 4] = 1
        >>> W[4, 0] = W[5, 1] = W[4, 2] = W[5, 3] = .5
        >>> r = reaches(ClusteredNetwork(W, [[0, 1], [2, 3], [4, 5]], convention="in"))
        >>> flat, offsets = r.sets("reaches")
        >>> flat.tolist(), offsets.tolist()
        ([0, 2, 1, 2], [0, 2, 4])
        """
        check_choice(kind, "kind", ("reaches", "exclusive", "common", "roots"))
        if kind == "roots":
            return self.root_sets
        cache = self.__dict__.setdefault("_set_cache", {})   # read-only arrays, once
        if kind not in cache:
            cache[kind] = tuple(read_only(a) for a in self._sets(kind))
        return cache[kind]

    def _sets(self, kind):
        R = self.membership
        counts = np.diff(R.indptr)
        if kind == "common":
            F = np.flatnonzero(counts >= 2)
            return F, np.array([0, F.size])
        m = R.shape[1]
        if kind == "reaches" and counts.max(initial=0) <= 1:
            return self.sets("exclusive")          # one reach per cluster: the same sets
        if kind == "exclusive":
            # one reach per cluster: the clusters sorted by it (stable: in order)
            ex = np.flatnonzero(counts == 1)
            col = R.indices[R.indptr[ex]]
            return ex[stable_order(col)], \
                np.r_[0, np.cumsum(np.bincount(col, minlength=m))]
        C = sp.csc_array(R)          # (R holds no explicit zeros)
        C.sort_indices()
        return C.indices, C.indptr

    # the tuples are built from the arrays on first use only
    @cached_property
    def reaches(self):
        with gc_paused():
            return tuples_from_sets(*self.sets("reaches"))

    @cached_property
    def exclusive(self):
        with gc_paused():
            return tuples_from_sets(*self.sets("exclusive"))

    @cached_property
    def common(self):
        return tuple(self.sets("common")[0].tolist())

    @cached_property
    def roots(self):
        with gc_paused():
            return tuples_from_sets(*self.root_sets)

    @cached_property
    def _frobenius(self):
        order, labels = self.nodes
        node_blk = self.cluster_blocks[labels[order]]
        frob = np.asarray(order[stable_order(node_blk)], dtype=np.intp)
        cuts = np.r_[0, np.cumsum(np.bincount(node_blk, minlength=self.n_reaches + 1))]
        return read_only(frob), read_only(cuts)

    @property
    def frobenius_order(self):
        return self._frobenius[0]

    @property
    def block_offsets(self):
        # where each block of eq. (20) starts in frobenius_order (and its end)
        return self._frobenius[1]

    @cached_property
    def blocks(self):
        cuts = self.block_offsets.tolist()
        return tuple(self.frobenius_order[a:b] for a, b in zip(cuts, cuts[1:]))

    @property
    def n_reaches(self):
        """m, the number of reaches (= quotient spanning forest size)."""
        return self.membership.shape[1]


def reaches(net):
    """The reaches of the quotient graph and the Frobenius order of eq. (20).

    Parameters
    ----------
    net : ClusteredNetwork

    Returns
    -------
    Reaches

    Examples
    --------
    Clusters 0 and 1 are roots; both feed cluster 2 (the common part):

    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.zeros((6, 6))
    >>> W[0, 1] = W[1, 0] = W[2, 3] = W[3, 2] = W[4, 5] = W[5, 4] = 1
    >>> W[4, 0] = W[5, 1] = W[4, 2] = W[5, 3] = .5
    >>> r = reaches(ClusteredNetwork(W, [[0, 1], [2, 3], [4, 5]], convention="in"))
    >>> r.reaches, r.exclusive, r.common
    (((0, 2), (1, 2)), ((0,), (1,)), (2,))
    """
    def build():
        with gc_paused():
            return _reaches(net)
    return _memo.get(net, "reaches", build)


@contextlib.contextmanager
def gc_paused():
    """Pause the cyclic garbage collector while many small tuples or lists
    are built (they hold no cycles; its passes over them would cost more
    than building them)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


#: Reaches by one breadth-first search per root while that costs at most
#: this many node and edge visits; above it (many roots) by one pass over
#: the levels of the quotient's condensation, O(nnz of the reach sets).
_BFS_WORK = 20_000_000


def _reach_matrix(A, comp, sources, first):
    """(N, m) boolean CSR: cluster ``i`` lies in the reach of ``sources[p]``
    (``first``: the smallest cluster of each)."""
    N, m = A.shape[0], sources.size
    if m * (N + A.nnz) <= _BFS_WORK:
        AT = sp.csr_array(A.T)
        hit = [csgraph.breadth_first_order(AT, int(v), directed=True,
                                           return_predecessors=False)
               for v in first.tolist()]
        rows = np.concatenate(hit) if hit else np.zeros(0, np.intp)
        cols = np.repeat(np.arange(m), [h.size for h in hit])
    else:
        return _reach_levels(A, comp, first)
    R = sp.csr_array((np.ones(rows.size, dtype=bool), (rows, cols)), shape=(N, m))
    R.sum_duplicates()
    return R


def _reach_levels(A, comp, first):
    """:func:`_reach_matrix` by one pass per level of the quotient's
    condensation (many roots)."""
    N, m = A.shape[0], first.size
    # the reach sets of a component are the union of those of the
    # components it hears: one pass per level of the DAG (the quotient's
    # components, renumbered topologically if need be)
    nb = int(comp.max(initial=-1)) + 1
    n_in = np.diff(A.indptr)
    a, b = comp[A.indices], np.repeat(comp, n_in)
    keep = a != b
    a, b = a[keep], b[keep]
    lab = comp
    is_src = np.zeros(nb, dtype=bool)
    is_src[comp[first]] = True
    # every edge between blocks leaving a source: one level, edges in any order
    one_level = bool(is_src[a].all())
    if not one_level:
        if not np.all(a < b):
            nb, lab = topological_order(A)
            a, b = lab[A.indices], np.repeat(lab, n_in)
            keep = a < b
            a, b = a[keep], b[keep]
        level = block_levels(A, lab, nb, edges=(a, b))
    # each block's reaches, sorted, stored flat: block c's are
    # flat[pos[c]:pos[c] + cnt[c]]; level 0 (the sources) its own one
    cnt = np.zeros(nb, dtype=np.intp)
    pos = np.zeros(nb, dtype=np.intp)
    cnt[lab[first]] = 1
    pos[lab[first]] = np.arange(m)
    flat, used = np.empty(max(2 * m, m + a.size, 16), dtype=np.intp), m
    flat[:m] = np.arange(m)
    if one_level:
        cuts = np.array([0, a.size] if a.size else [0])
    else:
        by = stable_order(level[b])
        a, b = a[by], b[by]
        cuts = np.searchsorted(level[b], np.arange(1, level.max(initial=0) + 2))
    for lo, hi in zip(cuts[:-1].tolist(), cuts[1:].tolist()):
        ea, eb = a[lo:hi], b[lo:hi]
        k = cnt[ea]
        if np.all(k == 1):                       # tails of one reach each
            key = eb.astype(np.int64) * m + flat[pos[ea]]
        else:
            at = ranges(pos[ea], k)
            key = np.repeat(eb, k).astype(np.int64) * m + flat[at]
        key = unique_ints(key)
        heads = key // m
        cols = key - heads * m
        new = np.flatnonzero(np.r_[True, heads[1:] != heads[:-1]])
        hb = heads[new]
        cnt[hb] = np.diff(np.r_[new, key.size])
        pos[hb] = used + new
        if used + key.size > flat.size:
            flat = np.concatenate([flat[:used], np.empty(max(flat.size, key.size), np.intp)])
        flat[used:used + key.size] = cols
        used += key.size
    k = cnt[lab]
    ptr = np.r_[0, np.cumsum(k)]
    start = pos[lab]
    if np.array_equal(start, ptr[:-1]):
        cols = flat[:ptr[-1]]          # the blocks' sets already in cluster order
    else:
        cols = flat[np.repeat(start - ptr[:-1], k) + np.arange(int(ptr[-1]))]
    return sp.csr_array((np.ones(cols.size, dtype=bool), cols, ptr), shape=(N, m))


def _reaches(net):
    A = net.csr.quotient_adjacency
    _, comp, is_src = topology.quotient_condensation(net)
    sources = np.flatnonzero(is_src)
    first = first_node_of(comp, sources)
    rank = stable_order(first)                                      # by root cluster
    sources, first = sources[rank], first[rank]
    N, m = net.n_clusters, sources.size
    R = _reach_matrix(sp.csr_array(A), comp, sources, first)
    counts = np.diff(R.indptr)
    # the block of each cluster: its reach if exclusive, m for F
    blk = np.full(N, m, dtype=np.intp)
    ex_rows = np.flatnonzero(counts == 1)
    blk[ex_rows] = R.indices[R.indptr[ex_rows]]
    # memoized per network: read-only, so editing a result cannot change later ones
    root_sets = tuple(read_only(a) for a in _roots(comp, sources, first))
    return Reaches(cluster_blocks=read_only(blk), membership=read_only(R),
                   root_sets=root_sets, nodes=(net.cluster_order, net.labels))


def _roots(comp, sources, first):
    """The clusters of each source component, in the order of ``sources``
    (``first``: the smallest cluster of each)."""
    size = np.bincount(comp)
    if np.all(size[sources] == 1):                  # one cluster each
        return np.asarray(first, dtype=np.intp), np.arange(sources.size + 1)
    by = stable_order(comp)
    bounds = np.r_[0, np.cumsum(size)]
    lo, hi = bounds[sources], bounds[sources + 1]
    cnt = hi - lo
    idx = ranges(lo, cnt)
    return by[idx], np.r_[0, np.cumsum(cnt)]


def _check_theorem3(net):
    if not net.is_consensusable():
        raise NotConsensusableError(
            "Theorem 3 needs cluster spanning trees, but clusters "
            f"{list(net.unspanned_clusters())} cannot be spanned by one tree; "
            "no final-state matrix of eq. (24) exists")


def _sparse_cluster_weights(net, progress=True):
    """``U-bar`` (N, m) as a CSR array: row i is nonzero only on the reaches
    that hold cluster i.  Column p is 1 on ``V_p``, 0 on the other exclusive
    parts and ``-L_G,F^{-1} L_G,FR 1_p`` on the common part F -- eq. (24b) at
    the cluster level (for ``y`` solving the quotient system, ``L_F (H_F y) =
    -L_FR H_R 1_p`` by Assumption 1; ``L_G,F`` is a nonsingular M-matrix,
    Lemma 7), solved through the block-triangular form of ``L_G,F``
    (:func:`gcons_control.graph._msolve.msolve`), each block for the reaches
    that reach it only (:func:`_common_rows`).  Read-only in place (this
    module's own: no caller receives it, so no locked copy)."""
    XF = _common_rows(net, progress)
    r = reaches(net)
    N, m = net.n_clusters, r.n_reaches
    blk = r.cluster_blocks                  # the reach of an exclusive cluster, m on F
    if XF is None:
        return _private(sp.csr_array((np.ones(N), blk, np.arange(N + 1)), shape=(N, m)))
    F = r.sets("common")[0]
    ex = np.flatnonzero(blk < m)
    # row i of U-bar: one entry (its reach) for an exclusive cluster, the
    # common part's entries for a cluster of F
    f_ptr, f_col, f_val = XF.indptr, XF.indices, XF.data
    n_row = np.ones(N, dtype=np.intp)
    n_row[F] = np.diff(f_ptr)
    ptr = np.r_[0, np.cumsum(n_row)]
    col = np.empty(ptr[-1], dtype=np.intp)
    val = np.empty(ptr[-1])
    col[ptr[ex]], val[ptr[ex]] = blk[ex], 1.0
    at = np.repeat(ptr[F] - f_ptr[:-1], np.diff(f_ptr)) + np.arange(f_ptr[-1])
    col[at], val[at] = f_col, f_val
    return _private(sp.csr_array((val, col, ptr), shape=(N, m)))


def _common_rows(net, progress):
    """The rows of ``U-bar`` on the common part F (CSR, ``(|F|, m)``; None if
    F is empty), memoized per network, read-only in place (this module's own)."""
    check_progress(progress)

    def build():
        _check_theorem3(net)
        r = reaches(net)
        F = r.sets("common")[0]
        if not F.size:
            return None
        m = r.n_reaches
        f_ptr, f_col, f_val = _common_weights(net, r.membership, F, r.cluster_blocks, m,
                                              progress)
        return _private(sp.csr_array((f_val, f_col, f_ptr), shape=(F.size, m)))
    return _memo.get(net, "common weights", build)


def _private(X):
    readonly(X.data, X.indices, X.indptr)
    return X


def _common_weights(net, R, F, blk, m, progress):
    """The rows of ``U-bar`` on the common part F, ``(ptr, col, val)`` (CSR
    arrays, columns sorted in each row): eq. (24b) solved for every reach
    but the one holding the most clusters of F, whose weight is 1 minus the
    others where it reaches (rows of Pi sum to one, L_G 1 = 0).  ``blk``:
    the cluster blocks of eq. (20), the reach of an exclusive cluster, m on F."""
    what = "Theorem 3 final states (L_G on the common part F)"
    A = net.csr.quotient_adjacency
    nF = F.size
    # the quotient's in-edges of F: L_G,F = diag(alpha 1) - alpha on F x F,
    # and -L_G,FR U_R = alpha_FR times the exclusive clusters' indicator
    col, w, cnt = _rows_of(A, F)
    reach = blk[col]                            # m for a tail in F
    inner = reach == m
    # (every cluster of F hears another one: no row of F is empty)
    f_ptr = np.r_[0, np.cumsum(cnt)]
    deg = np.add.reduceat(w, f_ptr[:-1])
    diagonal = not inner.any()              # no edge inside F: L_G,F is diagonal
    if diagonal:
        # the right-hand sides in the reaches' columns; a diagonal L_G,F, a
        # row scaling, keeps their pattern: the membership R on F (a cluster
        # of F hears only exclusive ones), when every reach-edge is stored
        rhs = sp.csr_array((np.array(w), reach, f_ptr), shape=(nF, m))   # (w may be A's own)
        rhs.sum_duplicates()
        rows = np.repeat(np.arange(nF), np.diff(rhs.indptr))
        if rhs.nnz == int((R.indptr[F + 1] - R.indptr[F]).sum()):
            r_row, r_col = rows, rhs.indices
        else:
            r_row, r_col = _rows_of(R, F, rows=True)
        drop, has_drop = _dropped_reach(r_row, r_col, nF, m)
        X = diagonal_solve(deg, rhs, what=what, rows=rows, share=True)
    else:
        at_F = np.full(A.shape[0], -1, dtype=np.intp)
        at_F[F] = np.arange(nF)
        row = np.repeat(np.arange(nF), cnt)
        LF = sp.csr_array((np.r_[-w[inner], deg],
                           (np.r_[row[inner], np.arange(nF)],
                            np.r_[at_F[col[inner]], np.arange(nF)])), shape=(nF, nF))
        r_row, r_col = _rows_of(R, F, rows=True)
        drop, has_drop = _dropped_reach(r_row, r_col, nF, m)
        # the right-hand sides in the reaches' columns (the dropped one's
        # empty: a column without entries is not solved for)
        outer = ~inner & (reach != drop)
        # (rows in order: the CSR form directly, each row's entries then summed)
        rhs = sp.csr_array((w[outer], reach[outer],
                            np.r_[0, np.cumsum(np.bincount(row[outer], minlength=nF))]),
                           shape=(nF, m))
        rhs.sum_duplicates()
        # F is a union of strong components of the quotient: theirs, renumbered
        qc = topology.quotient_condensation(net)
        comp_F = qc.labels[F]
        used = np.zeros(qc.n_components, dtype=bool)
        used[comp_F] = True
        components = (int(used.sum()), (np.cumsum(used) - 1)[comp_F])
        X = msolve(LF, rhs, what=what, progress=progress, components=components)
        # a run of blocks solved together for all its columns leaves rounding
        # (~eps) where a reach does not reach: the exact weights vanish off
        # the reaches' membership (R on F without the dropped reach)
        member = r_col != drop
        ptr = np.r_[0, np.cumsum(np.bincount(r_row[member], minlength=nF))]
        X = sp.csr_array(X.multiply(sp.csr_array(
            (np.ones(ptr[-1]), r_col[member], ptr), shape=(nF, m))))
        X.eliminate_zeros()
        X.sort_indices()
    n_x = np.diff(X.indptr)
    # (a diagonal L_G,F: X on the right-hand sides' rows unless a weight underflowed)
    x_row = rows if diagonal and X.indptr is rhs.indptr else np.repeat(np.arange(nF), n_x)
    x_col, x_val = X.indices, X.data.copy()
    at_drop = x_col == drop
    other = ~at_drop
    tot = np.bincount(x_row[other], weights=x_val[other], minlength=nF)
    # a row without that reach: its last weight is 1 minus its others
    fix = np.flatnonzero(~has_drop & (n_x > 0))
    last = X.indptr[fix + 1] - 1
    x_val[last] = 1.0 - (tot[fix] - x_val[last])
    if diagonal:
        # the dropped reach's entries (computed) replaced: 1 minus the others
        x_val[at_drop] = 1.0 - tot[x_row[at_drop]]
        return X.indptr, x_col, x_val
    # the dropped reach's entry, 1 minus the others, in its place in the row
    out_ptr = np.r_[0, np.cumsum(n_x + has_drop)]
    below = np.bincount(x_row[x_col < drop], minlength=nF)      # entries before it
    local = np.arange(x_row.size) - X.indptr[x_row]
    at = out_ptr[x_row] + local + (has_drop[x_row] & (local >= below[x_row]))
    out_col = np.empty(out_ptr[-1], dtype=np.intp)
    out_val = np.empty(out_ptr[-1])
    out_col[at], out_val[at] = x_col, x_val
    d = np.flatnonzero(has_drop)
    out_col[out_ptr[d] + below[d]], out_val[out_ptr[d] + below[d]] = drop, 1.0 - tot[d]
    return out_ptr, out_col, out_val


def _dropped_reach(r_row, r_col, nF, m):
    """The reach holding the most clusters of F (``r_row``, ``r_col``: the
    membership on F), and which rows of F it holds."""
    drop = int(np.argmax(np.bincount(r_col, minlength=m)))
    has_drop = np.zeros(nF, dtype=bool)
    has_drop[r_row[r_col == drop]] = True
    return drop, has_drop


def _rows_of(A, which, *, rows=False):
    """The entries of the rows ``which`` (sorted, distinct) of the CSR ``A``,
    rows in order, each row's entries in A's order: ``(col, value, count)``
    arrays (``count`` the entries of each row); with ``rows=True`` ``(row,
    col)``, ``row`` the position in ``which``."""
    which = np.asarray(which)
    if which.size and int(which[-1]) - int(which[0]) + 1 == which.size:
        # a run of consecutive rows: their entries lie together
        lo, hi = A.indptr[which[0]], A.indptr[which[-1] + 1]
        cnt = np.diff(A.indptr[which[0]:which[-1] + 2])
        col, val = A.indices[lo:hi], A.data[lo:hi]
    else:
        lo = A.indptr[which]
        cnt = A.indptr[which + 1] - lo
        at = ranges(lo, cnt)
        col, val = A.indices[at], A.data[at]
    if rows:
        return np.repeat(np.arange(which.size), cnt), col
    return col, val, cnt


def _cluster_weights(net, progress=True):
    """``U-bar`` as a dense read-only (N, m) array (small networks)."""
    Ub = _weights(net, progress).toarray()
    Ub.setflags(write=False)
    return Ub


#: Source components of G up to this size get their left null vectors by
#: one batched dense solve per size; larger ones one by one.
_BATCH_SOURCE = 32


def _left_null_vector(Ls, progress=True):
    """nu with nu^T Ls = 0, sum(nu) = 1, for an irreducible Laplacian block.

    ``Ls`` is a singular irreducible M-matrix, so its leading principal
    block is a nonsingular M-matrix and ``nu > 0``: fix ``nu[-1] = 1``,
    solve ``Ls[:-1, :-1]^T nu[:-1] = -Ls[-1, :-1]^T`` (through its
    block-triangular form, :func:`gcons_control.graph._msolve.msolve`),
    normalise.
    """
    s = Ls.shape[0]
    if s == 1:
        return np.ones(1)
    LT = sp.csr_array(sp.csr_array(Ls).T)
    head_rows = sp.csr_array(LT[:s - 1])
    A = sp.csr_array(head_rows[:, :s - 1])
    rhs = -head_rows[:, [s - 1]].toarray().ravel()
    head = msolve(A, rhs, what="Theorem 3 left null vector of a source component",
                  progress=progress)
    nu = np.r_[head, 1.0]
    return nu / nu.sum()


def _batched_null_vectors(Ls):
    """:func:`_left_null_vector` of a stack ``Ls`` (k, s, s) of small blocks by
    one batched dense solve, each block's backward error checked."""
    k, s, _ = Ls.shape
    if s == 1:
        return np.ones((k, 1))
    A = np.transpose(Ls[:, :s - 1, :s - 1], (0, 2, 1))
    b = -Ls[:, s - 1, :s - 1]
    head = np.linalg.solve(A, b[..., None])[..., 0]
    res = np.abs(b - np.einsum("kij,kj->ki", A, head)).max(axis=1)
    den = (np.abs(A).sum(axis=2).max(axis=1) * np.abs(head).max(axis=1)
           + np.abs(b).max(axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(res == 0, 0.0, res / den)
    if not np.all(eta <= SOLVE_RTOL):
        worst = float(np.nanmax(np.where(np.isfinite(eta), eta, np.inf)))
        err = ConvergenceError(
            "Theorem 3 left null vector of a source component: the direct solve of a "
            f"block of {s - 1} rows has backward error {worst:.3g} > SOLVE_RTOL = "
            f"{SOLVE_RTOL:g}")
        err.block_size, err.residual = s - 1, worst
        raise err
    nu = np.concatenate([head, np.ones((k, 1))], axis=1)
    return nu / nu.sum(axis=1, keepdims=True)


def _weights(net, progress):
    check_progress(progress)
    return _memo.get(net, "cluster_weights", lambda: _sparse_cluster_weights(net, progress))


def _sparse_factors(net, progress):
    Ub = _weights(net, progress)
    r = reaches(net)
    n, m = net.n_agents, r.n_reaches
    n_comp, comp, is_src = topology.condensation(net)
    U = sp.csr_array(Ub[net.labels])
    # nu_p lives on the unique source component of G inside block p
    sources = np.flatnonzero(is_src)
    block = r.cluster_blocks[net.labels[first_node_of(comp, sources)]]
    by_comp = stable_order(comp)
    size = np.bincount(comp, minlength=n_comp)
    bounds = np.r_[0, np.cumsum(size)]
    pos = np.empty(n, dtype=np.intp)
    pos[by_comp] = np.arange(n) - bounds[comp[by_comp]]
    L = net.csr.laplacian
    rows, cols, vals = [], [], []
    small = sources[size[sources] <= _BATCH_SOURCE]
    if small.size:
        # the entries of L inside the small source components (a source hears
        # only itself), gathered into one dense stack per component size
        Lc = sp.coo_array(L)
        keep = (comp[Lc.row] == comp[Lc.col]) & is_src[comp[Lc.row]] \
            & (size[comp[Lc.row]] <= _BATCH_SOURCE)
        er, ec, ev = Lc.row[keep], Lc.col[keep], Lc.data[keep]
        for s in unique_ints(size[small]).tolist():
            grp = small[size[small] == s]
            slot = np.full(n_comp, -1, dtype=np.intp)
            slot[grp] = np.arange(grp.size)
            stack = np.zeros((grp.size, s, s))
            sel = slot[comp[er]] >= 0
            np.add.at(stack, (slot[comp[er[sel]]], pos[er[sel]], pos[ec[sel]]), ev[sel])
            nu = _batched_null_vectors(stack)
            nodes = by_comp[bounds[grp][:, None] + np.arange(s)]
            rows.append(nodes.ravel())
            cols.append(np.repeat(block[np.searchsorted(sources, grp)], s))
            vals.append(nu.ravel())
    for sc in sources[size[sources] > _BATCH_SOURCE].tolist():
        S = by_comp[bounds[sc]:bounds[sc + 1]]
        nu = _left_null_vector(sp.csr_array(L[S][:, S]), progress)
        rows.append(S)
        cols.append(np.full(S.size, block[np.searchsorted(sources, sc)]))
        vals.append(nu)
    def cat(x, t):
        return np.concatenate(x) if x else np.zeros(0, t)

    V = sp.csr_array((cat(vals, float), (cat(rows, np.intp), cat(cols, np.intp))),
                     shape=(n, m))
    V.sort_indices()
    return read_only(U), read_only(V)  # memoized per network


@honours_progress
def final_state_factors(net, *, sparse=False, dense_limit=None, progress=True):
    r"""Factors ``(U, V)`` of Theorem 3's final-state matrix, ``Pi = U @ V.T``.

    Column p of ``V`` is ``nu_p`` (the left zero-eigenvector of the block
    ``L_p`` of eq. (20), ``nu_p^T 1 = 1``; it vanishes off the root strong
    component of G inside the block); column p of ``U`` is ``mu_p = 1`` on
    the block's nodes and ``-L_F^{-1} L_{F,p} 1`` on the common part ``F``
    (eq. (24b)), computed at the cluster level.  Row l of ``U`` is nonzero
    only on the reaches that hold agent l's cluster, so the sparse form
    needs memory O(nnz) (one entry per agent of a root cluster, one per
    reach upstream of a common cluster's agent), the dense form O(L m) for
    m reaches; read-only arrays either way.

    Both solves are with nonsingular M-matrices, through their
    block-triangular form (strong components in topological order), each
    block solved only for the reaches that reach it: small blocks directly,
    large strongly connected ones by BiCGSTAB with a Jacobi (then GMRES
    with an incomplete-LU) preconditioner, every block's backward error
    checked against ``SOLVE_RTOL = 1e-12``.

    Parameters
    ----------
    net : ClusteredNetwork
    sparse : bool
        Return ``scipy.sparse.csr_array`` factors (any number of reaches);
        default False: dense ndarrays, within ``dense_limit``.
    dense_limit : int, optional
        The dense factors may hold at most ``dense_limit**2`` entries
        (default :data:`gcons_control._tolerances.DENSE_LIMIT`).
    progress : bool
        Show a progress bar on long solves (default True).

    Returns
    -------
    U, V : (L, m) ndarray, or csr_array with ``sparse=True``

    Raises
    ------
    NotEquitableError, NotConsensusableError
    DenseTooLargeError
        Dense factors above ``dense_limit`` (use ``sparse=True``).
    ConvergenceError
        A block's iterative solve misses its backward-error target.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> U, V = final_state_factors(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
    >>> U.ravel(), V.ravel()
    (array([1., 1., 1., 1.]), array([0.5, 0.5, 0. , 0. ]))
    >>> U, V = final_state_factors(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"), sparse=True)
    >>> U.nnz, V.nnz
    (4, 2)

    See Also
    --------
    final_state_matrix, final_state_groups
    """
    check_progress(progress)
    sparse = check_bool(sparse, "sparse")
    factors = _memo.get(net, "factors", lambda: _sparse_factors(net, progress))
    if sparse:
        return factors
    check_dense_size(net.n_agents, m=factors[0].shape[1], what="final_state_factors()",
                     alternative="final_state_factors(net, sparse=True)",
                     dense_limit=dense_limit)
    U, V = (f.toarray() for f in factors)
    U.setflags(write=False)
    V.setflags(write=False)
    return U, V


@honours_progress
def final_state_groups(net, *, group_tol=None, outputs="tuples", progress=True):
    """Clusters that share a final consensus state under Theorem 3.

    Two nodes end at the same state for every ``x(0)`` iff their rows of
    ``Pi`` coincide, iff their rows of ``U`` do (the ``nu_p`` have disjoint
    supports).  The clusters' rows (``U-bar``, entries in [0, 1], sparse:
    nonzero on the reaches that hold the cluster) are grouped by single
    linkage (:func:`gcons_control._grouping.group_close`, on the sparse rows)
    within ``group_tol`` times the largest entry (default ``1e-9``).

    Parameters
    ----------
    net : ClusteredNetwork
    group_tol : float, optional
    outputs : {"tuples", "arrays"}
        ``"tuples"`` (default): a tuple of groups; ``"arrays"``: the same
        groups as two int arrays ``(flat, offsets)``, group g being
        ``flat[offsets[g]:offsets[g + 1]]`` (no Python object per group,
        for networks of very many clusters).
    progress : bool
        Show a progress bar on long solves (default True).

    Returns
    -------
    tuple of tuple of int
        Groups of cluster indices, each sorted, ordered by first cluster;
        ``(flat, offsets)`` arrays with ``outputs="arrays"``.

    Raises
    ------
    NotEquitableError, NotConsensusableError

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.zeros((6, 6))
    >>> W[0, 1] = W[1, 0] = W[2, 3] = W[3, 2] = W[4, 5] = W[5, 4] = 1
    >>> W[4, 0] = W[5, 1] = W[4, 2] = W[5, 3] = .5
    >>> final_state_groups(ClusteredNetwork(W, [[0, 1], [2, 3], [4, 5]], convention="in"))
    ((0,), (1,), (2,))
    """
    group_tol = check_tol(group_tol, "group_tol", ROW_RTOL)
    check_choice(outputs, "outputs", ("tuples", "arrays"))
    sets = _group_sets(net, group_tol, progress)
    if outputs == "arrays":
        return sets

    def build():
        with gc_paused():
            return tuples_from_sets(*sets)
    return _memo.get(net, ("groups", group_tol), build)


def _group_sets(net, group_tol, progress):
    """The groups of :func:`final_state_groups` as arrays ``(flat, offsets)``
    (:func:`gcons_control._grouping.sets_from_labels`)."""
    XF = _common_rows(net, progress)

    def build():
        r = reaches(net)
        # the largest weight: 1 on the exclusive parts (every root's), or on F
        top = 1.0 if net.n_clusters else 0.0
        if XF is not None:
            top = max(top, float(np.abs(XF.data).max(initial=0.0)))
        lab = _group_labels(XF, r.cluster_blocks, r.n_reaches, group_tol * top,
                            lambda: _weights(net, progress))
        return tuple(read_only(a) for a in sets_from_labels(lab))
    return _memo.get(net, ("group sets", group_tol), build)


def _group_labels(XF, blk, m, atol, weights):
    """Single-linkage labels of the rows of ``U-bar`` within ``atol`` in the
    inf-norm (:func:`gcons_control._grouping.close_labels`'s rule); ``XF``:
    its rows on F (None if F is empty), ``blk`` the cluster blocks (the reach
    of an exclusive cluster, m on F), ``weights()`` gives ``U-bar``.

    The row of a cluster in one reach only is exactly ``e_p``; for ``atol < 1/2`` two such rows are linked iff they share p, and
    a row ``x`` of the common part is within ``atol`` of ``e_p`` only for p
    its largest entry, at distance ``max(|1 - x_p|, max_{q != p} |x_q|)``.
    So only the common part's rows go through ``close_labels``; each
    exclusive part is one label, joined to the common rows near its ``e_p``.
    """
    if not atol < 0.5:
        return close_labels(weights(), atol)
    lab = np.array(blk, dtype=np.intp)                # label p for the clusters of V_p
    if XF is None:
        return lab
    ex = lab < m
    F = np.flatnonzero(~ex)
    X = XF
    labF = close_labels(X, atol)
    if not X.data.max(initial=-np.inf) >= 1.0 - atol:
        # no common row within atol of any e_p (that needs x_p >= 1 - atol)
        lab[F] = m + labF
        return lab
    # the common rows near some e_p: distance to e_p for p at the row's first
    # largest entry
    has = np.flatnonzero(np.diff(X.indptr))
    row = np.repeat(np.arange(F.size), np.diff(X.indptr))
    top = np.full(F.size, -np.inf)
    top[has] = np.maximum.reduceat(X.data, X.indptr[has])
    at = np.flatnonzero(X.data == top[row])
    at = at[np.r_[True, row[at][1:] != row[at][:-1]]]    # each row's first maximum
    diff = np.abs(X.data)
    diff[at] = np.abs(1.0 - X.data[at])
    dist = np.full(F.size, np.inf)
    dist[has] = np.maximum.reduceat(diff, X.indptr[has])
    near = np.flatnonzero(dist <= atol)
    near_p = np.empty(F.size, dtype=np.intp)
    near_p[row[at]] = X.indices[at]
    # components of the exclusive labels 0..m-1 and the common rows' m + labF
    pairs = np.column_stack([np.r_[m + labF, m + labF[near]],
                             np.r_[m + labF, near_p[near]]])
    comp = linked_labels(m + int(labF.max(initial=-1)) + 1, pairs)
    lab[ex] = comp[lab[ex]]
    lab[F] = comp[m + labF]
    return lab


@honours_progress
def final_state_matrix(net, *, dense_limit=None, progress=True):
    r"""Theorem 3's ``Pi``: ``x(t) -> (Pi (x) e^{At}) x(0)``, eq. (24).

    In the user's node order; ``Pi`` is idempotent, ``L @ Pi == 0`` and its
    rows sum to one; for single integrators it is ``lim_{t->inf}
    expm(-L t)``.  Dense ``(L, L)``, formed from the sparse factors; use
    :func:`final_state_factors` (``sparse=True``) for large networks.

    Parameters
    ----------
    net : ClusteredNetwork
    dense_limit : int, optional
    progress : bool
        Show a progress bar on long solves (default True).

    Returns
    -------
    (L, L) ndarray

    Raises
    ------
    NotEquitableError, NotConsensusableError, DenseTooLargeError

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> final_state_matrix(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
    array([[0.5, 0.5, 0. , 0. ],
           [0.5, 0.5, 0. , 0. ],
           [0.5, 0.5, 0. , 0. ],
           [0.5, 0.5, 0. , 0. ]])
    """
    check_network(net, equitable=False)
    check_dense_size(net.n_agents, what="final_state_matrix()",
                     alternative="net.final_state_factors()", dense_limit=dense_limit)
    U, V = final_state_factors(net, sparse=True, progress=progress)
    return sp.csr_array(U @ V.T).toarray()
