"""Assumption 1 (external equitable partitions) and the coarsest refinement.

Assumption 1 [3]_ asks that every agent of cluster ``C_i`` receive the same total
in-weight ``w(l, C_j) = sum_{k in C_j} w_lk`` from every *other* cluster
``C_j``: the clustering is an *external equitable partition* (EEP) [1]_
[2]_.  For each pair ``(i, j)`` the in-weights of the nodes of ``C_i`` are
equal when their spread is at most ``eep_tol`` times the largest of them
(:func:`gcons_control._grouping.spread_exceeds`), so heavy edges elsewhere
neither mask nor create a violation and scaling the weights changes no
decision.  The refinement is a Hopcroft-style colour refinement
(``docs/architecture.md``, *Algorithms*); as "within the tolerance" is not
transitive, in-weights spaced at the ``eep_tol`` level can leave a result
that fails the per-pair check, which a warning says.

References
----------
.. [1] N. O'Clery, Y. Yuan, G.-B. Stan and M. Barahona, "Observability and
   coarse graining of consensus dynamics through the external equitable
   partition", Phys. Rev. E 88, 042805 (2013).
.. [2] M. T. Schaub, N. O'Clery, Y. N. Billeh, J.-C. Delvenne, R. Lambiotte
   and M. Barahona, "Graph partitions and cluster synchronization in
   networks of oscillators", Chaos 26, 094821 (2016).
.. [3] Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
   Nonnegative Directed Graphs".
"""


import numpy as np
import scipy.sparse as sp

from .._clusters import parse_clusters
from .._components import run_extremes
from .._grouping import groups_from_labels, split_sorted_runs, spread_exceeds
from .._memo import NetworkMemo
from .._tolerances import EEP_RTOL
from .._validation import as_adjacency, check_tol
from ..exceptions import (ClusteringError, EdgeDirectionWarning, GconsWarning, NotEquitableError,
                          warn)

__all__ = ["is_equitable", "check_equitable", "coarsest_equitable_refinement"]

# Splitmix64 constants (hashing of signature codes, see _group_code_sets).
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)

_MAX_MESSAGE_PAIRS = 20
_MAX_MESSAGE_NODES = 12


def indicator(labels, n_clusters):
    """``H[l, i] = 1`` iff node l is in cluster i, ``(L, N)`` ``csr_array``."""
    n = labels.size
    return sp.csr_array((np.ones(n), (np.arange(n), labels)), shape=(n, n_clusters))


def cluster_in_weights(W, labels, n_clusters, *, sorted_labels=False, run_length=0):
    """``M[l, j] = sum_{k in C_j} w_lk`` as a canonical ``csr_array``, sharing
    ``W``'s values and row pointers when no two columns of a row are in one
    cluster (``sorted_labels``: the labels are known to be nondecreasing;
    ``run_length`` c: known to be ``arange(L) // c``, clusters of c nodes in
    node order)."""
    # no product: row l of W with each column k relabelled to its cluster,
    # the entries of one (l, j) summed (a per-row sort, O(E log d) for rows
    # of d entries; none for nondecreasing labels), on copies of W's buffers
    if not isinstance(W, sp.csr_array):
        W = sp.csr_array(W)
    if not W.has_canonical_format:
        W = W.copy()
        W.sum_duplicates()
    c = int(run_length)
    if c:
        # node k in cluster k // c: a division streams where a gather jumps
        idx = W.indices
        if c & (c - 1) == 0:
            cols = np.right_shift(idx, idx.dtype.type(c.bit_length() - 1))
        else:
            cols = np.floor_divide(idx, idx.dtype.type(c))
        sorted_labels = True
    else:
        cols = np.asarray(labels).astype(W.indices.dtype, copy=False)[W.indices]
    shape = (W.shape[0], int(n_clusters))
    M = sp.csr_array((W.data, cols, W.indptr), shape=shape)
    if sorted_labels:
        M.has_sorted_indices = True      # (what the check would find: no sort)
    if M.has_canonical_format and M.data.dtype == float and M.data.all():
        return M
    M = sp.csr_array((W.data.astype(float, copy=True), cols, W.indptr.copy()), shape=shape)
    if sorted_labels:
        M.has_sorted_indices = True
    M.sum_duplicates()
    if M.nnz and not M.data.all():
        M.eliminate_zeros()
    return M


