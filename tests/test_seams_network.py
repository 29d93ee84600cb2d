"""Where a user's network meets the package: edge direction, clusters, names.

Expected values are the paper's (Section IV-B: 3 groups, pattern bound
1 / (2 * 0.2) = 2.5) or come from networkx / hand counts, never from the
code under test.
"""

import warnings

import networkx as nx
import numpy as np
import pytest

import gcons_control as gc
from gcons_control.exceptions import (ClusteringError, EdgeDirectionWarning,
                                      ParameterError, ParameterTypeError)


@pytest.fixture
def paper_out():
    """The paper's network as networkx's to_numpy_array gives it (M[k, l] = k -> l)."""
    net = gc.paper_network()
    G = net.to_networkx()
    return net, nx.to_numpy_array(G, nodelist=list(net.nodes))


def test_transposed_paper_matrix_warns_with_the_fix(paper_out):
    net, M = paper_out
    with pytest.warns(EdgeDirectionWarning, match="convention='out'") as rec:
        wrong = gc.ClusteredNetwork(M, net.cluster_positions)
    assert "k -> l" in str(rec[0].message) and "from_edges" in str(rec[0].message)
    # the silent wrong answer the warning is about: pattern bound 8.54, not 2.5
    assert gc.coupling_bounds(wrong, progress=False).pattern > 8


def test_saying_the_convention_silences_and_reads_it(paper_out):
    net, M = paper_out
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = gc.ClusteredNetwork(M, net.cluster_positions, convention="out")
        same = gc.ClusteredNetwork(M.T, net.cluster_positions, convention="in")
        out.with_clusters(out.clusters)                  # no second warning
    np.testing.assert_array_equal(out.adjacency, net.adjacency)
    np.testing.assert_array_equal(same.adjacency, net.adjacency)
    assert gc.coupling_bounds(out, progress=False).pattern == pytest.approx(2.5)
    assert len(out.final_state_groups()) == 3
    with pytest.raises(ParameterError, match="convention"):
        gc.ClusteredNetwork(M, net.cluster_positions, convention="rows")
    assert not M.flags.writeable or M[0, 0] == 0      # caller's array untouched


