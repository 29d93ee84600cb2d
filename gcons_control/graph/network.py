"""The data of Liu & Wong's graph objects: :class:`ClusteredNetwork`.

A nonnegative weighted digraph, a clustering of its nodes, their names, and the
paper's matrices (L, M, ``alpha_ij``, ``L_G``, L-hat) computed once and handed
out as copies or read-only ``csr_array`` s; the algorithms live in
``equitable``, ``topology``, ``quotient``, ``spectral``, ``final_states`` and
``convert``, and the methods delegate to them.  Imports numpy and scipy only.

References
----------
Z. Liu and W. S. Wong, "Group Consensus of Linear Multi-agent Systems under
Nonnegative Directed Graphs".
"""

from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .._clusters import parse_clusters
from .._results import read_only, seal
from .._routes import check_dense_size
from .._tolerances import EEP_RTOL
from .._validation import as_adjacency, check_tol
from ..exceptions import ClusteringError
from . import convert, equitable, final_states, quotient, spectral, topology
from .equitable import cluster_in_weights, indicator

__all__ = ["ClusteredNetwork", "SparseMatrices"]


def _lock_state(value):
    """``value`` with every array in it (dicts, tuples, SparseMatrices) read-only again."""
    if isinstance(value, np.ndarray):
        return seal(value)
    if sp.issparse(value) and hasattr(value, "indptr"):
        return read_only(value)
    if isinstance(value, dict):
        return {k: _lock_state(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return tuple(_lock_state(v) for v in value)
    if isinstance(value, SparseMatrices):
        value.__dict__.update(_lock_state(dict(value.__dict__)))
    return value


def _check_distinct(names, what):
    """``names`` hashable and distinct, else a ClusteringError naming ``what``."""
    try:
        distinct = len(set(names)) == len(names)
    except TypeError:
        raise ClusteringError(f"{what} must be hashable names (e.g. int or str)") from None
    if not distinct:
        raise ClusteringError(f"{what} must be distinct names")


def _check_nodes(nodes, n):
    if nodes is None:
        return None
    nodes = tuple(nodes)
    if len(nodes) != n:
        raise ClusteringError(f"nodes must have one name per agent ({n}), got {len(nodes)}")
    _check_distinct(nodes, "nodes")
    return nodes


def _check_cluster_names(names, N, default):
    if names is None:
        return default
    if isinstance(names, (str, bytes)) or not hasattr(names, "__len__"):
        raise ClusteringError(f"cluster_names must be a sequence of {N} names, got "
                              f"{type(names).__name__}")
    names = tuple(names)
    if len(names) != N:
        raise ClusteringError(f"cluster_names must name the {N} clusters, got "
                              f"{len(names)} names")
    _check_distinct(names, "cluster_names")
    return names


class _LockedOnUnpickle:
    """Pickle does not keep the read-only flags: lock every array again."""

    def __setstate__(self, state):
        self.__dict__.update(_lock_state(state))


class SparseMatrices(_LockedOnUnpickle):
    """The network's matrices as read-only ``csr_array`` s (``net.csr``), each
    computed on first use: ``adjacency`` W, ``in_degree`` W 1, ``laplacian`` L,
    ``cluster_in_weights`` M, ``indicator`` H, ``quotient_adjacency`` (eq. (6)),
    ``quotient_laplacian`` (eq. (7)) and ``pair_in_weights``, ``(i, j, vmin,
    vmax, vsum)`` per pair ``i != j`` with an edge from ``C_j`` into ``C_i``."""

    def __init__(self, adjacency, labels, sizes, order):
        self.adjacency = adjacency
        self._labels = labels
        self._sizes = sizes
        self._order = order

    def computed(self, name):
        """Whether the matrix (or the pairs) ``name`` has been computed."""
        return name in self.__dict__

    @cached_property
    def in_degree(self):
        return read_only(self.adjacency @ np.ones(self.adjacency.shape[0]))

    @cached_property
    def laplacian(self):
        return read_only(sp.csr_array(sp.diags_array(self.in_degree) - self.adjacency))

    @cached_property
    def indicator(self):
        return read_only(indicator(self._labels, self._sizes.size))

    @cached_property
    def cluster_in_weights(self):
        return read_only(cluster_in_weights(self.adjacency, self._labels, self._sizes.size))

    @cached_property
    def pair_in_weights(self):
        # on a private M (not kept: the pairs are what the checks need); nodes
        # cluster by cluster have nondecreasing labels
        in_order = equitable.is_identity(self._order)
        sizes = self._sizes
        one_size = in_order and sizes.size and sizes.min() == sizes.max()
        M = cluster_in_weights(self.adjacency, self._labels, sizes.size, sorted_labels=in_order,
                               run_length=int(sizes[0]) if one_size else 0)
        return tuple(read_only(a) for a in equitable.pair_in_weights(
            M, self._labels, self._order, self._sizes, overwrite=True, in_order=in_order))

    @cached_property
    def quotient_adjacency(self):
        gi, gj, _, _, total = self.pair_in_weights
        N = self._sizes.size
        idx = np.int32 if max(N, gi.size) < 2**31 else np.int64
        ptr = np.r_[0, np.cumsum(np.bincount(gi, minlength=N))].astype(idx)
        return read_only(sp.csr_array((total * (1.0 / self._sizes)[gi], gj.astype(idx), ptr),
                                      shape=(N, N)))

    @cached_property
    def quotient_laplacian(self):
        A = self.quotient_adjacency
        return read_only(sp.csr_array(sp.diags_array(np.asarray(A.sum(axis=1)).ravel()) - A))


class ClusteredNetwork(_LockedOnUnpickle):
    r"""A nonnegative weighted digraph with a clustering of its agents.

    Edge direction: ``adjacency[l, k]`` is the weight of the edge **k -> l**
    (row l = agent l's in-weights), the transpose of ``nx.to_numpy_array``.
    Unambiguous: :meth:`from_edges` ``(sources, targets, weights, clusters)``.

    Parameters
    ----------
    adjacency : (L, L) array_like or scipy.sparse matrix
        ``adjacency[l, k] = w_lk >= 0``, the weight of the edge k -> l (the
        coupling law (2)); with ``convention="out"``, ``adjacency[k, l]``.
    clusters : sequence of sequences, sequence of labels, or mapping
        A partition of the nodes by name (clusters and nodes in any order,
        the first node of each cluster its representative), also as
        ``{cluster name: [nodes]}``; or one hashable label per node, in node
        order or as ``{node: label}`` (clusters numbered by first appearance;
        integer labels exactly ``0..N-1`` keep their numbers).
    eep_tol : float, optional
        Relative tolerance of Assumption 1 (default ``1e-9``): the in-weights
        of ``C_i``'s nodes from ``C_j`` may spread by ``eep_tol`` x the largest.
    self_loops : {"raise", "ignore"}
        Reject a self-loop ``w_ll`` (it multiplies ``x_l - x_l = 0`` in (2)) or drop it.
    allow_trivial : bool
        Accept one cluster or all singletons (Section II).
    nodes : sequence of hashable, optional
        Distinct node names in position order (default ``0..L-1``), taken by
        every argument naming nodes; array data (:attr:`labels`) are positional.
    cluster_names : sequence of hashable, optional
        Distinct cluster names, in cluster order (default: labels or ``0..N-1``).
    convention : {None, "in", "out"}
        Rows are in- or out-weights.  None: ``"in"``, with an
        ``EdgeDirectionWarning`` if the transpose of a dense matrix also
        satisfies Assumption 1 with another quotient graph.

    Raises
    ------
    DimensionError
        Non-2-D or non-square adjacency.
    ParameterError
        NaN/inf, negative weight, self-loop with ``self_loops="raise"``.
    ClusteringError
        Not a partition, repeated names, or a trivial one without ``allow_trivial``.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
    >>> net.is_equitable()
    True
    >>> net.quotient_laplacian
    array([[ 0. ,  0. ],
           [-0.5,  0.5]])
    >>> net.reduced_laplacian
    array([[ 2. ,  0. ],
           [-0.5,  2.5]])
    """

    def __init__(self, adjacency, clusters, *, eep_tol=None, self_loops="raise",
                 allow_trivial=False, nodes=None, cluster_names=None, convention=None):
        self._eep_tol = check_tol(eep_tol, "eep_tol", EEP_RTOL)
        W, dense = convert.oriented(*as_adjacency(adjacency, self_loops=self_loops),
                                    convention)
        nodes = _check_nodes(nodes, W.shape[0])
        labels, order, offsets, names = parse_clusters(clusters, W.shape[0], nodes, lazy=True)
        N = offsets.size - 1
        if not allow_trivial and N in (1, W.shape[0]):
            kind = ("a single cluster (group consensus is then global consensus)" if N == 1
                    else "all-singleton clusters (group consensus then holds vacuously)")
            raise ClusteringError(f"clusters is {kind}; the paper assumes a nontrivial "
                                  "partition (Section II); pass allow_trivial=True to accept it")
        self._W = read_only(W)
        self._dense = None if dense is None else read_only(dense)
        self._nodes = nodes
        self._labels = read_only(labels)
        self._order = read_only(order)
        self._offsets = read_only(offsets)
        self._cluster_names = _check_cluster_names(cluster_names, N, names)
        if convention is None and dense is not None:
            equitable.warn_if_direction_ambiguous(self)

    @classmethod
    def from_networkx(cls, G, clusters, weight="weight", **kwargs):
        """Build from a :class:`networkx.DiGraph`: edge ``(k, l)`` is k -> l.

        ``clusters``: a node-attribute name, or any form of the constructor by
        node name (labels in ``G.nodes`` order, which :attr:`nodes` keeps);
        ``weight``: the edge attribute required on every edge, or None for unit
        weights; ``**kwargs`` as for the constructor.  An undirected, multi- or
        empty graph raises ParameterTypeError.

        Examples
        --------
        >>> import networkx as nx
        >>> G = nx.DiGraph()
        >>> G.add_weighted_edges_from([("a", "b", 1.0), ("b", "a", 1.0),
        ...                            ("a", "c", 0.5), ("b", "d", 0.5),
        ...                            ("c", "d", 2.0), ("d", "c", 2.0)])
        >>> net = ClusteredNetwork.from_networkx(G, [["a", "b"], ["c", "d"]])
        >>> net.nodes, float(net.adjacency[2, 0])    # edge a -> c: row c, column a
        (('a', 'b', 'c', 'd'), 0.5)
        """
        return convert.network_from_networkx(cls, G, clusters, weight, **kwargs)

    @classmethod
    def from_edges(cls, sources, targets, weights=None, clusters=None, *,
                   n_agents=None, **kwargs):
        """Build from edge arrays: edge ``sources[e] -> targets[e]`` of weight
        ``weights[e]`` (default 1; repeated edges are summed).  ``n_agents``
        defaults to ``len(clusters)`` for labels, else one more than the
        largest node index; ``**kwargs`` as for the constructor.

        Examples
        --------
        >>> net = ClusteredNetwork.from_edges([0, 1, 0, 1], [1, 0, 2, 3],
        ...                                   [1, 1, .5, .5], [0, 0, 1, 1])
        >>> net.is_sparse, net.n_agents, net.n_edges, net.is_equitable()
        (True, 4, 4, True)
        """
        return convert.network_from_edges(cls, sources, targets, weights, clusters,
                                  n_agents=n_agents, **kwargs)

    def to_networkx(self):
        """A :class:`networkx.DiGraph` with node attribute ``cluster`` (the name) and
        edges k -> l with ``weight``; ``from_networkx(G, "cluster")`` reads it back.

        Examples
        --------
        >>> import numpy as np
        >>> net = ClusteredNetwork(np.array([[0, 1.], [2, 0]]), ["x", "y"], convention="in",
        ...                        allow_trivial=True)
        >>> sorted(net.to_networkx().edges(data="weight"))
        [(0, 1, 2.0), (1, 0, 1.0)]
        """
        return convert.network_to_networkx(self)

    def with_clusters(self, clusters, **kwargs):
        """The same graph with other ``clusters`` (``eep_tol``, node names kept unless given)."""
        kwargs.setdefault("eep_tol", self._eep_tol)
        kwargs.setdefault("nodes", self._nodes)
        kwargs.setdefault("convention", "in")
        adj = self._dense if self._dense is not None else self._W
        return type(self)(adj, clusters, **kwargs)

    def plot(self, ax=None, **kwargs):
        """Draw the network: :func:`gcons_control.plotting.plot_network`."""
        from ..plotting import plot_network

        return plot_network(self, ax=ax, **kwargs)

    @property
    def adjacency(self):
        """``adjacency[l, k] = w_lk`` (edge k -> l): read-only ndarray, or a ``csr_array`` copy."""
        return self._dense if self._dense is not None else self._W.copy()

    @property
    def is_sparse(self):
        """True if the network was built from a sparse matrix or edges."""
        return self._dense is None

    @property
    def n_agents(self):
        """L, the number of agents."""
        return self._W.shape[0]

    @property
    def n_clusters(self):
        """N, the number of clusters."""
        return self._offsets.size - 1

    @property
    def n_edges(self):
        """The number of edges (nonzero off-diagonal weights)."""
        return int(self._W.nnz)

    @property
    def eep_tol(self):
        """Relative tolerance of Assumption 1 (see the class docstring)."""
        return self._eep_tol

    @property
    def labels(self):
        """Cluster index of each node, read-only ``(L,)`` int array."""
        return self._labels

    @cached_property
    def cluster_names(self):
        """The user's cluster labels (label form) or ``0..N-1``."""
        return tuple(self._cluster_names)

    @property
    def _by_index(self):
        """Whether the clusters are named by their indices ``0..N-1`` (kept as a range)."""
        return isinstance(self._cluster_names, range)

    @cached_property
    def nodes(self):
        """Node names in position order (``0..L-1`` unless given)."""
        return self._nodes if self._nodes is not None else tuple(range(self.n_agents))

    @cached_property
    def clusters(self):
        """The clusters as tuples of node **names** (by position: :attr:`cluster_positions`)."""
        nodes = self.nodes
        return tuple(tuple(nodes[k] for k in c) for c in self.cluster_positions)

    @cached_property
    def cluster_positions(self):
        """The clusters as tuples of node positions ``0..L-1`` (matrix rows)."""
        order, off = self._order.tolist(), self._offsets.tolist()
        return tuple(tuple(order[off[i]:off[i + 1]]) for i in range(len(off) - 1))

    @property
    def cluster_order(self):
        """Nodes cluster by cluster, as in eq. (5), read-only ``(L,)`` int array."""
        return self._order

    @property
    def cluster_offsets(self):
        """Cluster ``i`` is ``cluster_order[cluster_offsets[i]:cluster_offsets[i + 1]]``."""
        return self._offsets

    @cached_property
    def cluster_sizes(self):
        """``l_i``, the size of each cluster, read-only ``(N,)`` int array."""
        return read_only(np.diff(self._offsets))

    @cached_property
    def representatives(self):
        """The first listed node of each cluster (``rho_i + 1`` in the paper)."""
        return read_only(self._order[self._offsets[:-1]])

    @cached_property
    def nonrepresentatives(self):
        """Node of each row of L-hat: the non-first nodes, cluster by cluster."""
        keep = np.ones(self.n_agents, dtype=bool)
        keep[self._offsets[:-1]] = False
        return read_only(self._order[keep])

    @cached_property
    def in_degree(self):
        """In-degree ``sum_k w_lk`` of each node (the diagonal of L)."""
        return self.csr.in_degree

    @property
    def max_in_degree(self):
        """The largest in-degree (``||L||_inf / 2``)."""
        return float(self.in_degree.max()) if self.n_agents else 0.0

    @cached_property
    def csr(self):
        """The matrices as read-only ``csr_array`` s: :class:`SparseMatrices`."""
        return SparseMatrices(self._W, self._labels, self.cluster_sizes.astype(float),
                              self._order)

    def __repr__(self):
        return (f"<ClusteredNetwork: {self.n_agents} agents, {self.n_clusters} clusters, "
                f"{self.n_edges} edges, {'sparse' if self.is_sparse else 'dense'}>")

    def _user_form(self, name):
        """A fresh copy, dense for a dense network (computed once), else sparse."""
        if self._dense is None:
            return getattr(self.csr, name).copy()
        cache = self.__dict__.setdefault("_dense_cache", {})
        if name not in cache:
            cache[name] = read_only(getattr(self.csr, name).toarray())
        return cache[name].copy()

    @property
    def laplacian(self):
        r"""``L = diag(in-degrees) - W`` (under eq. (3)), dense or sparse like :attr:`adjacency`."""
        return self._user_form("laplacian")

    @property
    def cluster_in_weights(self):
        """``M[l, j] = sum_{k in C_j} w_lk``, a sparse ``(L, N)`` copy."""
        return self.csr.cluster_in_weights.copy()

    @property
    def quotient_adjacency(self):
        r"""``alpha_ij``, the weight of the quotient edge j -> i (Definition 2, eq. (6))."""
        return self._user_form("quotient_adjacency")

    @property
    def quotient_laplacian(self):
        r"""``L_G``, the quotient graph's Laplacian (eq. (7))."""
        return self._user_form("quotient_laplacian")

    @property
    def reduced_laplacian(self):
        r"""``L-hat`` (eqs. (10)-(13)), rows by :attr:`nonrepresentatives`; dense (else DenseTooLargeError)."""
        cache = self.__dict__.setdefault("_dense_cache", {})
        if "reduced" not in cache:
            check_dense_size(self.nonrepresentatives.size, what="reduced_laplacian",
                             alternative="net.reduced_laplacian_operator() or "
                                         "net.reduced_laplacian_sparse()")
            cache["reduced"] = read_only(quotient.reduced_laplacian_sparse(self).toarray())
        return cache["reduced"].copy()

    def is_equitable(self):
        """Whether Assumption 1 holds: :func:`~gcons_control.graph.equitable.is_equitable`."""
        return equitable.is_equitable(self)

    def check_equitable(self):
        """NotEquitableError unless Assumption 1 holds: :func:`~gcons_control.graph.equitable.check_equitable`.

        Examples
        --------
        >>> import numpy as np
        >>> W = np.array([[0, 1, 0], [1, 0, 0], [.5, 0, 0]])
        >>> ClusteredNetwork(W, [[0], [1, 2]]).check_equitable()
        Traceback (most recent call last):
        ...
        gcons_control.exceptions.NotEquitableError: Assumption 1 fails for 1 pair(s) of clusters (i, j) ...
        """
        equitable.check_equitable(self)

    def quotient_graph(self):
        """Definition 2's quotient graph: :func:`~gcons_control.graph.quotient.quotient_graph`."""
        return quotient.quotient_graph(self)

    def reduced_laplacian_sparse(self):
        """L-hat as a ``csr_array``: :func:`~gcons_control.graph.quotient.reduced_laplacian_sparse`."""
        return quotient.reduced_laplacian_sparse(self)

    def reduced_laplacian_operator(self):
        """L-hat as a LinearOperator: :func:`~gcons_control.graph.quotient.reduced_laplacian_operator`."""
        return quotient.reduced_laplacian_operator(self)

    def lemma2_transform(self, *, dense_limit=None):
        """Lemma 2's transform, eqs. (14)-(15): :func:`~gcons_control.graph.quotient.lemma2_transform`."""
        return quotient.lemma2_transform(self, dense_limit=dense_limit)

    def spanning_forest_size(self):
        """Fewest directed trees spanning G (Lemma 1(c)): its source strong components."""
        return topology.forest_sizes(self)[0]

    def quotient_spanning_forest_size(self):
        """Fewest directed trees spanning the quotient graph (Lemma 1(c))."""
        return topology.forest_sizes(self)[1]

    def has_cluster_spanning_trees(self):
        """Whether every cluster is spanned by one directed tree of G (Section II-B)."""
        return not self.unspanned_clusters()

    def unspanned_clusters(self):
        """Clusters no node of G reaches entirely: :func:`~gcons_control.graph.topology.unspanned_clusters`."""
        return topology.unspanned_clusters(self)

    def is_weakly_connected(self):
        """Whether G is weakly connected (assumed by the paper, Section II-C)."""
        return topology.is_weakly_connected(self)

    def is_consensusable(self):
        """Theorems 1-2: can the MAS (4) reach group consensus for some delta?

        Under Assumption 1 (else NotEquitableError), iff G and its quotient need
        equally many spanning trees, iff G has cluster spanning trees.
        """
        self.check_equitable()
        f, f_q = topology.forest_sizes(self)
        return f == f_q

    def zero_eigenvalue_count(self, *, which="laplacian", method="combinatorial",
                              zero_tol=None):
        """Zeros of sigma(L), sigma(L_G) or sigma(L-hat): :func:`~gcons_control.graph.spectral.zero_eigenvalue_count`."""
        return spectral.zero_eigenvalue_count(self, which=which, method=method, zero_tol=zero_tol)

    def reaches(self):
        """Reaches, eq. (20): :func:`~gcons_control.graph.final_states.reaches`."""
        return final_states.reaches(self)

    def final_state_factors(self):
        """``Pi = U V^T``: :func:`~gcons_control.graph.final_states.final_state_factors`."""
        return final_states.final_state_factors(self)

    def final_state_matrix(self, *, dense_limit=None):
        """Theorem 3's ``Pi``: :func:`~gcons_control.graph.final_states.final_state_matrix`."""
        return final_states.final_state_matrix(self, dense_limit=dense_limit)

    def final_state_groups(self, *, group_tol=None):
        """Theorem 3's groups: :func:`~gcons_control.graph.final_states.final_state_groups`."""
        return final_states.final_state_groups(self, group_tol=group_tol)
