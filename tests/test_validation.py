"""Bad input: every rejection is a typed error from gcons_control.exceptions
(a ValueError/TypeError subclass) that names the argument; trivial
clusterings; the caller's arrays are never modified."""

from contextlib import contextmanager

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp

from gcons_control import ClusteredNetwork, analyze
from gcons_control.exceptions import (
    ParameterError,
    DimensionError,
    GconsError,
    ParameterTypeError,
    NotEquitableError,
    ClusteringError,
)
from gcons_control.graph import spectral
from tests.references import REF_CASES, as_dense, ref_laplacian

C2 = [[0, 1], [2, 3]]


def W4():
    return np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])


@contextmanager
def raises(exc, *tokens):
    """Like pytest.raises(exc), and the error is a GconsError and a
    ValueError/TypeError whose message contains every token."""
    with pytest.raises(exc) as info:
        yield info
    e = info.value
    assert isinstance(e, GconsError), type(e)
    assert isinstance(e, (ValueError, TypeError)), type(e)
    for t in tokens:
        assert t in str(e), (t, str(e))


# ---------------------------------------------------------------------------
# adjacency
# ---------------------------------------------------------------------------
class TestAdjacency:
    @pytest.mark.parametrize("A, token", [
        (np.zeros((2, 3)), "(2, 3)"),
        (np.zeros(4), "2-D"),
        (np.zeros((2, 2, 2)), "2-D"),
        (np.zeros((0, 0)), "at least one node"),
        ([[0, 1], [1]], "adjacency"),
    ])
    def test_shape(self, A, token):
        with raises(ParameterError, "adjacency", token):
            ClusteredNetwork(A, [0, 1])

    def test_sparse_shape(self):
        with raises(ParameterError, "adjacency", "(3, 4)"):
            ClusteredNetwork(sp.csr_array(np.ones((3, 4))), [0, 1, 1])

    @pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
    @pytest.mark.parametrize("sparse", [False, True])
    def test_nan_inf(self, bad, sparse):
        A = W4()
        A[2, 0] = bad
        with raises(ParameterError, "adjacency", "NaN or infinite"):
            ClusteredNetwork(sp.csr_array(A) if sparse else A, C2)

    @pytest.mark.parametrize("sparse", [False, True])
    def test_negative(self, sparse):
        A = W4()
        A[2, 0] = -0.5
        with raises(ParameterError, "adjacency", "negative", "-0.5"):
            ClusteredNetwork(sp.csr_array(A) if sparse else A, C2)

    @pytest.mark.parametrize("sparse", [False, True])
    def test_self_loops_rejected_by_default(self, sparse):
        A = W4()
        A[1, 1] = 2.0
        A[3, 3] = 1.0
        with raises(ParameterError, "adjacency", "self-loop", "1, 3", "self_loops='ignore'"):
            ClusteredNetwork(sp.csr_array(A) if sparse else A, C2)

    @pytest.mark.parametrize("sparse", [False, True])
    def test_self_loops_ignored(self, sparse):
        A = W4()
        A[1, 1] = 2.0
        A[2, 2] = 7.0
        given = sp.csr_array(A) if sparse else A
        copy = given.copy()
        net = ClusteredNetwork(given, C2, self_loops="ignore", convention="in")
        np.testing.assert_array_equal(as_dense(net.laplacian), ref_laplacian(W4()))
        np.testing.assert_array_equal(np.diag(as_dense(net.adjacency)), 0.0)
        np.testing.assert_array_equal(net.in_degree, W4().sum(axis=1))
        base = ClusteredNetwork(W4(), C2, convention="in")
        np.testing.assert_array_equal(net.reduced_laplacian, base.reduced_laplacian)
        assert net.spanning_forest_size() == base.spanning_forest_size()
        np.testing.assert_array_equal(as_dense(given), as_dense(copy))   # untouched

    def test_self_loops_bad_value(self):
        with pytest.raises(ValueError, match="self_loops"):
            ClusteredNetwork(W4(), C2, self_loops="drop")

    @pytest.mark.parametrize("A", [
        W4().astype(complex),
        W4().astype(str),
        np.array([[None, 1], [1, None]], dtype=object),
        sp.csr_array(W4().astype(complex)),
    ], ids=["complex", "str", "object", "sparse-complex"])
    def test_dtype(self, A):
        with raises(ParameterError, "adjacency", "dtype"):
            ClusteredNetwork(A, [0, 0, 1, 1] if A.shape[0] == 4 else [0, 1],
                             allow_trivial=True)

    @pytest.mark.parametrize("A", [None, "W", b"W"])
    def test_not_an_array(self, A):
        with raises(ParameterTypeError, "adjacency"):
            ClusteredNetwork(A, C2)

    def test_accepted_dtypes(self):
        for A in (W4() > 0, (W4() * 2).astype(np.int64), W4().astype(np.float32),
                  W4().tolist()):
            net = ClusteredNetwork(A, C2, eep_tol=1e-6, convention="in")
            assert net.adjacency.dtype == np.float64


