"""ClusteredNetwork, the data: conventions, clusterings, dense vs sparse, the
paper's matrices as read-only cached properties, and the delegations.

Expected values come from hand computation (the docstrings of the
reference cases) or from the independent reference implementations of
tests/references.py, never from the code under test.
"""

import inspect

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp

import gcons_control
from gcons_control import ClusteredNetwork
from gcons_control.exceptions import ClusteringError
from tests.references import (
    as_dense,
    random_equitable_lift,
    ref_alpha,
    ref_laplacian,
    ref_quotient_laplacian,
    ref_reduced_laplacian,
    spectra_match,
)


# ---------------------------------------------------------------------------
# conventions (networkx-style pinning)
# ---------------------------------------------------------------------------
class TestConventions:
    def test_adjacency_row_is_receiver(self):
        # one edge 0 -> 2 (w_20 = 0.7): row 2 (receiver), column 0 (sender)
        net = ClusteredNetwork.from_edges([0, 1, 3], [2, 0, 1], [0.7, 1.0, 1.0],
                                          [[0, 1], [2, 3]])
        A = as_dense(net.adjacency)
        assert A[2, 0] == 0.7 and A[0, 2] == 0.0
        assert A[0, 1] == 1.0 and A[1, 3] == 1.0
        assert A.sum() == pytest.approx(2.7)

    def test_laplacian_in_degree_convention(self, small_W):
        net = ClusteredNetwork(small_W, [[0, 1], [2, 3]], convention="in")
        L = np.asarray(net.laplacian)
        np.testing.assert_allclose(np.diag(L), small_W.sum(axis=1))   # in-degree
        np.testing.assert_allclose(L @ np.ones(4), 0.0, atol=1e-15)   # row sums zero
        off = L - np.diag(np.diag(L))
        np.testing.assert_array_equal(off, -small_W)
        # node 2 hears 0.5 from node 0 and 1 from node 3: in-degree 1.5
        assert L[2, 2] == 1.5 and L[2, 0] == -0.5
        # column sums are *not* zero (out-degrees differ from in-degrees)
        assert not np.allclose(np.ones(4) @ L, 0.0)
        np.testing.assert_allclose(net.in_degree, [1, 1, 1.5, 1.5])
        assert net.max_in_degree == 1.5

    def test_partition_any_order_non_contiguous(self, small_W):
        # relabel the docstring example: new node p[v] is old node v
        p = np.array([3, 0, 1, 2])
        P = np.zeros((4, 4))             # P[p[v], v] = 1
        P[p, np.arange(4)] = 1
        W = P @ small_W @ P.T
        # old clusters [[0, 1], [2, 3]] -> [[3, 0], [1, 2]]; list them reversed
        net = ClusteredNetwork(W, [[1, 2], [3, 0]], convention="in")
        assert net.clusters == ((1, 2), (3, 0))
        np.testing.assert_array_equal(net.labels, [1, 0, 0, 1])
        np.testing.assert_array_equal(net.representatives, [1, 3])   # first listed
        np.testing.assert_array_equal(net.nonrepresentatives, [2, 0])
        np.testing.assert_array_equal(net.cluster_sizes, [2, 2])
        np.testing.assert_array_equal(net.cluster_order, [1, 2, 3, 0])
        assert net.is_equitable()
        # the quotient follows the listed cluster order: C0 = old {2,3} hears
        # 0.5 from C1 = old {0, 1}
        np.testing.assert_allclose(as_dense(net.quotient_laplacian), [[.5, -.5], [0, 0]])
        np.testing.assert_allclose(net.reduced_laplacian,
                                   ref_reduced_laplacian(W, [[1, 2], [3, 0]]))

    def test_labels_form(self, small_W):
        # clusters are numbered by first appearance, nodes in index order
        net = ClusteredNetwork(small_W, ["b", "b", "a", "a"], convention="in")
        assert net.clusters == ((0, 1), (2, 3))
        assert net.cluster_names == ("b", "a")
        np.testing.assert_array_equal(net.labels, [0, 0, 1, 1])
        net2 = ClusteredNetwork(small_W, np.array([7, 7, 3, 3]), convention="in")
        assert net2.clusters == ((0, 1), (2, 3)) and net2.cluster_names == (7, 3)
        net2b = ClusteredNetwork(small_W, np.array([3, 3, 7, 7]), convention="in")
        assert net2b.cluster_names == (3, 7)
        # integer labels 0..N-1 keep their numbers
        W = np.zeros((4, 4))
        W[1, 3] = W[3, 1] = W[0, 2] = W[2, 0] = 1
        net3 = ClusteredNetwork(W, [1, 0, 1, 0])
        assert net3.clusters == ((1, 3), (0, 2))
        np.testing.assert_array_equal(net3.labels, [1, 0, 1, 0])
        np.testing.assert_array_equal(net3.representatives, [1, 0])
        # labels that cannot be sorted: first appearance
        net4 = ClusteredNetwork(W, ["x", 2, "x", 2])
        assert net4.clusters == ((0, 2), (1, 3)) and net4.cluster_names == ("x", 2)
        # the label form and the partition form give the same network
        same = ClusteredNetwork(small_W, [[0, 1], [2, 3]], convention="in")
        np.testing.assert_array_equal(as_dense(net.quotient_laplacian),
                                      as_dense(same.quotient_laplacian))
        np.testing.assert_array_equal(net.reduced_laplacian, same.reduced_laplacian)

    def test_representative_is_first_listed(self, small_W):
        a = ClusteredNetwork(small_W, [[0, 1], [2, 3]], convention="in")
        b = ClusteredNetwork(small_W, [[1, 0], [3, 2]], convention="in")
        np.testing.assert_array_equal(b.representatives, [1, 3])
        np.testing.assert_array_equal(b.nonrepresentatives, [0, 2])
        np.testing.assert_allclose(b.reduced_laplacian,
                                   ref_reduced_laplacian(small_W, [[1, 0], [3, 2]]))
        # L-hat depends on the representative, its spectrum does not
        spectra_match(np.linalg.eigvals(a.reduced_laplacian),
                      np.linalg.eigvals(b.reduced_laplacian), 1e-12)

    def test_reduced_laplacian_row_order(self):
        # clusters of sizes 3 and 2, non-contiguous, listed in custom order:
        # L-hat rows are cluster by cluster, non-representatives in listed order
        lift = random_equitable_lift(np.random.default_rng(3), [3, 2, 2],
                                     quotient_density=1.0, intra_density=0.7)
        clusters = [[c[2], c[0], c[1]] if len(c) == 3 else c[::-1] for c in lift.clusters]
        net = ClusteredNetwork(lift.W, clusters, convention="in")
        expect_rows = [v for c in clusters for v in c[1:]]
        np.testing.assert_array_equal(net.nonrepresentatives, expect_rows)
        np.testing.assert_allclose(net.reduced_laplacian,
                                   ref_reduced_laplacian(lift.W, clusters), atol=1e-14)

    def test_repr(self, small_W):
        r = repr(ClusteredNetwork(small_W, [[0, 1], [2, 3]], convention="in"))
        assert "4 agents" in r and "2 clusters" in r and "dense" in r



