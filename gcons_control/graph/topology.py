"""Linear-time topology of weighted digraphs (Lemma 1(c), Section II-B).

Matrix functions take the in-adjacency ``W[l, k] = w_lk`` (edge k -> l);
network functions take a :class:`~gcons_control.graph.network.ClusteredNetwork`
and keep their results per network.  All of it runs on
:mod:`scipy.sparse.csgraph` in O(V + E) (csgraph reads ``(i, j)`` as i -> j,
the transpose: these functions transpose where direction matters).
"""

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from .._components import (first_node_of, ranges, run_extremes, source_components, strong_components,
                           unique_ints)
from .._grouping import linked_groups
from .._memo import NetworkMemo
from .._results import read_only

__all__ = ["Condensation", "strong_components", "source_components", "spanning_forest_size",
           "reachable_mask", "reaching_source_counts", "linked_groups", "condensation",
           "quotient_condensation", "forest_sizes", "unspanned_clusters",
           "weak_component_count", "is_weakly_connected"]

_memo = NetworkMemo()


class Condensation(NamedTuple):
    """Strong components of a digraph (``n_components``, ``labels`` per node in
    csgraph's numbering) and ``is_source``: no edge from another component."""

    n_components: int
    labels: np.ndarray
    is_source: np.ndarray


def _condense(W):
    n, labels = strong_components(W)
    src = source_components(W, labels, n)
    return Condensation(n, read_only(labels), read_only(src))   # memoized per network


def spanning_forest_size(W):
    """Fewest directed trees spanning a digraph: its source strong components
    (Lemma 1(c)), the zeros of sigma(L) (Lemma 1(b)).

    Parameters
    ----------
    W : (L, L) array_like or sparse matrix
        In-adjacency, ``W[l, k] > 0`` for the edge k -> l.

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> spanning_forest_size(np.array([[0, 0], [1, 0]]))       # 0 -> 1
    1
    """
    return int(_condense(W).is_source.sum())


def reachable_mask(W, start, *, WT=None):
    """Nodes reachable from ``start`` (inclusive) along directed paths.

    Parameters
    ----------
    W : (L, L) array_like or sparse matrix
        In-adjacency, ``W[l, k] > 0`` for the edge k -> l.
    start : int
    WT : sparse matrix, optional
        ``W.T`` as CSR, if the caller has it.

    Returns
    -------
    (L,) bool ndarray

    Examples
    --------
    >>> import numpy as np
    >>> W = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]])   # 0 -> 1 -> 2
    >>> reachable_mask(W, 1).tolist()
    [False, True, True]
    """
    if WT is None:
        WT = sp.csr_array(sp.csr_array(W).T)
    order = csgraph.breadth_first_order(WT, int(start), directed=True,
                                        return_predecessors=False)
    mask = np.zeros(WT.shape[0], dtype=bool)
    mask[order] = True
    return mask


def reaching_source_counts(W, labels, is_source):
    """How many source components reach every node, and which: O(m (V + E)).

    Parameters
    ----------
    W : (L, L) array_like or sparse matrix
        In-adjacency, ``W[l, k] > 0`` for the edge k -> l.
    labels, is_source : ndarray
        The strong components of each node and which components are sources.

    Returns
    -------
    counts : (L,) int ndarray
    masks : list of (L,) bool ndarray
        The nodes reachable from each source.
    sources : (m,) int ndarray
        The sources' component indices, in the order of ``masks``.

    Examples
    --------
    >>> import numpy as np
    >>> W = np.zeros((3, 3)); W[2, 0] = W[2, 1] = 1       # 0 -> 2 <- 1
    >>> n, lab = strong_components(W)
    >>> reaching_source_counts(W, lab, source_components(W, lab, n))[0].tolist()
    [1, 1, 2]
    """
    W = sp.csr_array(W)
    WT = sp.csr_array(W.T)
    sources = np.flatnonzero(is_source)
    counts = np.zeros(W.shape[0], dtype=np.intp)
    masks = []
    for node in first_node_of(labels, sources):
        mask = reachable_mask(W, node, WT=WT)
        counts += mask
        masks.append(mask)
    return counts, masks, sources


def condensation(net):
    """The :class:`Condensation` of G (strong components, sources), O(V + E).

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> c = condensation(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
    >>> c.n_components, int(c.is_source.sum())
    (2, 1)
    """
    return _memo.get(net, "G", lambda: _condense_clustered(net))