_memo = NetworkMemo()


def is_identity(order):
    """Whether the permutation ``order`` is ``0..L-1`` (nodes already cluster by cluster)."""
    return bool(np.all(order == np.arange(order.size)))


# Assumption 1: the per-pair check
def pair_in_weights(M, labels, order, sizes, *, overwrite=False, in_order=None):
    """``(i, j, vmin, vmax, vsum)`` of each pair ``(i, j != i)`` with an edge, ordered by ``(i, j)``.

    A node of ``C_i`` without an entry in column ``j`` counts 0 for the
    smallest; ``overwrite`` lets ``M``'s buffers (writeable ones, which may
    be those of the adjacency it came from) be reordered in place;
    ``in_order``: whether ``order`` is ``0..L-1`` (:func:`is_identity`), if known.
    """
    # the rows of one cluster, in cluster order, read as one row of an
    # (N, N) matrix and its entries sorted by column (a sort per cluster, of
    # that cluster's entries only): every pair is a contiguous run
    N = sizes.size
    if in_order is None:
        in_order = is_identity(order)
    Mr = M if in_order else M[order]
    ptr = Mr.indptr[np.r_[0, np.cumsum(sizes.astype(np.intp))]]
    # (M[order]: fresh buffers; M's may be W's, read-only)
    own = not in_order or (overwrite and M.data.flags.writeable and M.indices.flags.writeable)
    K = sp.csr_array((Mr.data if own else Mr.data.copy(),
                      Mr.indices if own else Mr.indices.copy(), ptr), shape=(N, N))
    K.has_sorted_indices = False
    K.sort_indices()
    gi = np.repeat(np.arange(N, dtype=K.indices.dtype), np.diff(K.indptr))
    ext = np.flatnonzero(K.indices != gi)          # entries (i, i): not a pair
    if ext.size == 0:
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty, np.zeros(0), np.zeros(0), np.zeros(0)
    val, gi, gj = np.take(K.data, ext), np.take(gi, ext), np.take(K.indices, ext)
    # a run starts where the cluster or the column changes
    new = np.empty(val.size, dtype=bool)
    new[0] = True
    np.not_equal(gj[1:], gj[:-1], out=new[1:])
    new[1:] |= gi[1:] != gi[:-1]
    starts = np.flatnonzero(new)
    count = np.diff(starts, append=val.size)
    vmin, vmax, vsum = run_extremes(val, starts, sums=True)
    gi, gj = np.take(gi, starts).astype(np.intp), np.take(gj, starts).astype(np.intp)
    return gi, gj, np.where(count < np.take(sizes, gi), 0.0, vmin), vmax, vsum


def _violations(net, M=None):
    """``(i, j, vmin, vmax)`` of the pairs violating Assumption 1 (``M`` default ``net``'s)."""
    pairs = (net.csr.pair_in_weights if M is None else
             pair_in_weights(M, net.labels, net.cluster_order, net.cluster_sizes))
    gi, gj, vmin, vmax = pairs[:4]
    bad = np.flatnonzero(spread_exceeds(vmin, vmax, net.eep_tol))     # by (i, j)
    return gi[bad], gj[bad], vmin[bad], vmax[bad]


def _transpose_is_equitable(net):
    """Whether the clustering would satisfy Assumption 1 for ``W^T`` (networkx's convention)."""
    M = cluster_in_weights(sp.csr_array(net.csr.adjacency.T), net.labels, net.n_clusters)
    return _violations(net, M)[0].size == 0


def transpose_ambiguity(net):
    """Pairs whose quotient weight changes under transposition when ``W`` and ``W^T`` both pass Assumption 1."""
    A = net.csr.adjacency
    if A.shape[0] == 0 or abs(A - A.T).max() == 0 or not is_equitable(net):
        return []
    MT = cluster_in_weights(sp.csr_array(A.T), net.labels, net.n_clusters)
    if _violations(net, MT)[0].size:
        return []
    H = net.csr.indicator
    sizes = net.cluster_sizes.astype(float)
    a = (sp.csr_array(H.T) @ net.csr.cluster_in_weights).toarray() / sizes[:, None]
    b = (sp.csr_array(H.T) @ MT).toarray() / sizes[:, None]
    np.fill_diagonal(a, 0.0)
    np.fill_diagonal(b, 0.0)
    differ = spread_exceeds(np.minimum(a, b), np.maximum(a, b), net.eep_tol)
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(differ))]