# ---------------------------------------------------------------------------
# clusters
# ---------------------------------------------------------------------------
class TestClusters:
    @pytest.mark.parametrize("clusters, tokens", [
        ([[0, 1], [1, 2, 3]], ("overlap", "[1]")),
        ([[0, 1, 1], [2, 3]], ("overlap", "[1]")),
        ([[0, 1], [2]], ("miss", "[3]")),
        ([[0, 1], [2, 3, 4]], ("do not exist", "[4]")),
        ([[0, 1], [-1, 2, 3]], ("do not exist", "[-1]")),
        ([[0, 1], [], [2, 3]], ("clusters[1]", "empty")),
        ([0, 0, 1], ("one label per agent", "(4)", "3")),
        ([0, 0, 1, 1, 1], ("one label per agent", "5")),
        ([[0, 1], [2, 3.5]], ("clusters[1]", "integer")),
        ([["a", "b"], ["c", "d"]], ("clusters[0]", "integer")),
        ([[[0, 1]], [[2, 3]]], ("clusters[0]", "flat")),
        ([], ("empty",)),
        (None, ("clusters",)),
        ("0011", ("clusters",)),
        ({0: 0, 1: 0, 2: 1}, ("mapping", "no label")),
        ({"X": [0, 1], 2: 1}, ("mixes the two mapping forms",)),
        (5, ("clusters", "sequence")),
        ([[0, 1], 2, 3], ("mixes labels and clusters",)),
        ([[0], [1], {}, [2, 3]], ("clusters[2]", "empty")),
        ([0, [1], 1, 1], ("mixes labels and clusters",)),
    ])
    def test_bad_clusters(self, clusters, tokens):
        with raises(ClusteringError, "cluster", *tokens):
            ClusteredNetwork(W4(), clusters)

    def test_partition_forms_accepted(self):
        for clusters in ([(0, 1), (2, 3)], ((3, 2), [1, 0]), np.array([[0, 1], [2, 3]]),
                         [np.array([2, 3]), np.array([0, 1])], [[0.0, 1.0], [2.0, 3.0]],
                         [range(2), range(2, 4)]):
            net = ClusteredNetwork(W4(), clusters, convention="in")
            assert sorted(map(sorted, net.clusters)) == [[0, 1], [2, 3]]
            assert net.is_equitable()

    def test_trivial_single_cluster(self):
        with raises(ClusteringError, "single cluster", "allow_trivial=True"):
            ClusteredNetwork(W4(), [[0, 1, 2, 3]])
        with raises(ClusteringError, "single cluster"):
            ClusteredNetwork(W4(), [7, 7, 7, 7])
        assert issubclass(ClusteringError, ClusteringError)
        net = ClusteredNetwork(W4(), [[0, 1, 2, 3]], allow_trivial=True)
        Lq = as_dense(net.quotient_laplacian)
        assert Lq.shape == (1, 1) and Lq[0, 0] == 0.0                 # 1 x 1 zero
        assert net.reduced_laplacian.shape == (3, 3)                   # L - 1
        assert net.quotient_spanning_forest_size() == 1
        assert net.is_equitable()
        # one cluster: group consensus = global consensus = one spanning tree
        assert net.is_consensusable() is (net.spanning_forest_size() == 1)
        ev = np.linalg.eigvals(net.reduced_laplacian)
        full = np.linalg.eigvals(ref_laplacian(W4()))
        np.testing.assert_allclose(np.sort(ev.real), np.sort(full.real)[1:], atol=1e-12)

    def test_trivial_all_singletons(self):
        with raises(ClusteringError, "all-singleton", "allow_trivial=True"):
            ClusteredNetwork(W4(), [[0], [1], [2], [3]])
        with raises(ClusteringError, "all-singleton"):
            ClusteredNetwork(W4(), [0, 1, 2, 3])
        for A in (W4(), sp.csr_array(W4())):
            net = ClusteredNetwork(A, [[0], [1], [2], [3]], allow_trivial=True, convention="in")
            assert net.reduced_laplacian.shape == (0, 0)                # 0 x 0 L-hat
            assert net.reduced_laplacian_sparse().shape == (0, 0)
            assert net.nonrepresentatives.size == 0
            # the quotient is the graph itself
            np.testing.assert_allclose(as_dense(net.quotient_laplacian), ref_laplacian(W4()))
            assert net.is_equitable() and net.is_consensusable()        # vacuously
            assert net.spanning_forest_size() == net.quotient_spanning_forest_size()
            assert spectral.min_re_reduced_eigenvalue(net).value == np.inf
            assert spectral.zero_eigenvalue_count(net, which="reduced") == 0
            tr = net.lemma2_transform()
            np.testing.assert_allclose(as_dense(tr.block_triangular), ref_laplacian(W4()))
            analyze(net)

    def test_single_node(self):
        with raises(ClusteringError):
            ClusteredNetwork(np.zeros((1, 1)), [[0]])
        net = ClusteredNetwork(np.zeros((1, 1)), [[0]], allow_trivial=True)
        assert net.spanning_forest_size() == 1 and net.reduced_laplacian.shape == (0, 0)


