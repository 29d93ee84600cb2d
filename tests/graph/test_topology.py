"""gcons_control.graph.topology: Lemma 1 (forest counts), cluster spanning
trees (Sec. II-B), weak connectivity, Theorems 1-2 and Proposition 1.

Combinatorial answers are checked against hand-made graphs whose answers are
known by construction and against brute force (networkx) on random graphs;
algebraic answers (zero-eigenvalue counts) against the combinatorial ones.
"""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given

from gcons_control import ClusteredNetwork, topology
from tests.references import (
    PROPERTY_SETTINGS,
    REF_CASES,
    equitable_lifts,
    large_equitable_sparse,
    random_digraph,
    random_equitable_lift,
    ref_alpha,
    ref_digraph,
    ref_forest_size,
    ref_unspanned,
)


# ---------------------------------------------------------------------------
# topology module: direction conventions (csgraph reads (i, j) as i -> j)
# ---------------------------------------------------------------------------
class TestTopologyModule:
    def test_reachable_follows_edge_direction(self):
        W = np.zeros((4, 4))
        W[1, 0] = W[2, 1] = 1.0        # 0 -> 1 -> 2; node 3 isolated
        assert topology.reachable_mask(W, 0).tolist() == [True, True, True, False]
        assert topology.reachable_mask(W, 2).tolist() == [False, False, True, False]
        assert topology.reachable_mask(sp.csr_array(W), 1).tolist() == [False, True, True, False]

    def test_source_components(self):
        W = np.zeros((5, 5))
        W[0, 1] = W[1, 0] = 1.0        # {0, 1} strongly connected, a source
        W[2, 1] = 1.0                  # 1 -> 2
        W[3, 4] = 1.0                  # 4 -> 3: {4} is a source
        n, labels = topology.strong_components(W)
        assert n == 4 and labels[0] == labels[1]
        src = topology.source_components(W, labels, n)
        assert sorted(src.nonzero()[0].tolist()) == sorted({labels[0], labels[4]})
        assert topology.spanning_forest_size(W) == 2 == ref_forest_size(W)
        assert topology.spanning_forest_size(W.T) == 2     # 2 and 3 are the sources of W.T
        assert topology.spanning_forest_size(np.zeros((3, 3))) == 3

    def test_reaching_source_counts(self):
        W = np.zeros((4, 4))
        W[2, 0] = W[2, 1] = W[3, 2] = 1.0     # 0 -> 2 <- 1, 2 -> 3
        n, labels = topology.strong_components(W)
        src = topology.source_components(W, labels, n)
        counts, masks, sources = topology.reaching_source_counts(W, labels, src)
        assert counts.tolist() == [1, 1, 2, 2]
        reached = sorted(tuple(np.flatnonzero(m)) for m in masks)
        assert reached == [(0, 2, 3), (1, 2, 3)]

    @pytest.mark.parametrize("seed", range(5))
    def test_forest_size_random_digraphs(self, seed):
        rng = np.random.default_rng(seed)
        W = random_digraph(rng, 40, p=[0.01, 0.03, 0.05, 0.1, 0.3][seed])
        assert topology.spanning_forest_size(W) == ref_forest_size(W)


