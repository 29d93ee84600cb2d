"""gcons_control.graph.convert: networkx graphs and edge lists in and out.

Convention pinned here: a networkx edge (k, l) and an edge list entry
``sources[e] = k, targets[e] = l`` are the edge k -> l, weight
``adjacency[l, k]``.
"""

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given

from gcons_control import ClusteredNetwork
from gcons_control.exceptions import ParameterError, ClusteringError, ParameterTypeError
from tests.references import PROPERTY_SETTINGS, as_dense, equitable_lifts


def _named_graph():
    G = nx.DiGraph()
    G.add_nodes_from(["z", "a", "m", "b"])            # node order kept
    G.add_edge("z", "a", weight=2.0)                  # z -> a
    G.add_edge("a", "z", weight=2.0)
    G.add_edge("z", "m", weight=0.5)
    G.add_edge("a", "b", weight=0.5)
    G.add_edge("m", "b", weight=1.0)
    G.add_edge("b", "m", weight=1.0)
    return G


class TestFromNetworkx:
    def test_edge_k_l_lands_in_row_l(self):
        G = _named_graph()
        net = ClusteredNetwork.from_networkx(G, [["z", "a"], ["m", "b"]])
        assert net.nodes == ("z", "a", "m", "b")
        A = as_dense(net.adjacency)
        pos = {v: i for i, v in enumerate(net.nodes)}
        for u, v, d in G.edges(data=True):
            assert A[pos[v], pos[u]] == d["weight"]
        assert A.sum() == pytest.approx(7.0)
        assert net.clusters == (('z', 'a'), ('m', 'b'))        # by name
        assert net.cluster_positions == ((0, 1), (2, 3))
        assert net.is_equitable()
        # networkx's own matrix is the transpose of the paper's convention
        np.testing.assert_array_equal(nx.to_numpy_array(G, nodelist=list(G.nodes)).T, A)
        # the same network through from_edges with indices
        net2 = ClusteredNetwork.from_edges([0, 1, 0, 1, 2, 3], [1, 0, 2, 3, 3, 2],
                                           [2, 2, .5, .5, 1, 1], [[0, 1], [2, 3]])
        np.testing.assert_array_equal(as_dense(net.laplacian), as_dense(net2.laplacian))

    def test_weight_argument(self):
        G = nx.DiGraph()
        G.add_edge(0, 1, weight=3.0, w=0.5)
        G.add_edge(1, 0, weight=3.0, w=0.5)
        G.add_edge(0, 2, weight=2.0, w=0.25)
        G.add_edge(1, 3, weight=2.0, w=0.25)
        G.add_edge(2, 3, weight=1.0, w=4.0)
        G.add_edge(3, 2, weight=1.0, w=4.0)
        for weight, w20, w23 in (("weight", 2.0, 1.0), ("w", 0.25, 4.0), (None, 1.0, 1.0)):
            A = as_dense(ClusteredNetwork.from_networkx(G, [[0, 1], [2, 3]],
                                                        weight=weight).adjacency)
            assert A[2, 0] == w20 and A[2, 3] == w23 and A[0, 2] == 0

    def test_missing_weight_is_an_error_naming_attribute_and_edge(self):
        G = _named_graph()
        G.add_edge("b", "z")                        # no weight attribute
        with pytest.raises(ParameterError) as info:
            ClusteredNetwork.from_networkx(G, [["z", "a"], ["m", "b"]])
        msg = str(info.value)
        assert "'weight'" in msg and "'b' -> 'z'" in msg and "weight=None" in msg
        # another attribute name, absent everywhere
        with pytest.raises(ParameterError, match="'w'"):
            ClusteredNetwork.from_networkx(_named_graph(), [["z", "a"], ["m", "b"]],
                                           weight="w")
        # unit weights only when asked for explicitly
        net = ClusteredNetwork.from_networkx(G, [["z", "a"], ["m", "b"]], weight=None)
        assert as_dense(net.adjacency)[0, 3] == 1.0 and as_dense(net.adjacency).sum() == 7

    def test_non_real_weight(self):
        G = _named_graph()
        G["z"]["a"]["weight"] = "heavy"
        with pytest.raises(ParameterError, match="real"):
            ClusteredNetwork.from_networkx(G, [["z", "a"], ["m", "b"]])

    def test_cluster_forms(self):
        G = nx.DiGraph()
        G.add_nodes_from([(10, {"c": "x"}), (20, {"c": "y"}), (30, {"c": "x"}),
                          (40, {"c": "y"})])
        G.add_weighted_edges_from([(10, 30, 1.0), (30, 10, 1.0), (20, 40, 1.0),
                                   (40, 20, 1.0), (10, 20, .3), (30, 40, .3)])
        by_attr = ClusteredNetwork.from_networkx(G, "c")
        by_map = ClusteredNetwork.from_networkx(G, {10: 0, 30: 0, 20: 1, 40: 1})
        by_names = ClusteredNetwork.from_networkx(G, [[10, 30], [20, 40]])
        by_labels = ClusteredNetwork.from_networkx(G, ["x", "y", "x", "y"])
        for net in (by_attr, by_map, by_names, by_labels):
            assert net.nodes == (10, 20, 30, 40)
            assert net.cluster_positions == ((0, 2), (1, 3))
            assert set(net.clusters) == {(10, 30), (20, 40)}
            np.testing.assert_allclose(as_dense(net.quotient_laplacian),
                                       [[0, 0], [-.3, .3]])
        assert by_attr.cluster_names == ("x", "y")
        with pytest.raises(ClusteringError, match="attribute 'nope'"):
            ClusteredNetwork.from_networkx(G, "nope")
        with pytest.raises(ClusteringError, match="no label"):
            ClusteredNetwork.from_networkx(G, {10: 0})

    @pytest.mark.parametrize("G, match", [
        (nx.Graph([(0, 1)]), "undirected"),
        (nx.MultiDiGraph([(0, 1), (0, 1)]), "multigraph"),
        (nx.DiGraph(), "no nodes"),
        (np.eye(2), "networkx"),
    ])
    def test_wrong_graph_types(self, G, match):
        with pytest.raises(ParameterTypeError, match=match):
            ClusteredNetwork.from_networkx(G, [0, 1])