def warn_if_direction_ambiguous(net):
    """EdgeDirectionWarning when :func:`transpose_ambiguity` finds pairs."""
    pairs = transpose_ambiguity(net)
    if pairs:
        names = net.cluster_names
        shown = ", ".join(f"({names[i]!r}, {names[j]!r})" for i, j in pairs[:6])
        warn(
            "adjacency is asymmetric and both it and its transpose satisfy Assumption "
            f"1, with different quotient weights alpha_ij for cluster pairs {shown}"
            f"{' ...' if len(pairs) > 6 else ''}: the two edge directions give different "
            "answers.  This package reads adjacency[l, k] as the edge k -> l (row l = "
            "agent l's in-weights); nx.to_numpy_array and scipy.sparse.csgraph put the "
            "edge k -> l at [k, l], the transpose.  Say which one the matrix uses: "
            "convention='in' (rows are in-weights) or convention='out' (networkx's), or "
            "build it with ClusteredNetwork.from_edges(sources, targets, weights, clusters)",
            EdgeDirectionWarning)


#: What :func:`check_equitable` (and ``analyze``) say when the transpose of
#: the adjacency matrix satisfies Assumption 1.
TRANSPOSE_HINT = (
    "the transpose of the adjacency matrix satisfies Assumption 1: it looks like "
    "networkx's convention (nx.to_numpy_array puts the edge k -> l at M[k, l]); this "
    "package reads adjacency[l, k] as the edge k -> l, so pass the transpose (or build "
    "the network with ClusteredNetwork.from_networkx)")


def is_equitable(net):
    """Whether the clustering of ``net`` satisfies Assumption 1 (the per-pair rule, ``net.eep_tol``).

    Parameters
    ----------
    net : ClusteredNetwork
        The network.

    Returns
    -------
    bool

    Examples
    --------
    >>> from gcons_control import ClusteredNetwork
    >>> from gcons_control.graph.equitable import is_equitable
    >>> W = [[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]]
    >>> is_equitable(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
    True

    See Also
    --------
    check_equitable, coarsest_equitable_refinement
    """
    return _memo.get(net, "violations", lambda: _violations(net))[0].size == 0


def check_equitable(net):
    """Raise :class:`~gcons_control.exceptions.NotEquitableError` unless Assumption 1 holds.

    The message and ``exc.violations`` name every offending pair, the nodes,
    their in-weights, the spread and its scale.

    Parameters
    ----------
    net : ClusteredNetwork
        The network.

    Raises
    ------
    NotEquitableError
        If Assumption 1 fails.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0], [1, 0, 0], [.5, 0, 0]])
    >>> try:
    ...     check_equitable(ClusteredNetwork(W, [[0], [1, 2]], convention="in"))
    ... except Exception as exc:
    ...     print(exc.violations[0]["in_weights"], exc.violations[0]["scale"])
    [1.0, 0.5] 1.0
    """
    gi, gj, vmin, vmax = _memo.get(net, "violations", lambda: _violations(net))
    if gi.size == 0:
        return
    # the in-weights of the offending pairs, in one pass over M
    M, N = net.csr.cluster_in_weights, net.n_clusters
    rows = np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
    key = net.labels[rows].astype(np.int64) * N + M.indices
    pair = {k: p for p, k in enumerate((gi.astype(np.int64) * N + gj).tolist())}
    hit = np.flatnonzero(np.isin(key, list(pair)))
    weights = [{} for _ in pair]
    for k, v, x in zip(key[hit].tolist(), rows[hit].tolist(), M.data[hit].tolist()):
        weights[pair[k]][v] = x
    nodes, names_c, tol = net.nodes, net.cluster_names, net.eep_tol
    violations, lines = [], []
    for shown, (i, j, lo, hi) in enumerate(zip(gi.tolist(), gj.tolist(), vmin.tolist(),
                                               vmax.tolist())):
        members = list(net.cluster_positions[i])
        w = [weights[shown].get(v, 0.0) for v in members]
        names = [nodes[v] for v in members]
        violations.append({"i": i, "j": j, "nodes": names, "in_weights": w,
                           "spread": hi - lo, "scale": hi})
        if shown < _MAX_MESSAGE_PAIRS:
            text = ", ".join(f"{nm}: {x:.6g}" for nm, x in
                             zip(names[:_MAX_MESSAGE_NODES], w[:_MAX_MESSAGE_NODES]))
            more = ", ..." if len(names) > _MAX_MESSAGE_NODES else ""
            lines.append(f"  (i={i}, j={j}): nodes of cluster {names_c[i]!r} receive "
                         f"from cluster {names_c[j]!r} {{{text}{more}}} (spread "
                         f"{hi - lo:.3g} > eep_tol x scale {hi:.3g})")
    if gi.size > _MAX_MESSAGE_PAIRS:
        lines.append(f"  ... and {gi.size - _MAX_MESSAGE_PAIRS} more pair(s) (see the "
                     f"exception's .violations)")
    hint = "\n" + TRANSPOSE_HINT if _transpose_is_equitable(net) else ""
    raise NotEquitableError(
        f"Assumption 1 fails for {gi.size} pair(s) of clusters (i, j) (the in-weights "
        f"of the nodes of C_i from C_j spread by more than eep_tol={tol:.3g} times "
        f"their scale, the largest of them):\n" + "\n".join(lines) + hint
        + "\ncoarsest_equitable_refinement(net) gives the coarsest equitable "
          "refinement of this clustering", violations=violations, tol=tol,
        transposed=bool(hint))