# ---------------------------------------------------------------------------
# networkx and from_edges
# ---------------------------------------------------------------------------
class TestConstructors:
    def _digraph(self):
        G = nx.DiGraph()
        G.add_weighted_edges_from([(0, 1, 1), (1, 0, 1), (0, 2, .5), (1, 3, .5),
                                   (2, 3, 1), (3, 2, 1)])
        return G

    def test_undirected(self):
        with raises(ParameterTypeError, "undirected", "to_directed"):
            ClusteredNetwork.from_networkx(nx.Graph(self._digraph()), C2)

    @pytest.mark.parametrize("cls", [nx.MultiDiGraph, nx.MultiGraph])
    def test_multigraph(self, cls):
        with raises(ParameterTypeError, "multigraph"):
            ClusteredNetwork.from_networkx(cls(self._digraph()), C2)

    def test_not_a_graph(self):
        with raises(ParameterTypeError, "G", "DiGraph"):
            ClusteredNetwork.from_networkx(W4(), C2)
        with raises(ParameterTypeError, "no nodes"):
            ClusteredNetwork.from_networkx(nx.DiGraph(), C2)

    def test_cluster_attribute_missing(self):
        G = self._digraph()
        nx.set_node_attributes(G, {0: "a", 1: "a", 2: "b"}, "c")
        with raises(ClusteringError, "'c'", "lack"):
            ClusteredNetwork.from_networkx(G, "c")
        with raises(ClusteringError, "mapping", "no label"):
            ClusteredNetwork.from_networkx(G, {0: 0, 1: 0, 2: 1})
        with raises(ClusteringError, "not in the graph", "'x'"):
            ClusteredNetwork.from_networkx(G, [[0, 1], [2, "x"]])

    def test_networkx_self_loop(self):
        G = self._digraph()
        G.add_edge(2, 2, weight=3.0)
        with raises(ParameterError, "self-loop"):
            ClusteredNetwork.from_networkx(G, C2)
        net = ClusteredNetwork.from_networkx(G, C2, self_loops="ignore")
        np.testing.assert_allclose(as_dense(net.laplacian), ref_laplacian(W4()))

    @pytest.mark.parametrize("src, dst, tokens", [
        ([0, 1, 4], [1, 0, 2], ("sources", "range(n_agents=4)", "4")),
        ([0, 1, 2], [1, 0, 9], ("targets", "range(n_agents=4)", "9")),
        ([0, -1, 2], [1, 0, 3], ("sources", "-1")),
        ([0, 1, 2], [1, -2, 3], ("targets", "-2")),
    ])
    def test_from_edges_out_of_range(self, src, dst, tokens):
        with raises(ParameterError, *tokens):
            ClusteredNetwork.from_edges(src, dst, None, C2, n_agents=4)

    def test_from_edges_other_errors(self):
        with raises(DimensionError, "sources and targets", "2", "3"):
            ClusteredNetwork.from_edges([0, 1], [1, 0, 2], None, C2)
        with raises(DimensionError, "weights", "length 2"):
            ClusteredNetwork.from_edges([0, 1], [1, 0], [1.0], C2)
        with raises(ParameterError, "sources", "integer"):
            ClusteredNetwork.from_edges([0, 1.5], [1, 0], None, C2)
        with raises(DimensionError, "targets", "1-D"):
            ClusteredNetwork.from_edges([0, 1], [[1, 0]], None, C2)
        with raises(ParameterError, "weights", "real"):
            ClusteredNetwork.from_edges([0, 1], [1, 0], ["a", "b"], C2)
        with raises(ParameterError, "negative"):
            ClusteredNetwork.from_edges([0, 1], [1, 0], [1.0, -1.0], C2)
        with raises(ClusteringError, "clusters"):
            ClusteredNetwork.from_edges([0, 1], [1, 0], None, None)

    def test_from_edges_isolated_nodes_in_partition(self):
        # nodes 2 and 3 have no edge; the partition names them
        net = ClusteredNetwork.from_edges([0], [1], None, [[0, 1], [2, 3]])
        assert net.n_agents == 4 and net.spanning_forest_size() == 3
        net = ClusteredNetwork.from_edges([0], [1], None, [0, 0, 1, 1])
        assert net.n_agents == 4
        # repeated edges are summed
        net = ClusteredNetwork.from_edges([0, 0, 1], [1, 1, 0], [0.25, 0.5, 1.0],
                                          [[0, 1], [2, 3]])
        assert as_dense(net.adjacency)[1, 0] == 0.75

    @pytest.mark.parametrize("tol", [-1e-9, np.nan, np.inf])
    def test_bad_tol_value(self, tol):
        with pytest.raises(ValueError, match="eep_tol"):
            ClusteredNetwork(W4(), C2, eep_tol=tol)

    @pytest.mark.parametrize("tol", ["1e-9", True, [1e-9]])
    def test_bad_tol_type(self, tol):
        with pytest.raises(TypeError, match="eep_tol"):
            ClusteredNetwork(W4(), C2, eep_tol=tol)