# ---------------------------------------------------------------------------
# dense stays dense, sparse stays sparse
# ---------------------------------------------------------------------------
class TestDenseSparse:
    @pytest.mark.parametrize("fmt", ["dense", "csr", "csc", "coo", "lil", "dok"])
    def test_types(self, small_W, fmt):
        A = small_W if fmt == "dense" else getattr(sp, f"{fmt}_array")(small_W)
        net = ClusteredNetwork(A, [[0, 1], [2, 3]], convention="in")
        want_sparse = fmt != "dense"
        assert net.is_sparse is want_sparse
        for name in ("adjacency", "laplacian", "quotient_laplacian", "quotient_adjacency"):
            M = getattr(net, name)
            assert sp.issparse(M) is want_sparse, name
            if not want_sparse:
                assert isinstance(M, np.ndarray)
        assert isinstance(net.reduced_laplacian, np.ndarray)       # always dense
        assert sp.issparse(net.reduced_laplacian_sparse())       # always sparse
        tr = net.lemma2_transform()
        for name in ("T", "T_inv", "S", "S_inv", "partitioned", "similar",
                     "block_triangular"):
            assert sp.issparse(getattr(tr, name)) is want_sparse, name
        np.testing.assert_allclose(as_dense(net.laplacian), ref_laplacian(small_W))
        np.testing.assert_allclose(as_dense(net.quotient_laplacian),
                                   ref_quotient_laplacian(small_W, [[0, 1], [2, 3]]))

    def test_from_edges_and_networkx_are_sparse(self):
        net = ClusteredNetwork.from_edges([0, 1], [1, 0], None, [[0], [1]],
                                          allow_trivial=True)
        assert net.is_sparse and sp.issparse(net.laplacian)
        G = nx.DiGraph([(0, 1), (1, 0), (0, 2), (1, 3), (2, 3), (3, 2)])
        net = ClusteredNetwork.from_networkx(G, [[0, 1], [2, 3]], weight=None)
        assert net.is_sparse and sp.issparse(net.quotient_laplacian)

    def test_dense_and_sparse_agree(self):
        lift = random_equitable_lift(np.random.default_rng(11), [2, 3, 1, 4],
                                     quotient_density=0.6, intra_density=0.4)
        d = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        s = ClusteredNetwork(lift.sparse(), lift.clusters)
        for name in ("laplacian", "quotient_laplacian", "quotient_adjacency"):
            np.testing.assert_allclose(as_dense(getattr(d, name)),
                                       as_dense(getattr(s, name)), atol=1e-15)
        np.testing.assert_allclose(d.reduced_laplacian, s.reduced_laplacian, atol=1e-15)
        assert d.spanning_forest_size() == s.spanning_forest_size()
        assert d.unspanned_clusters() == s.unspanned_clusters()
        assert d.reaches().reaches == s.reaches().reaches