# the coarsest refinement
def coarsest_equitable_refinement(adjacency_or_net, partition=None, *, eep_tol=None):
    """Coarsest refinement of a clustering that satisfies Assumption 1.

    Unique, invariant under relabelling and under scaling of the weights; when
    a cluster splits, the in-weights between its pieces start to count.

    Parameters
    ----------
    adjacency_or_net : array_like or scipy.sparse matrix or ClusteredNetwork
        ``(L, L)`` nonnegative adjacency, ``adjacency[l, k]`` the weight of the
        edge ``k -> l`` (self-loops ignored), or a network (its clustering and
        ``eep_tol`` are then the defaults).
    partition : sequence of sequences, or sequence of labels
        The starting clustering, as ``clusters`` of ``ClusteredNetwork``.
    eep_tol : float, optional
        Relative tolerance of Assumption 1; ``0`` compares exactly.

    Returns
    -------
    clusters : tuple of tuple
        The refined clusters by node name (the form of ``net.clusters``).

    Raises
    ------
    DimensionError, ParameterError, ParameterTypeError
        A bad adjacency or ``eep_tol``, named in the message.
    ClusteringError
        ``partition`` is missing (for an adjacency) or not a partition.

    Warns
    -----
    GconsWarning
        In-weights grouped together by the tolerance violate the per-pair rule.

    Examples
    --------
    On the path ``0 -> 1 -> 2 -> 3`` separating the source forces every node apart:

    >>> import numpy as np
    >>> from gcons_control import coarsest_equitable_refinement
    >>> coarsest_equitable_refinement(np.diag(np.ones(3), -1), [0, 1, 1, 1])
    ((0,), (1,), (2,), (3,))

    See Also
    --------
    is_equitable, check_equitable
    """
    if hasattr(adjacency_or_net, "csr") and hasattr(adjacency_or_net, "eep_tol"):
        # a ClusteredNetwork (duck-typed: this module is beneath network.py)
        net = adjacency_or_net
        A, n = net.csr.adjacency, net.n_agents
        default_tol, nodes = net.eep_tol, net.nodes
    else:
        A, _ = as_adjacency(adjacency_or_net, self_loops="ignore")
        n, default_tol, nodes, net = A.shape[0], EEP_RTOL, None, None
    rtol = check_tol(eep_tol, "eep_tol", default_tol)
    if partition is None:
        if net is None:
            raise ClusteringError(
                "partition is required for an adjacency: the refinement starts from "
                "your clustering (the one-cluster partition is trivially an external "
                "equitable partition, so it would be returned unchanged)")
        labels = net.labels
    else:
        labels = parse_clusters(partition, n, nodes, name="partition")[0]
    refined = groups_from_labels(_refine(A, _canonical(labels), rtol))
    if nodes is not None and tuple(nodes) != tuple(range(n)):
        # a named network: the clusters in its names, as its constructor reads them
        refined = tuple(tuple(nodes[v] for v in c) for c in refined)
    return refined