# ---------------------------------------------------------------------------
# the caller's arrays are never modified
# ---------------------------------------------------------------------------
def _exercise(net):
    """Call every public method / property of the graph layer."""
    out = [net.adjacency, net.laplacian, net.quotient_laplacian, net.quotient_adjacency,
           net.quotient_graph(), net.is_equitable(), net.reduced_laplacian,
           net.reduced_laplacian_sparse(), net.reduced_laplacian_operator() @ np.ones(
               net.nonrepresentatives.size), net.lemma2_transform(),
           net.spanning_forest_size(), net.quotient_spanning_forest_size(),
           net.zero_eigenvalue_count(), net.zero_eigenvalue_count(which="quotient"),
           net.zero_eigenvalue_count(method="algebraic"), net.has_cluster_spanning_trees(),
           net.unspanned_clusters(), net.is_weakly_connected(), net.reaches(),
           net.cluster_in_weights, net.in_degree, net.labels, net.clusters,
           net.representatives, net.nonrepresentatives, net.cluster_order,
           spectral.eigenvalues(net), spectral.eigenvalues(net, "quotient"),
           spectral.lambda_underline(net), analyze(net), repr(net),
           net.with_clusters(net.labels.tolist())]
    try:
        net.check_equitable()
        out += [spectral.eigenvalues(net, "reduced"), spectral.min_re_reduced_eigenvalue(net)]
        if net.is_consensusable():
            out += [net.final_state_matrix(), net.final_state_factors(),
                    net.final_state_groups()]
    except NotEquitableError:
        pass
    return out