def _condense_clustered(net):
    # G's sources from the cluster pairs (i, j) with an edge C_j -> C_i, once
    # the Assumption 1 check has found them: a pair between two clusters each
    # inside one component carries only edges between those two; only the
    # rows of the other clusters' targets are read edge by edge
    W = net.csr.adjacency
    if not net.csr.computed("pair_in_weights"):
        return _condense(W)
    n, comp = strong_components(W)
    lo, hi = _memo.get(net, "cluster components", lambda: _cluster_components(net, comp))
    spanned = lo == hi                               # inside one component
    gi, gj = net.csr.pair_in_weights[:2]
    inside = spanned[gi] & spanned[gj]
    check = ~spanned
    check[gi[~inside]] = True
    nodes = np.flatnonzero(check[net.labels])
    if nodes.size > W.shape[0] // 2:
        return Condensation(n, read_only(comp), read_only(source_components(W, comp, n)))
    has_in = np.zeros(n, dtype=bool)
    cross = inside & (lo[gi] != lo[gj])
    has_in[lo[gi[cross]]] = True
    if nodes.size:
        ptr = W.indptr
        counts = ptr[nodes + 1] - ptr[nodes]
        at = ranges(ptr[nodes], counts)
        head = np.repeat(comp[nodes], counts)
        has_in[head[comp[W.indices[at]] != head]] = True
    return Condensation(n, read_only(comp), read_only(~has_in))


def _cluster_components(net, comp):
    """The smallest and largest component of each cluster's nodes."""
    return run_extremes(comp[net.cluster_order], net.cluster_offsets[:-1])


def quotient_condensation(net):
    """The :class:`Condensation` of the quotient graph (Definition 2)."""
    return _memo.get(net, "quotient", lambda: _condense(net.csr.quotient_adjacency))


def forest_sizes(net):
    """``(f, f_G)``: the fewest directed trees spanning G and its quotient graph
    (Lemma 1(c)), the zeros of sigma(L) and sigma(L_G); ``f - f_G`` those of
    sigma(L-hat) under Assumption 1 (Lemma 2).

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.zeros((4, 4)); W[2, 3] = W[3, 2] = 1; W[2, 0] = W[3, 1] = .5
    >>> forest_sizes(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
    (2, 1)
    """
    return (int(condensation(net).is_source.sum()),
            int(quotient_condensation(net).is_source.sum()))


def unspanned_clusters(net):
    """The clusters (a tuple of indices) that no single node of G reaches
    entirely (Section II-B); worst case O(m (V + E)) for m source components.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.zeros((4, 4)); W[2, 3] = W[3, 2] = 1; W[2, 0] = W[3, 1] = .5
    >>> unspanned_clusters(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
    (0,)
    """
    return _memo.get(net, "unspanned", lambda: _unspanned(net))


def _unspanned(net):
    # spanned iff one source component reaches the whole cluster: decided without
    # search inside one component or touching two sources; then one search over
    # the clusters' own edges at once; what is left from each candidate source
    n_comp, comp, is_src = condensation(net)
    if is_src.sum() == 1:
        return ()          # one source component reaches every node
    N, order, lab = net.n_clusters, net.cluster_order, net.labels
    comp_by_pos = comp[order]
    lowest, highest = _memo.get(net, "cluster components", lambda: _cluster_components(net, comp))
    spanned = lowest == highest                      # inside one component
    if spanned.all():
        return ()
    # source components a cluster touches: only they can span it
    lab_pos = lab[order]
    src_pos = is_src[comp_by_pos] & ~spanned[lab_pos]
    key = unique_ints(lab_pos[src_pos].astype(np.int64) * n_comp + comp_by_pos[src_pos])
    kc, ks = key // n_comp, key % n_comp
    n_touched = np.bincount(kc, minlength=N)
    candidate = np.full(N, -1, dtype=np.int64)
    candidate[kc] = ks                               # valid where touched == 1
    undecided = ~spanned & (n_touched <= 1)

    def needed_sources():
        if (undecided & (n_touched == 0)).any():
            return np.flatnonzero(is_src)
        return unique_ints(candidate[undecided & (n_touched == 1)])

    # the local search costs a pass over the clusters' rows: skipped when they
    # are most of the graph and only a few global searches remain
    if undecided.any() and (net.cluster_sizes[undecided].sum() <= net.n_agents // 4
                            or needed_sources().size > _FEW_SEARCHES):
        # a touched source is the only possible root of the cluster's tree;
        # else its most upstream component (csgraph numbers components in a
        # topological order), which some source reaches
        spanned |= _spanned_inside(net, undecided, np.where(n_touched == 1, candidate, lowest),
                                   comp)
        undecided &= ~spanned
    if undecided.any():
        needed = needed_sources()
        WT = _memo.get(net, "WT", lambda: sp.csr_array(net.csr.adjacency.T))
        sizes = net.cluster_sizes
        for s, node in zip(needed.tolist(), first_node_of(comp, needed).tolist()):
            todo = undecided & ((candidate == s) | (n_touched == 0))
            if not todo.any():
                continue
            reached = csgraph.breadth_first_order(WT, node, directed=True,
                                                  return_predecessors=False)
            ok = todo & (np.bincount(lab[reached], minlength=N) == sizes)
            spanned |= ok
            undecided &= ~ok
            if not undecided.any():
                break
    return tuple(np.flatnonzero(~spanned).tolist())