# ---------------------------------------------------------------------------
# hand-made reference graphs
# ---------------------------------------------------------------------------
class TestReferenceCases:
    def test_forest_counts(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        assert net.spanning_forest_size() == ref_case.forest == ref_forest_size(ref_case.W)
        assert net.quotient_spanning_forest_size() == ref_case.quotient_forest
        assert ref_forest_size(ref_alpha(ref_case.W, ref_case.clusters)) == ref_case.quotient_forest

    @pytest.mark.parametrize("method", ["combinatorial", "algebraic"])
    def test_lemma1_zero_eigenvalues(self, ref_case, method):
        net = ClusteredNetwork(sp.csr_array(ref_case.W), ref_case.clusters)
        assert net.zero_eigenvalue_count(method=method) == ref_case.forest
        assert net.zero_eigenvalue_count(which="quotient", method=method) \
            == ref_case.quotient_forest
        assert net.zero_eigenvalue_count(which="reduced", method=method) \
            == ref_case.forest - ref_case.quotient_forest
        # hand spectrum agrees
        assert sum(abs(x) < 1e-12 for x in ref_case.spectrum) == ref_case.forest

    def test_network_functions(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        assert topology.forest_sizes(net) == (ref_case.forest, ref_case.quotient_forest)
        assert topology.unspanned_clusters(net) == ref_case.unspanned
        c = topology.condensation(net)
        import networkx as nx
        sccs = list(nx.strongly_connected_components(ref_digraph(ref_case.W)))
        assert c.n_components == len(sccs)
        for comp in sccs:                              # same partition as networkx
            assert len({int(c.labels[v]) for v in comp}) == 1
        assert int(c.is_source.sum()) == ref_case.forest
        q = topology.quotient_condensation(net)
        assert int(q.is_source.sum()) == ref_case.quotient_forest
        weak = nx.number_weakly_connected_components(ref_digraph(ref_case.W))
        assert topology.weak_component_count(net) == weak
        fresh = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        assert topology.is_weakly_connected(fresh) is (weak == 1)

    def test_cluster_spanning_trees(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        assert net.has_cluster_spanning_trees() is ref_case.cluster_spanning
        assert net.unspanned_clusters() == ref_case.unspanned
        assert ref_unspanned(ref_case.W, ref_case.clusters) == ref_case.unspanned

    def test_consensusable(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        assert net.is_consensusable() is ref_case.consensusable
        # Theorem 1 and Theorem 2 / Proposition 1 agree
        assert (net.spanning_forest_size() == net.quotient_spanning_forest_size()) \
            is net.has_cluster_spanning_trees()

    def test_weak_connectivity(self):
        assert ClusteredNetwork(REF_CASES[1].W, REF_CASES[1].clusters, convention="in").is_weakly_connected()
        # two disjoint 2-cycles
        case = REF_CASES[4]
        assert not ClusteredNetwork(case.W, case.clusters).is_weakly_connected()

    @pytest.mark.parametrize("seed", range(6))
    def test_weak_components_all_shortcuts(self, seed):
        import networkx as nx
        rng = np.random.default_rng(seed)
        # several weak components, equitable: shortcut through the quotient
        lift = random_equitable_lift(rng, [2, 3, 2, 2], quotient_density=0.2,
                                     intra_density=0.8)
        for W, clusters in ((lift.W, lift.clusters),
                            (random_digraph(rng, 10, 0.1), [list(range(5)),
                                                            list(range(5, 10))])):
            net = ClusteredNetwork(W, clusters)
            ref = nx.number_weakly_connected_components(ref_digraph(W))
            assert ClusteredNetwork(W, clusters).is_weakly_connected() is (ref == 1)
            assert topology.weak_component_count(net) == ref
            assert net.is_weakly_connected() is (ref == 1)


# ---------------------------------------------------------------------------
# property-based: Lemma 1, Theorem 1 vs Proposition 1, brute-force agreement
# ---------------------------------------------------------------------------
class TestProperties:
    @PROPERTY_SETTINGS
    @given(equitable_lifts())
    def test_forest_counts_combinatorial_equals_algebraic(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        f, fq = net.spanning_forest_size(), net.quotient_spanning_forest_size()
        assert f == ref_forest_size(lift.W)
        assert fq == ref_forest_size(lift.alpha)
        assert net.zero_eigenvalue_count(method="algebraic") == f
        assert net.zero_eigenvalue_count(which="quotient", method="algebraic") == fq
        # Lemma 2: the zero eigenvalues of L-hat are the difference
        Lh = net.reduced_laplacian
        zh = int(np.sum(np.abs(np.linalg.eigvals(Lh)) <= 1e-8 * max(1, net.max_in_degree))) \
            if Lh.size else 0
        assert zh == f - fq >= 0
        assert net.zero_eigenvalue_count(which="reduced") == zh

    @PROPERTY_SETTINGS
    @given(equitable_lifts())
    def test_theorem1_equals_proposition1(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        thm1 = net.spanning_forest_size() == net.quotient_spanning_forest_size()
        cst = net.has_cluster_spanning_trees()
        assert thm1 == cst == (not ref_unspanned(lift.W, lift.clusters))
        assert net.unspanned_clusters() == ref_unspanned(lift.W, lift.clusters)
        assert net.is_consensusable() == thm1

    @PROPERTY_SETTINGS
    @given(equitable_lifts(spanning=False))
    def test_without_cluster_spanning_trees(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        assert net.unspanned_clusters()
        assert net.spanning_forest_size() > net.quotient_spanning_forest_size()
        assert not net.is_consensusable()

    def test_unspanned_clusters_not_equitable(self):
        # has_cluster_spanning_trees is purely combinatorial (no Assumption 1)
        rng = np.random.default_rng(7)
        for _ in range(20):
            W = random_digraph(rng, 12, 0.12)
            labels = rng.integers(0, 4, 12)
            labels[:4] = [0, 1, 2, 3]
            clusters = [np.flatnonzero(labels == c).tolist() for c in range(4)]
            net = ClusteredNetwork(W, clusters)
            assert net.unspanned_clusters() == ref_unspanned(W, clusters)
            assert net.spanning_forest_size() == ref_forest_size(W)


class TestRandomGraphs:
    @pytest.mark.parametrize("seed", range(4))
    def test_lemma1_random_digraphs(self, seed):
        rng = np.random.default_rng(100 + seed)
        n = [30, 60, 120, 200][seed]
        W = random_digraph(rng, n, p=1.5 / n)
        labels = np.arange(n) % 3
        net = ClusteredNetwork(sp.csr_array(W), labels.tolist(), allow_trivial=False)
        f = ref_forest_size(W)
        assert net.spanning_forest_size() == f
        assert net.zero_eigenvalue_count() == f
        assert net.zero_eigenvalue_count(method="algebraic") == f

    @pytest.mark.parametrize("seed", range(3))
    def test_lemma1_random_lifts(self, seed):
        lift = random_equitable_lift(np.random.default_rng(seed), [3] * 12 + [2] * 10,
                                     quotient_density=0.08, intra_density=0.3)
        net = ClusteredNetwork(lift.sparse(), lift.clusters)
        f, fq = ref_forest_size(lift.W), ref_forest_size(lift.alpha)
        assert net.spanning_forest_size() == f
        assert net.zero_eigenvalue_count() == f
        assert net.zero_eigenvalue_count(method="algebraic") == f
        assert net.zero_eigenvalue_count(which="quotient") == fq
        assert net.zero_eigenvalue_count(which="quotient", method="algebraic") == fq

    @pytest.mark.slow
    def test_large_sparse_topology(self):
        # speed is measured in benchmarks/bench_topology.py, not here
        W, clusters = large_equitable_sparse(3, 20_000, 5)       # 100 000 agents
        net = ClusteredNetwork(W, clusters)
        assert net.is_equitable()
        f, fq = net.spanning_forest_size(), net.quotient_spanning_forest_size()
        assert net.has_cluster_spanning_trees() == (f == fq)
        r = net.reaches()
        assert sorted(np.asarray(r.frobenius_order).tolist()) == list(range(W.shape[0]))


@pytest.mark.parametrize("seed", range(5))
def test_linked_groups_equal_networkx_components(seed):
    import networkx as nx

    from gcons_control.graph.topology import linked_groups

    rng = np.random.default_rng(seed)
    n = 12
    pairs = [tuple(p) for p in rng.integers(0, n, size=(6, 2))]
    G = nx.Graph()
    G.add_nodes_from(range(n))
    G.add_edges_from(pairs)
    expected = tuple(sorted(tuple(sorted(c)) for c in nx.connected_components(G)))
    assert linked_groups(n, pairs) == expected
    assert linked_groups(0, []) == ()


@pytest.mark.parametrize("seed", range(4))
def test_source_components_equal_networkx_condensation(seed):
    # random sparse digraphs (isolated nodes and empty rows included): the
    # source components against networkx's condensation of the edges k -> l
    import networkx as nx
    from gcons_control._components import source_components, strong_components

    rng = np.random.default_rng(seed)
    n = 80
    W = sp.random_array((n, n), density=0.02 + 0.01 * seed, random_state=rng, format="csr")
    W.setdiag(0)
    W.eliminate_zeros()
    n_comp, lab = strong_components(W)
    # any numbering of the components (not only scipy's)
    lab = rng.permutation(n_comp)[lab]
    got = source_components(W, lab, n_comp)
    G = nx.DiGraph()
    G.add_nodes_from(range(n))
    rows, cols = W.nonzero()
    G.add_edges_from(zip(cols.tolist(), rows.tolist()))          # W[l, k]: k -> l
    C = nx.condensation(G)
    ref = sorted(sorted(C.nodes[c]["members"]) for c in C if C.in_degree(c) == 0)
    mine = sorted(sorted(np.flatnonzero(lab == c).tolist()) for c in np.flatnonzero(got))
    assert mine == ref


@pytest.mark.parametrize("seed", range(3))
def test_groups_from_labels_any_label_order(seed):
    # labels in any order: groups sorted, ordered by their smallest member,
    # against a dictionary of the items of each label
    from gcons_control._grouping import groups_from_labels, sets_from_labels

    rng = np.random.default_rng(seed)
    lab = rng.integers(0, 9, 50) * 7 - 20
    by = {}
    for i, x in enumerate(lab.tolist()):
        by.setdefault(x, []).append(i)
    ref = tuple(sorted(tuple(v) for v in by.values()))
    assert groups_from_labels(lab) == ref
    flat, ptr = sets_from_labels(lab)
    assert tuple(tuple(flat[a:b].tolist()) for a, b in zip(ptr[:-1], ptr[1:])) == ref


@pytest.mark.parametrize("seed", range(4))
def test_condensation_from_cluster_pairs_equals_networkx(seed, monkeypatch):
    # clusters that are directed rings (inside one component) and clusters of
    # scattered edges, nodes shuffled: once the Assumption 1 check has found
    # the cluster pairs, G's sources are read from them and the rows they
    # cannot decide (no edge-by-edge pass over all of G); networkx's
    # condensation of the edges k -> l is the reference
    import networkx as nx

    rng = np.random.default_rng(40 + seed)
    N, c = 60, 4
    n = N * c
    perm = rng.permutation(n)
    members = perm.reshape(N, c)
    rows, cols = [], []
    for i in range(N):
        m = members[i]
        if rng.random() < 0.75:
            rows += m.tolist()
            cols += np.roll(m, 1).tolist()                  # ring: m[k-1] -> m[k]
        else:
            pick = rng.random((c, c)) < 0.3
            np.fill_diagonal(pick, False)
            r, k = np.nonzero(pick)
            rows += m[r].tolist()
            cols += m[k].tolist()
    extra = rng.integers(0, n, size=(int(n * (0.3 + 0.2 * seed)), 2))
    extra = extra[extra[:, 0] != extra[:, 1]]
    rows += extra[:, 0].tolist()
    cols += extra[:, 1].tolist()
    W = sp.csr_array((rng.uniform(0.5, 1.5, len(rows)), (rows, cols)), shape=(n, n))
    labels = np.empty(n, dtype=np.intp)
    labels[members] = np.arange(N)[:, None]
    net = ClusteredNetwork(W, labels.tolist())
    net.is_equitable()                                          # the pairs
    assert net.csr.computed("pair_in_weights")

    def no_full_pass(*args, **kwargs):
        raise AssertionError("G's edges read one by one")
    monkeypatch.setattr(topology, "source_components", no_full_pass)
    c_net = topology.condensation(net)

    G = nx.DiGraph()
    G.add_nodes_from(range(n))
    r, k = net.csr.adjacency.nonzero()
    G.add_edges_from(zip(k.tolist(), r.tolist()))               # W[l, k]: k -> l
    C = nx.condensation(G)
    assert c_net.n_components == C.number_of_nodes()
    parts = sorted(sorted(np.flatnonzero(c_net.labels == q).tolist())
                   for q in range(c_net.n_components))
    assert parts == sorted(sorted(C.nodes[q]["members"]) for q in C)
    ref = sorted(sorted(C.nodes[q]["members"]) for q in C if C.in_degree(q) == 0)
    mine = sorted(sorted(np.flatnonzero(c_net.labels == q).tolist())
                  for q in np.flatnonzero(c_net.is_source))
    assert mine == ref


def test_repeated_entries_of_a_sparse_input_are_summed_before_the_search():
    # scipy's strong search never returns on a row with a repeated column:
    # the entries are summed on a copy first (the caller's matrix kept)
    n = 5
    idx = np.array([(i + 1) % n for i in range(n) for _ in (0, 1)])
    W = sp.csr_array((np.ones(2 * n), idx, np.arange(0, 2 * n + 1, 2)), shape=(n, n))
    before = W.indices.copy()
    k, lab = topology.strong_components(W)
    # one cycle (edge k -> l at W[l, k]): one component, its own source
    assert k == 1 and lab.tolist() == [0] * n
    assert topology.spanning_forest_size(W) == 1
    assert topology.source_components(W).tolist() == [True]
    assert np.array_equal(W.indices, before) and W.nnz == 2 * n