class TestNoMutation:
    @pytest.mark.parametrize("fmt", ["dense", "int", "csr", "csc", "coo", "lil"])
    @pytest.mark.parametrize("case", [0, 2, 3])
    def test_caller_arrays_untouched(self, fmt, case):
        W = REF_CASES[case].W.copy()
        clusters = [list(c) for c in REF_CASES[case].clusters]
        clusters_copy = [list(c) for c in clusters]
        if fmt == "dense":
            A = W
        elif fmt == "int":
            A = (W * 4).astype(np.int64)
        else:
            A = getattr(sp, f"{fmt}_array")(W)
        if fmt == "coo":   # non-canonical: duplicates and an explicit zero
            r, c = np.nonzero(W)
            A = sp.coo_array((np.r_[W[r, c] / 2, W[r, c] / 2, 0.0],
                              (np.r_[r, r, 0], np.r_[c, c, 1])), shape=W.shape)
        before = A.copy()
        raw = {k: getattr(A, k).copy() for k in ("data", "row", "col", "indices", "indptr")
               if hasattr(A, k) and isinstance(getattr(A, k), np.ndarray)}
        net = ClusteredNetwork(A, clusters, convention="in")
        _exercise(net)
        np.testing.assert_array_equal(as_dense(A), as_dense(before))
        for k, v in raw.items():
            np.testing.assert_array_equal(getattr(A, k), v, err_msg=k)
        assert clusters == clusters_copy

    def test_non_equitable_untouched(self):
        W = np.zeros((5, 5))
        W[0, 1] = W[1, 0] = W[2, 3] = W[3, 4] = W[4, 2] = 1.0
        W[2, 0] = 0.5
        W[4, 1] = 0.9
        A = sp.csr_array(W)
        before = A.copy()
        _exercise(ClusteredNetwork(A, [[0, 1], [2, 3, 4]]))
        np.testing.assert_array_equal(A.toarray(), before.toarray())

    def test_self_loop_input_untouched(self):
        W = W4()
        W[0, 0] = 5.0
        before = W.copy()
        S = sp.csr_array(W)
        sbefore = S.copy()
        _exercise(ClusteredNetwork(W, C2, self_loops="ignore", convention="in"))
        _exercise(ClusteredNetwork(S, C2, self_loops="ignore"))
        np.testing.assert_array_equal(W, before)
        np.testing.assert_array_equal(S.toarray(), sbefore.toarray())

    def test_adjacency_is_read_only_copy(self):
        W = W4()
        net = ClusteredNetwork(W, C2, convention="in")
        A = net.adjacency
        assert isinstance(A, np.ndarray) and not A.flags.writeable
        with pytest.raises(ValueError):
            A[0, 0] = 1.0
        assert not np.shares_memory(A, W)
        W[2, 0] = 100.0                              # later edits by the caller
        assert net.adjacency[2, 0] == 0.5            # do not leak in
        assert net.laplacian[2, 2] == 1.5
        with pytest.raises(ValueError):
            net.labels[0] = 1
        # a returned dense Laplacian is the caller's to modify
        L = net.laplacian
        L[0, 0] = 42.0
        assert net.laplacian[0, 0] == 1.0

    def test_sparse_adjacency_is_a_sealed_copy(self):
        # a canonical float64 csr_array, which the network could read in place
        S = sp.csr_array(W4())
        net = ClusteredNetwork(S, C2)
        A = net.csr.adjacency
        for mine, theirs in zip((A.data, A.indices, A.indptr), (S.data, S.indices, S.indptr)):
            assert not np.shares_memory(mine, theirs)
            assert theirs.flags.writeable                    # the caller's flags untouched
            for target in (mine, mine.base):
                if isinstance(target, np.ndarray):
                    with pytest.raises(ValueError):
                        target.setflags(write=True)
        S.data[:] = 7.0                                      # later edits by the caller
        np.testing.assert_array_equal(net.adjacency.toarray(), W4())

    def test_sealing_copies_what_someone_else_holds(self):
        from gcons_control._results import read_only

        held = np.arange(6.0)
        view = held[:]                       # a whole view whose buffer the caller keeps
        out = read_only(view)
        assert not np.shares_memory(out, held) and held.flags.writeable
        fresh = sp.csr_array((np.arange(1.0, 4.0), np.array([0, 1, 2]), np.array([0, 3])),
                             shape=(1, 3))
        address = fresh.data.__array_interface__["data"][0]
        read_only(fresh)                     # nothing else holds its buffers: no copy
        assert fresh.data.__array_interface__["data"][0] == address
        assert not fresh.data.flags.writeable