# helpers
def _canonical(labels):
    """Labels renumbered ``0..m-1`` by first appearance in node order."""
    _, first, inv = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.empty(first.size, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(first.size, dtype=np.int64)
    return rank[inv.ravel()]


def _ranges(starts, lengths):
    """Concatenation of ``arange(s, s + l)`` over pairs ``(s, l)``, vectorised."""
    starts = np.asarray(starts, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.int64)
    keep = lengths > 0
    if not keep.all():
        starts = starts[keep]
        lengths = lengths[keep]
    if lengths.size == 0:
        return np.empty(0, dtype=np.int64)
    ends = np.cumsum(lengths)
    step = np.ones(int(ends[-1]), dtype=np.int64)
    step[0] = starts[0]
    step[ends[:-1]] = starts[1:] - starts[:-1] - lengths[:-1] + 1
    return np.cumsum(step)


def _mix64(x):
    """Splitmix64 finaliser on an int array (wrapping uint64 arithmetic)."""
    z = x.astype(np.uint64) + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


def _value_codes(rows, keys, vals, row_cls, rtol, n):
    """Tolerance grouping of summed in-weights per (cluster, splitter) segment, with a virtual 0.

    Returns the entries whose group is not the 0's and their globally unique
    group code.
    """
    m = rows.size
    seg = row_cls.astype(np.int64) * n + keys
    useg = np.sort(seg)
    useg = useg[np.r_[True, useg[1:] != useg[:-1]]]
    allseg = np.concatenate([seg, useg])
    allval = np.concatenate([vals, np.zeros(useg.size)])
    o = np.lexsort((allval, allseg))
    cut = split_sorted_runs(allseg[o], allval[o], rtol)
    gid = np.empty(o.size, dtype=np.int64)
    gid[o] = np.cumsum(cut) - 1
    zero = np.zeros(int(gid.max()) + 1, dtype=bool)
    zero[gid[m:]] = True
    codes = gid[:m]
    keep = ~zero[codes]
    return rows[keep], codes[keep]


def _group_code_sets(rows, codes, exact=False):
    """``(nodes, piece)``: nodes grouped by their set of codes (a verified 64-bit hash, else exact)."""
    dr = np.diff(rows)
    if np.all((dr > 0) | ((dr == 0) & (np.diff(codes) > 0))):
        r, cd = rows, codes              # already sorted by (row, code): the usual case
    else:
        o = np.lexsort((codes, rows))
        r, cd = rows[o], codes[o]
    m = r.size
    first = np.empty(m, dtype=bool)
    first[0] = True
    first[1:] = r[1:] != r[:-1]
    off = np.flatnonzero(first)
    nodes = r[off]
    cnt = np.diff(np.append(off, m))
    if not exact:
        nh = np.add.reduceat(_mix64(cd), off)
        so = np.lexsort((cnt, nh))
        nhs = nh[so]
        cnts = cnt[so]
        brk = np.empty(so.size, dtype=bool)
        brk[0] = True
        brk[1:] = (nhs[1:] != nhs[:-1]) | (cnts[1:] != cnts[:-1])
        gstart = np.flatnonzero(brk)
        gsize = np.diff(np.append(gstart, so.size))
        rep = np.repeat(so[gstart], gsize)
        a = _ranges(off[so], cnts)
        b = _ranges(off[rep], cnts)
        if np.array_equal(cd[a], cd[b]):
            piece = np.empty(so.size, dtype=np.int64)
            piece[so] = np.cumsum(brk) - 1
            return nodes, piece
    # exact: refine by count, then by the code at each position
    node_of = np.repeat(np.arange(nodes.size), cnt)
    local = np.arange(m) - np.repeat(off, cnt)
    grp = np.unique(cnt, return_inverse=True)[1].ravel().astype(np.int64)
    ngrp = int(grp.max()) + 1
    oj = np.argsort(local, kind="stable")
    bounds = np.searchsorted(local[oj], np.arange(int(cnt.max()) + 1))
    for j in range(int(cnt.max())):
        e = oj[bounds[j]:bounds[j + 1]]
        ns = node_of[e]
        inv = np.unique(np.column_stack((grp[ns], cd[e])), axis=0,
                        return_inverse=True)[1].ravel()
        grp[ns] = ngrp + inv
        ngrp += int(inv.max()) + 1
    return nodes, np.unique(grp, return_inverse=True)[1].ravel()


def _aggregate(rows, keys, vals, n):
    """Sum ``vals`` over equal (row, key) pairs."""
    comb = rows * n + keys
    o = np.argsort(comb)
    comb = comb[o]
    brk = np.empty(comb.size, dtype=bool)
    brk[0] = True
    brk[1:] = comb[1:] != comb[:-1]
    starts = np.flatnonzero(brk)
    sums = np.add.reduceat(vals[o], starts)
    u = comb[starts]
    return u // n, u % n, sums


class _Blocks:
    """Partition-refinement structure: clusters as contiguous blocks of ``order``."""

    def __init__(self, labels):
        n = labels.size
        m = int(labels.max()) + 1
        self.n = n
        self.labels = labels.copy()
        self.size = np.zeros(n, dtype=np.int64)
        self.size[:m] = np.bincount(labels, minlength=m)
        self.start = np.zeros(n, dtype=np.int64)
        self.start[1:m] = np.cumsum(self.size[:m - 1])
        self.order = np.argsort(labels, kind="stable").astype(np.int64)
        self.pos = np.empty(n, dtype=np.int64)
        self.pos[self.order] = np.arange(n, dtype=np.int64)
        self.ncls = m
        self.flag = np.zeros(n, dtype=bool)

    def members(self, cls_ids):
        return self.order[_ranges(self.start[cls_ids], self.size[cls_ids])]

    def split(self, tn, piece):
        """Move every node ``tn[i]`` to the cluster ``(its cluster, piece[i])``; returns the new splitters."""
        cl = self.labels[tn]
        o = np.lexsort((tn, piece, cl))
        tn, cl, piece = tn[o], cl[o], piece[o]
        while True:  # a second pass only after dropping the unsplit clusters
            t = tn.size
            newc = np.empty(t, dtype=bool)
            newc[0] = True
            newc[1:] = cl[1:] != cl[:-1]
            newp = newc.copy()
            newp[1:] |= piece[1:] != piece[:-1]
            cstart = np.flatnonzero(newc)
            ucl = cl[cstart]
            tcount = np.diff(np.append(cstart, t))
            pstart = np.flatnonzero(newp)
            psz = np.diff(np.append(pstart, t))
            pcls = np.cumsum(newc)[pstart] - 1          # index into ucl
            npc = np.bincount(pcls, minlength=ucl.size)
            rem = self.size[ucl] - tcount
            split = (rem > 0) | (npc > 1)
            if split.all():
                break
            keep = np.repeat(split, tcount)
            tn, cl, piece = tn[keep], cl[keep], piece[keep]
            if tn.size == 0:
                return np.empty(0, dtype=np.int64)

        # move the touched nodes of every split cluster to the end of its block
        rs = self.start[ucl] + rem
        region = _ranges(rs, tcount)
        self.flag[tn] = True
        inreg = self.order[region]
        untouched = inreg[~self.flag[inreg]]
        tpos = self.pos[tn]
        holes = tpos[tpos < np.repeat(rs, tcount)]
        self.order[holes] = untouched
        self.pos[untouched] = holes
        self.order[region] = tn
        self.pos[tn] = region
        self.flag[tn] = False

        # ids: the untouched remainder keeps the old id, else the first piece
        firstp = newc[pstart]
        keepid = firstp & (rem[pcls] == 0)
        pid = np.empty(pstart.size, dtype=np.int64)
        pid[keepid] = ucl[pcls[keepid]]
        nnew = int((~keepid).sum())
        pid[~keepid] = self.ncls + np.arange(nnew, dtype=np.int64)
        self.ncls += nnew
        self.start[pid] = region[pstart]
        self.size[pid] = psz
        hasrem = rem > 0
        self.size[ucl[hasrem]] = rem[hasrem]
        self.labels[tn] = np.repeat(pid, psz)

        # splitters: every piece except one largest (the remainder on ties)
        maxp = np.maximum.reduceat(psz, np.flatnonzero(firstp))
        rem_largest = rem >= maxp
        cand = np.flatnonzero((psz == maxp[pcls]) & ~rem_largest[pcls])
        skip = np.zeros(pstart.size, dtype=bool)
        skip[cand[np.unique(pcls[cand], return_index=True)[1]]] = True
        return np.concatenate([pid[~skip], ucl[hasrem & ~rem_largest]])

#: Rounds whose splitters hold at most this many nodes (and touch at most
#: 16 times as many edges) run in plain Python (see _small_round).
_SMALL_ROUND = 16


def _small_round(blocks, work, W, WT, rtol):
    """One refinement round in plain Python for a few splitter nodes (None if too many edges)."""
    lab, order, pos = blocks.labels, blocks.order, blocks.pos
    start, size = blocks.start, blocks.size
    src = []
    for c in np.asarray(work).tolist():
        s0 = int(start[c])
        src.extend((k, c) for k in order[s0:s0 + int(size[c])].tolist())
    if sum(int(WT.indptr[k + 1] - WT.indptr[k] + W.indptr[k + 1] - W.indptr[k])
           for k, _ in src) > 16 * _SMALL_ROUND:
        return None
    sums = {}
    for k, c in src:
        a, b = int(WT.indptr[k]), int(WT.indptr[k + 1])     # edges k -> v
        for v, x in zip(WT.indices[a:b].tolist(), WT.data[a:b].tolist()):
            if lab[v] != c:                                 # w(v, S), v outside S
                sums[v, c] = sums.get((v, c), 0.0) + x
        a, b = int(W.indptr[k]), int(W.indptr[k + 1])       # edges u -> k
        for u, x in zip(W.indices[a:b].tolist(), W.data[a:b].tolist()):
            if lab[u] != c:                                 # w(k, V \ S), k in S
                sums[k, c] = sums.get((k, c), 0.0) + x
    # a singleton cluster cannot split
    sums = {vc: x for vc, x in sums.items() if size[lab[vc[0]]] > 1}
    # tolerance grouping per (cluster of node, splitter), with a virtual 0
    segs = {}
    for (v, c), x in sums.items():
        segs.setdefault((int(lab[v]), c), []).append((x, v))
    sig = {}
    for seg, lst in segs.items():
        lst.append((0.0, -1))
        lst.sort()
        groups, cur, prev = [], [], None
        for x, v in lst:
            if prev is not None and spread_exceeds(prev, x, rtol):
                groups.append(cur)
                cur = []
            cur.append(v)
            prev = x
        groups.append(cur)
        for g, members in enumerate(groups):
            if -1 in members:
                continue
            for v in members:
                sig.setdefault(v, []).append((seg, g))
    if not sig:
        return []
    pieces = {}
    for v, codes in sig.items():
        pieces.setdefault(tuple(sorted(codes)), []).append(v)
    by_cls = {}
    for key in sorted(pieces):
        nodes = sorted(pieces[key])
        by_cls.setdefault(int(lab[nodes[0]]), []).append(nodes)
    nxt = []
    for c, plist in sorted(by_cls.items()):
        s0, sz = int(start[c]), int(size[c])
        t = sum(len(p) for p in plist)
        rem = sz - t
        if rem == 0 and len(plist) == 1:
            continue
        touched = {v for p in plist for v in p}
        rs = s0 + rem
        untouched = [v for v in order[rs:s0 + sz].tolist() if v not in touched]
        holes = [int(pos[v]) for v in touched if pos[v] < rs]
        for h, v in zip(holes, untouched):
            order[h] = v
            pos[v] = h
        ids, p0 = [], rs
        for i, p in enumerate(plist):
            if i == 0 and rem == 0:
                cid = c
            else:
                cid = blocks.ncls
                blocks.ncls += 1
            for j, v in enumerate(p):
                order[p0 + j] = v
                pos[v] = p0 + j
                lab[v] = cid
            start[cid] = p0
            size[cid] = len(p)
            p0 += len(p)
            ids.append(cid)
        sizes = [len(p) for p in plist]
        if rem > 0:
            size[c] = rem
            if rem >= max(sizes):
                nxt.extend(ids)
                continue
            nxt.append(c)
        skip = sizes.index(max(sizes))
        nxt.extend(cid for i, cid in enumerate(ids) if i != skip)
    return nxt


def _crossing(M, nodes, key, labels, *, outgoing):
    """``(row, key, weight)`` of the edges of ``nodes`` that cross their splitter's boundary."""
    cnt = M.indptr[nodes + 1] - M.indptr[nodes]
    e = _ranges(M.indptr[nodes], cnt)
    other = M.indices[e].astype(np.int64)
    k = np.repeat(key, cnt)
    cross = labels[other] != k
    rows = other if outgoing else np.repeat(nodes, cnt)
    return rows[cross], k[cross], M.data[e][cross]


def _hopcroft(W, labels, rtol):
    """Coarsest equitable refinement of ``labels`` for the in-adjacency ``W``."""
    n = W.shape[0]
    WT = sp.csr_array(W.T)
    blocks = _Blocks(labels)
    sizes = blocks.size[:blocks.ncls]
    # the whole node set is a valid splitter for free (rows of L sum to 0),
    # so every initial cluster but one largest has to be processed
    work = np.delete(np.arange(blocks.ncls, dtype=np.int64), int(np.argmax(sizes)))
    while len(work):
        if len(work) <= _SMALL_ROUND and int(blocks.size[work].sum()) <= _SMALL_ROUND:
            # chains and other long tails: many tiny rounds, plain Python is
            # ~10x cheaper per round than the vectorised path
            small = _small_round(blocks, work, W, WT, rtol)
            if small is not None:
                work = small
                continue
        work = np.asarray(work, dtype=np.int64)
        src = blocks.members(work)
        key = np.repeat(work, blocks.size[work])
        out = _crossing(WT, src, key, blocks.labels, outgoing=True)    # w(v, S)
        inn = _crossing(W, src, key, blocks.labels, outgoing=False)    # w(v, V \ S)
        rows, keys, vals = (np.concatenate([a, b]) for a, b in zip(out, inn))
        if rows.size == 0:
            break
        rows, keys, vals = _aggregate(rows, keys, vals, n)
        rcls = blocks.labels[rows]
        big = blocks.size[rcls] > 1              # a singleton cluster cannot split
        if not big.all():
            rows, keys, vals, rcls = rows[big], keys[big], vals[big], rcls[big]
            if rows.size == 0:
                break
        rows, codes = _value_codes(rows, keys, vals, rcls, rtol, n)
        if rows.size == 0:
            break
        tn, piece = _group_code_sets(rows, codes)
        work = blocks.split(tn, piece)
    return blocks.labels


def _direct_round(W, labels, rtol):
    """One colour-refinement round on Assumption 1 itself; canonical labels."""
    M = cluster_in_weights(W, labels, int(labels.max()) + 1)
    rows = np.repeat(np.arange(W.shape[0], dtype=np.int64), np.diff(M.indptr))
    ext = M.indices != labels[rows]
    rows, keys, vals = rows[ext], M.indices[ext].astype(np.int64), M.data[ext]
    if rows.size == 0:
        return labels
    rows, codes = _value_codes(rows, keys, vals, labels[rows], rtol, W.shape[0])
    if rows.size == 0:
        return labels
    tn, piece = _group_code_sets(rows, codes)
    sub = np.zeros(labels.size, dtype=np.int64)
    sub[tn] = piece + 1
    return _canonical(labels * (int(sub.max()) + 1) + sub)


def _worst_relative_spread(W, labels, rtol):
    """Largest relative spread of a pair violating the per-pair rule (0 if none)."""
    sizes = np.bincount(labels)
    gi, gj, vmin, vmax = pair_in_weights(cluster_in_weights(W, labels, sizes.size),
                                         labels, np.argsort(labels, kind="stable"), sizes)[:4]
    bad = spread_exceeds(vmin, vmax, rtol)
    return float(((vmax[bad] - vmin[bad]) / vmax[bad]).max()) if bad.any() else 0.0


def _refine(W, labels, rtol):
    """Canonical labels of the coarsest EEP refining canonical ``labels``."""
    if W.nnz == 0:
        return labels.copy()
    lab = _canonical(_hopcroft(W, labels, rtol))
    while True:  # safety net for the tolerance arithmetic; normally one pass
        new = _direct_round(W, lab, rtol)
        if new.max() == lab.max():
            break
        lab = new
    worst = _worst_relative_spread(W, lab, rtol)
    if worst:
        warn(
            f"coarsest_equitable_refinement: in-weights grouped as equal by the "
            f"tolerance rule spread by up to {worst:.3g} of their scale > eep_tol = "
            f"{rtol:.3g} (values spaced at the tolerance level); decrease or "
            f"increase eep_tol", GconsWarning)
    return lab