_FEW_SEARCHES = 4


def _spanned_inside(net, todo, candidate, comp):
    """Clusters of ``todo`` that their nodes in component ``candidate[i]`` reach
    along the cluster's own edges: one search from a virtual node joined to
    every start node (a sufficient test)."""
    N = net.n_clusters
    ok = np.zeros(N, dtype=bool)
    if not todo.any():
        return ok
    lab, order, off = net.labels, net.cluster_order, net.cluster_offsets
    ids = np.flatnonzero(todo)
    sizes = off[ids + 1] - off[ids]
    pos = ranges(off[ids], sizes)
    nodes = order[pos]                               # the nodes of the todo clusters
    k = nodes.size
    W = net.csr.adjacency
    ptr = W.indptr
    counts = ptr[nodes + 1] - ptr[nodes]
    row = np.repeat(np.arange(k), counts)            # local row of each entry
    at = ranges(ptr[nodes], counts)
    col = W.indices[at]
    keep = lab[col] == lab[nodes[row]]               # intra-cluster edges only
    local = np.full(W.shape[0], -1, dtype=np.intp)
    local[nodes] = np.arange(k)
    start = np.flatnonzero(comp[nodes] == candidate[lab[nodes]])
    # csgraph reads (i, j) as i -> j: the paper's edge col -> row, plus the
    # virtual node k -> every start node
    G = sp.csr_array((np.ones(int(keep.sum()) + start.size),
                      (np.r_[local[col[keep]], np.full(start.size, k)],
                       np.r_[row[keep], start])), shape=(k + 1, k + 1))
    reached = csgraph.breadth_first_order(G, k, directed=True, return_predecessors=False)
    reached = reached[reached < k]
    ok[ids] = np.bincount(lab[nodes[reached]], minlength=N)[ids] == sizes
    return ok


def weak_component_count(net):
    """Number of weak components of G, O(V + E).

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.zeros((4, 4)); W[0, 2] = W[2, 0] = W[1, 3] = W[3, 1] = 1
    >>> weak_component_count(ClusteredNetwork(W, [[0, 1], [2, 3]]))
    2
    """
    return _memo.get(net, "weak", lambda: _weak_components(net))


def _weak_graph(net):
    """The matrix whose weak components count G's (None: G is weakly connected)."""
    # one source component: weakly connected; under Assumption 1 with equal forest
    # sizes each exclusive part's one source reaches its whole quotient reach (a
    # quotient edge j -> i feeds every node of C_i), so G has the quotient's count
    f, f_q = forest_sizes(net)
    if f == 1:
        return None
    if f == f_q and net.is_equitable():
        return net.csr.quotient_adjacency
    return net.csr.adjacency


def _weak_components(net):
    M = _weak_graph(net)
    if M is None:
        return 1
    return int(csgraph.connected_components(M, directed=True, connection="weak")[0])


def is_weakly_connected(net):
    """Whether G is weakly connected (Section II-C): one search, ignoring edge
    directions, from node 0 reaches every node, O(V + E).

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.zeros((4, 4)); W[0, 2] = W[2, 0] = W[1, 3] = W[3, 1] = 1
    >>> is_weakly_connected(ClusteredNetwork(W, [[0, 1], [2, 3]]))
    False

    See Also
    --------
    weak_component_count
    """
    def compute():
        M = _weak_graph(net)
        if M is None:
            return True
        reached = csgraph.breadth_first_order(M, 0, directed=False, return_predecessors=False)
        return reached.size == M.shape[0]
    return _memo.get(net, "weakly connected", compute)