def test_no_warning_where_the_direction_is_not_in_doubt():
    # agent 0 feeds both agents of {2, 3}: in W^T node 0 hears 1 from {2, 3}, node 1 hears 0
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [.5, 0, 1, 0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gc.ClusteredNetwork(W, [[0, 1], [2, 3]])            # W^T is not equitable
        S = W + W.T
        gc.ClusteredNetwork(S, [[0, 1], [2, 3]])            # symmetric
    # an ambiguous matrix scaled by c is as ambiguous (a relative decision)
    net = gc.paper_network()
    for c in (1e-6, 1e6):
        with pytest.warns(EdgeDirectionWarning):
            gc.ClusteredNetwork(c * net.adjacency.T, net.cluster_positions)


def test_small_two_cluster_example_is_ambiguous():
    # {0, 1} feeds {2, 3} by 0.5 per node; in W^T {2, 3} feeds {0, 1} by 0.5 per node
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    with pytest.warns(EdgeDirectionWarning):
        gc.ClusteredNetwork(W, [[0, 1], [2, 3]])


def test_edge_list_constructor_states_direction():
    net = gc.ClusteredNetwork.from_edges([0, 1, 0, 1, 2, 3], [1, 0, 2, 3, 3, 2],
                                         [1, 1, .5, .5, 1, 1], {"X": [0, 1], "Y": [2, 3]})
    assert float(net.adjacency[2, 0]) == 0.5 and float(net.adjacency[0, 2]) == 0
    assert net.cluster_names == ("X", "Y") and net.cluster_positions == ((0, 1), (2, 3))
    first = gc.ClusteredNetwork.__doc__.strip().splitlines()[:5]
    assert any("k -> l" in line for line in first)
    assert any("from_edges" in line for line in first)
    assert "k -> l" in str(gc.analyze(net)).splitlines()[0]


def test_cluster_mapping_form_everywhere():
    G = nx.DiGraph()
    G.add_weighted_edges_from([("a", "b", 1), ("b", "a", 1), ("a", "c", .5), ("b", "d", .5),
                               ("c", "d", 2), ("d", "c", 2)])
    net = gc.ClusteredNetwork.from_networkx(G, {"X": ["a", "b"], "Y": ["c", "d"]})
    assert net.cluster_names == ("X", "Y") and net.cluster_positions == ((0, 1), (2, 3))
    assert net.is_equitable()
    W = nx.to_numpy_array(G).T                       # rows = in-weights
    by_map = gc.ClusteredNetwork(W, {"X": [0, 1], "Y": [2, 3]}, convention="in")
    np.testing.assert_array_equal(by_map.labels, [0, 0, 1, 1])
    by_label = gc.ClusteredNetwork(W, {0: "Y", 1: "Y", 2: "X", 3: "X"}, convention="in")
    assert by_label.cluster_names == ("Y", "X")      # first appearance in node order
    with pytest.raises(ClusteringError, match="no label for 1 node"):
        gc.ClusteredNetwork(W, {0: "Y", 1: "Y", 2: "X"})
    with pytest.raises(ClusteringError, match="mixes"):
        gc.ClusteredNetwork(W, {"X": [0, 1], 2: "Y"})


def test_first_appearance_numbering_of_mapping_labels():
    G = nx.DiGraph()
    G.add_edges_from([("p", "q"), ("q", "p"), ("r", "s"), ("s", "r"), ("p", "r"),
                      ("q", "s")])
    net = gc.ClusteredNetwork.from_networkx(G, {"p": "zeta", "q": "zeta", "r": "alpha",
                                                "s": "alpha"}, weight=None)
    assert net.cluster_names == ("zeta", "alpha")
    assert net.cluster_positions == ((0, 1), (2, 3))


def test_with_clusters_takes_the_refinement_of_a_named_network():
    G = nx.DiGraph()
    G.add_weighted_edges_from([("s", "a", 2.0), ("t", "b", 1.0), ("u", "b", 1.0),
                               ("a", "b", 5.0)])
    net = gc.ClusteredNetwork.from_networkx(G, [["a", "b", "s"], ["t", "u"]])
    assert not net.is_equitable()
    ref = gc.coarsest_equitable_refinement(net)
    assert {frozenset(c) for c in ref} == {frozenset("as"), frozenset("b"), frozenset("tu")}
    fixed = net.with_clusters(ref)
    assert fixed.is_equitable() and fixed.nodes == net.nodes


def test_read_network_tol_keyword(tmp_path):
    g = tmp_path / "e.csv"
    g.write_text("source,target,weight\na,b,1\nb,a,1\nc,d,2\nd,c,2\na,c,0.5\nb,d,0.5\n")
    c = tmp_path / "c.csv"
    c.write_text("a,A\nb,A\nc,B\nd,B\n")
    assert gc.read_network(g, c, tol=1e-6).eep_tol == 1e-6
    assert gc.read_network(g, c, eep_tol=1e-7).eep_tol == 1e-7
    with pytest.raises(ParameterTypeError, match="eep_tol"):
        gc.read_network(g, c, tolerance=1e-6)


def test_notebook_display_of_the_transform_and_a_response():
    net = gc.paper_network()
    t = net.lemma2_transform()
    assert len(repr(t)) < 200 and "Lemma2Transform" in repr(t)
    assert t._repr_html_().startswith("<pre>Lemma 2 transform")
    assert "L-hat (5x5)" in str(t)                        # N = 5 clusters, L - N = 5
    A, B = gc.harmonic_oscillator()
    K = gc.consensus_gain(A, B)[0]
    r = gc.simulate(A, B, K, net, 2.5, np.linspace(0, 1, 11), np.ones(20))
    assert len(repr(r)) < 120 and r._repr_html_().startswith("<pre>ConsensusResponse")