@pytest.mark.parametrize("bad", ["x", None, 1 + 2j, [1.0]])
def test_from_networkx_rejects_non_numeric_weights(bad):
    import networkx as nx

    G = nx.DiGraph()
    G.add_edge("a", "b", weight=bad)
    G.add_edge("b", "a", weight=1.0)
    with pytest.raises(ParameterError, match=r"edge 'a' -> 'b' has weight="):
        ClusteredNetwork.from_networkx(G, [["a"], ["b"]], allow_trivial=True)


# ---------------------------------------------------------------------------
# a non-network where a ClusteredNetwork is expected
# ---------------------------------------------------------------------------

_OSC = (np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]]),
        np.array([[0.4, 1.4]]))


def _protocol_calls():
    from gcons_control import (
        closed_loop,
        closed_loop_operator,
        consensus_groups,
        error_system,
        predicted_trajectory,
        random_initial_state,
        simulate,
    )

    A, B, K = _OSC
    return [
        ("closed_loop", lambda net: closed_loop(A, B, K, net, 1.0)),
        ("error_system", lambda net: error_system(A, B, K, net, 1.0)),
        ("closed_loop_operator", lambda net: closed_loop_operator(A, B, K, net, 1.0)),
        ("simulate", lambda net: simulate(A, B, K, net, 1.0, [0.0, 1.0], np.zeros(8))),
        ("predicted_trajectory", lambda net: predicted_trajectory(A, net, [0.0, 1.0],
                                                                  np.zeros(8))),
        ("random_initial_state", lambda net: random_initial_state(net, 2)),
        ("consensus_groups", lambda net: consensus_groups(np.zeros((4, 2)), net)),
    ]


@pytest.mark.parametrize("name,call", _protocol_calls(), ids=lambda x: x if isinstance(x, str) else "")
def test_a_non_network_is_a_type_error_naming_clustered_network(name, call):
    from gcons_control.exceptions import ParameterTypeError

    with raises(ParameterTypeError, "ClusteredNetwork(adjacency, clusters) first",
                "numpy.ndarray"):
        call(W4())
    with raises(ParameterTypeError, "ClusteredNetwork(adjacency, clusters) first"):
        call(sp.csr_array(W4()))
    G = nx.DiGraph()
    G.add_weighted_edges_from([(0, 1, 1.0), (1, 0, 1.0)])
    with raises(ParameterTypeError, "ClusteredNetwork.from_networkx",
                "networkx.classes.digraph.DiGraph"):
        call(G)
    with raises(ParameterTypeError, "net must be a gcons_control.ClusteredNetwork, got str"):
        call("paper")


# ---------------------------------------------------------------------------
# one rule per kind of argument: every layer refuses the same inputs alike
# ---------------------------------------------------------------------------

def _paper_system():
    import gcons_control as gc

    A, B = gc.harmonic_oscillator()
    return gc.paper_network(), A, B, np.array([[0.41421356, 1.35219345]])


@pytest.mark.parametrize("delta,exc", [("2.5", "type"), (True, "type"), (np.bool_(True), "type"),
                                       (0.0, "value"), (-1.0, "value"), (np.inf, "value"),
                                       (np.nan, "value")])