class TestToNetworkx:
    def test_round_trip_named(self):
        G = _named_graph()
        net = ClusteredNetwork.from_networkx(G, {"z": "p", "a": "p", "m": "q", "b": "q"})
        H = net.to_networkx()
        assert list(H.nodes) == ["z", "a", "m", "b"]
        assert dict(H.nodes(data="cluster")) == {"z": "p", "a": "p", "m": "q", "b": "q"}
        assert sorted(H.edges(data="weight")) == sorted(G.edges(data="weight"))
        back = ClusteredNetwork.from_networkx(H, "cluster")
        assert back.nodes == net.nodes and back.clusters == net.clusters
        assert back.cluster_names == net.cluster_names
        np.testing.assert_array_equal(as_dense(back.adjacency), as_dense(net.adjacency))

    @PROPERTY_SETTINGS
    @given(equitable_lifts())
    def test_round_trip_random(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        H = net.to_networkx()
        # independent check of the edge convention: W[l, k] is the edge k -> l
        ls, ks = np.nonzero(lift.W)
        assert sorted(H.edges(data="weight")) == sorted(
            (int(k), int(l), float(lift.W[l, k])) for l, k in zip(ls, ks))
        back = ClusteredNetwork.from_networkx(H, "cluster")
        assert set(back.clusters) == {tuple(sorted(c)) for c in net.clusters}
        np.testing.assert_array_equal(as_dense(back.adjacency), lift.W)


class TestFromEdges:
    def test_repeated_edges_summed_and_sparse(self):
        net = ClusteredNetwork.from_edges([0, 0, 1], [1, 1, 0], [0.25, 0.5, 1.0],
                                          [[0, 1], [2, 3]])
        assert net.is_sparse and sp.issparse(net.laplacian)
        assert as_dense(net.adjacency)[1, 0] == 0.75 and net.n_edges == 2

    def test_n_agents_default_and_errors(self):
        assert ClusteredNetwork.from_edges([0], [1], None, [0, 0, 1, 1]).n_agents == 4
        assert ClusteredNetwork.from_edges([0], [1], None, [[0, 1], [2, 3]]).n_agents == 4
        with pytest.raises(ParameterError, match="range"):
            ClusteredNetwork.from_edges([0], [5], None, [0, 0, 1, 1])
        with pytest.raises(ClusteringError, match="required"):
            ClusteredNetwork.from_edges([0], [1])
        with pytest.raises(ClusteringError, match="mapping has no label"):
            ClusteredNetwork.from_edges([0], [1], None, {0: 0, 1: 1}, n_agents=3)
        with pytest.raises(ClusteringError, match="mixes the two mapping forms"):
            ClusteredNetwork.from_edges([0], [1], None, {0: 0, "C": [1, 2]}, n_agents=3)