# ---------------------------------------------------------------------------
# the data: read-only, cached, copies where needed
# ---------------------------------------------------------------------------
class TestData:
    def test_counts_and_names(self, small_W):
        net = ClusteredNetwork(small_W, ["b", "b", "a", "a"], convention="in")
        assert (net.n_agents, net.n_clusters, net.n_edges) == (4, 2, 6)
        assert net.nodes == (0, 1, 2, 3) and net.cluster_names == ("b", "a")
        named = ClusteredNetwork(small_W, [0, 0, 1, 1], nodes="pqrs", convention="in")
        assert named.nodes == tuple("pqrs")
        with pytest.raises(ClusteringError, match="distinct"):
            ClusteredNetwork(small_W, [0, 0, 1, 1], nodes="pqrr")
        with pytest.raises(ClusteringError, match="one name per agent"):
            ClusteredNetwork(small_W, [0, 0, 1, 1], nodes="pqr")
        with pytest.raises(ClusteringError, match="not in the graph"):
            ClusteredNetwork(small_W, [[0, 1], [2, 3]], nodes="pqrs")
        # a partition may name nodes when names are given
        byname = ClusteredNetwork(small_W, [["r", "s"], ["p", "q"]], nodes="pqrs", convention="in")
        assert byname.clusters == (('r', 's'), ('p', 'q'))
        assert byname.cluster_positions == ((2, 3), (0, 1))

    @pytest.mark.parametrize("sparse", [False, True])
    def test_matrices_cached_and_safe(self, small_W, sparse):
        A = sp.csr_array(small_W) if sparse else small_W.copy()
        net = ClusteredNetwork(A, [[0, 1], [2, 3]], convention="in")
        for arr in (net.labels, net.cluster_order, net.cluster_sizes, net.in_degree,
                    net.representatives, net.nonrepresentatives):
            assert not arr.flags.writeable
        for name in ("adjacency", "laplacian", "quotient_adjacency", "quotient_laplacian",
                     "cluster_in_weights", "indicator"):
            M = getattr(net.csr, name)
            assert isinstance(M, sp.csr_array), name
            assert not (M.data.flags.writeable or M.indices.flags.writeable
                        or M.indptr.flags.writeable), name
            assert getattr(net.csr, name) is M                     # cached
        np.testing.assert_array_equal(net.csr.laplacian.toarray(), ref_laplacian(small_W))
        np.testing.assert_allclose(net.csr.quotient_adjacency.toarray(),
                                   ref_alpha(small_W, [[0, 1], [2, 3]]))
        H = net.csr.indicator.toarray()
        np.testing.assert_array_equal(H, [[1, 0], [1, 0], [0, 1], [0, 1]])
        np.testing.assert_allclose(net.csr.cluster_in_weights.toarray(), small_W @ H)
        # fresh copies: modifying one touches neither the network nor its csr
        for name in ("laplacian", "quotient_adjacency", "quotient_laplacian",
                     "cluster_in_weights", "reduced_laplacian"):
            M = getattr(net, name)
            before = as_dense(getattr(net, name)).copy()
            if sp.issparse(M):
                M.data[:] = 99.0
            else:
                M[...] = 99.0
            np.testing.assert_array_equal(as_dense(getattr(net, name)), before)
        np.testing.assert_array_equal(net.csr.laplacian.toarray(), ref_laplacian(small_W))
        if sparse:
            W = net.adjacency
            W.data[:] = 5.0
            np.testing.assert_array_equal(as_dense(net.adjacency), small_W)
        else:
            with pytest.raises(ValueError):                        # read-only copy
                net.adjacency[0, 0] = 99.0

    def test_caller_arrays_untouched(self, small_W):
        A = small_W.copy()
        labels = np.array([0, 0, 1, 1])
        net = ClusteredNetwork(A, labels, convention="in")
        A[0, 1] = 7.0
        labels[0] = 1
        assert net.adjacency[0, 1] == 1.0 and net.labels[0] == 0

    def test_trivial_clusterings(self, small_W):
        for clusters in ([[0, 1, 2, 3]], [[0], [1], [2], [3]]):
            with pytest.raises(ClusteringError, match="allow_trivial"):
                ClusteredNetwork(small_W, clusters)
            assert ClusteredNetwork(small_W, clusters, allow_trivial=True, convention="in").n_agents == 4

    def test_with_clusters_keeps_graph_names_and_eep_tol(self, small_W):
        net = ClusteredNetwork(small_W, [0, 0, 1, 1], nodes="pqrs", eep_tol=1e-4, convention="in")
        other = net.with_clusters([["p", "r"], ["q", "s"]])
        assert other.nodes == net.nodes and other.eep_tol == 1e-4
        assert other.clusters == (('p', 'r'), ('q', 's'))
        assert other.cluster_positions == ((0, 2), (1, 3))
        np.testing.assert_array_equal(as_dense(other.adjacency), small_W)
        assert net.with_clusters([0, 0, 1, 1], eep_tol=0.0).eep_tol == 0.0

    def test_plot_delegates_to_plotting(self, small_W, monkeypatch):
        calls = []

        def fake(net, ax=None, **kw):
            calls.append((net, ax, kw))
            return "drawn"

        monkeypatch.setattr(gcons_control.plotting, "plot_network", fake)
        net = ClusteredNetwork(small_W, [[0, 1], [2, 3]], convention="in")
        assert net.plot("AX", one_based=True) == "drawn"
        assert calls == [(net, "AX", {"one_based": True})]

    def test_class_holds_data_only(self):
        # the size rule: no class over about 400 lines
        lines, _ = inspect.getsourcelines(ClusteredNetwork)
        assert len(lines) <= 440          # incl. the edge-direction lines and convention=
        public = [m for m in vars(ClusteredNetwork) if not m.startswith("_")]
        assert "refine" not in public and "quotient_zero_eigenvalue_count" not in public