def test_delta_is_refused_alike_by_analysis_and_plotting(delta, exc):
    """A str is text and a bool a switch, never a coupling strength: the
    pole figure, the overlay figure and the modal analysis refuse them with
    the same error class and message."""
    import matplotlib

    matplotlib.use("Agg")
    import gcons_control as gc
    from gcons_control.exceptions import ParameterError, ParameterTypeError
    from gcons_control.plotting import plot_spectrum

    net, A, B, K = _paper_system()
    cls = ParameterTypeError if exc == "type" else ParameterError
    messages = []
    for call in (lambda: gc.modal_stability(A, B, K, net, delta),
                 lambda: plot_spectrum(net, delta=delta),
                 lambda: plot_spectrum(net, delta=delta, A=A, B=B, K=K)):
        with raises(cls, "delta") as info:
            call()
        messages.append(str(info.value))
    assert len(set(messages)) == 1, messages


def test_a_numpy_scalar_delta_is_a_number_everywhere():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import gcons_control as gc
    from gcons_control.plotting import plot_spectrum

    net, A, B, K = _paper_system()
    for delta in (np.float32(1.5), np.array(1.5), 2):
        assert gc.modal_stability(A, B, K, net, delta).delta == float(delta)
        plt.close(plot_spectrum(net, delta=delta).figure)


@pytest.mark.parametrize("value", [1, 0, "yes", None, 1.0])
def test_switches_take_only_true_or_false(value):
    """``progress`` and the generators' switches share one rule (1 and 0
    are integers, not switches)."""
    from gcons_control import random_equitable_network
    from gcons_control.exceptions import ParameterTypeError

    net = ClusteredNetwork(W4(), C2, convention="in")
    with raises(ParameterTypeError, "progress"):
        analyze(net, progress=value)
    with raises(ParameterTypeError, "shuffle"):
        random_equitable_network(2, 3, shuffle=value, seed=0)


@pytest.mark.parametrize("value,exc", [(2.0, "type"), (True, "type"), ("2", "type"),
                                       (0, "value"), (-3, "value")])
def test_counts_share_one_integer_rule(value, exc):
    """A sweep's chunksize and a generator's degree: a float, a bool or a
    str is a TypeError, a count below the minimum a ValueError."""
    from gcons_control import random_equitable_network, sweep
    from gcons_control.exceptions import ParameterError, ParameterTypeError

    cls = ParameterTypeError if exc == "type" else ParameterError
    with raises(cls, "chunksize"):
        sweep(len, [{"x": 1}], executor="serial", chunksize=value, progress=False)
    with raises(cls, "inter_degree"):
        random_equitable_network(2, 3, inter_degree=value, seed=0)
    if value != 0:                       # max_workers=None is allowed, 0 is not
        with raises(cls, "max_workers"):
            sweep(len, [{"x": 1}], executor="thread", max_workers=value, progress=False)


def test_choices_are_refused_with_one_message():
    """An unknown method of the protocol layer and an unknown option of the
    generators: the same ParameterError wording, listing the choices."""
    import gcons_control as gc
    from gcons_control import random_equitable_network
    from gcons_control.exceptions import ParameterError

    net, A, B, K = _paper_system()
    with raises(ParameterError, "method must be one of 'auto', 'dense', 'sparse'; got 'eig'"):
        gc.modal_stability(A, B, K, net, 1.0, method="eig")
    with raises(ParameterError, "spanning must be one of 'tree', 'cycle'; got 'ring'"):
        random_equitable_network(2, 3, spanning="ring", seed=0)


@pytest.mark.parametrize("tol", ["1e-9", True])
def test_tolerances_refuse_text_and_switches(tol):
    from gcons_control.exceptions import ParameterTypeError

    with raises(ParameterTypeError, "eep_tol"):
        ClusteredNetwork(W4(), C2, eep_tol=tol)


def test_tolerances_accept_a_zero_dimensional_array():
    net = ClusteredNetwork(W4(), C2, eep_tol=np.array(1e-6), convention="in")
    assert net.is_equitable()
