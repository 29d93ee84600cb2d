"""Names at the seams: the paper's example in the paper's names, one rule for
node names against positions, no guess.

The expected names are the paper's (Section IV-B: agents 1..10, clusters
C1 = {1, 2}, ..., C5 = {9, 10}); expected rows come from the paper's edge
list written out here, never from the package's output.
"""

import json
import warnings

import control as ct
import networkx as nx
import numpy as np
import pytest

import gcons_control as gc
from gcons_control.exceptions import ClusteringError, ParameterError

#: the paper's edges k -> l (Section IV-B), 1-based
PAPER_EDGES = [(1, 2, 1), (3, 4, 1), (5, 6, 1), (6, 5, 1), (7, 8, 1), (8, 7, 1), (9, 10, 1),
               (7, 1, .1), (8, 2, .1), (1, 7, .1), (2, 8, .1), (7, 3, .1), (7, 4, .1),
               (8, 3, .1), (8, 4, .1), (5, 9, .1), (6, 10, .1), (3, 9, .1), (4, 10, .1)]
A, B = gc.harmonic_oscillator()


@pytest.fixture(scope="module")
def net():
    return gc.paper_network()


def test_paper_network_in_the_papers_names(net):
    assert net.nodes == tuple(range(1, 11))
    assert net.cluster_names == ("C1", "C2", "C3", "C4", "C5")
    assert net.clusters == ((1, 2), (3, 4), (5, 6), (7, 8), (9, 10))
    assert net.cluster_positions == ((0, 1), (2, 3), (4, 5), (6, 7), (8, 9))
    # the edge list as names: edge k -> l weighs w (nodes 1..10)
    G = net.to_networkx()
    assert sorted(G.edges(data="weight")) == sorted(PAPER_EDGES)
    assert gc.paper_network(sparse=True).nodes == net.nodes


def test_signals_are_the_papers_names_and_ranges_select_one_agent(net):
    K = gc.consensus_gain(A, B)[0]
    means = gc.closed_loop(A, B, K, net, 2.5, outputs="cluster_means")
    assert means.output_labels[-2:] == ["mean_C5[0]", "mean_C5[1]"]
    sys = gc.closed_loop(A, B, K, net, 2.5, name="team")
    assert sys.state_labels[:2] == ["x_1[0]", "x_1[1]"]
    assert sys.state_labels[-2:] == ["x_10[0]", "x_10[1]"]
    # python-control's range syntax: x_1 is agent 1 only, never agent 10
    assert sys.find_states("x_1") == [0, 1]
    assert sys.find_states("x_10[0:2]") == [18, 19]
    filt = ct.ss(-1.0, 1.0, 1.0, 0, name="f", inputs="u", outputs="y")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")             # python-control: unused signals
        ic = ct.interconnect([sys, filt], connections=[["f.u", "team.x_10[0]"]],
                             inplist=["team.w_10[0:2]"], outlist=["f.y"])
    assert ic.nstates == 21
    # the filter reads agent 10's first state: row 18 of the team
    np.testing.assert_array_equal(ic.A[20, :20], np.eye(20)[18])


def test_agents_are_chosen_by_name_never_by_position(net):
    K = gc.consensus_gain(A, B)[0]
    sys = gc.closed_loop(A, B, K, net, 2.5, outputs=[10, 1])
    assert sys.output_labels == ["x_10[0]", "x_10[1]", "x_1[0]", "x_1[1]"]
    np.testing.assert_array_equal(sys.C, np.eye(20)[[18, 19, 0, 1]])   # rows 9 and 0
    with pytest.raises(ParameterError, match="0, which is not a node"):
        gc.closed_loop(A, B, K, net, 2.5, outputs=[0, 1])
    # a network whose names are a permutation of 0..L-1: the names count
    W = np.zeros((4, 4))
    W[1, 0] = W[0, 1] = W[3, 2] = W[2, 3] = 1.0
    W[2, 0] = W[3, 1] = 0.5
    perm = gc.ClusteredNetwork(W, [[3, 2], [1, 0]], nodes=[3, 2, 1, 0], convention="in")
    s = gc.closed_loop(A, B, K, perm, 1.0, outputs=[0])     # node 0 is row 3
    np.testing.assert_array_equal(s.C, np.eye(8)[[6, 7]])
    assert s.output_labels == ["x_0[0]", "x_0[1]"]


def test_clusters_round_trip_by_name(net):
    assert net.with_clusters(net.clusters).clusters == net.clusters
    refined = gc.coarsest_equitable_refinement(net)
    assert refined == ((1, 2), (3, 4), (5, 6), (7, 8), (9, 10))
    assert net.with_clusters(refined).cluster_positions == net.cluster_positions
    # names that are integers in another order: what net.clusters says is what
    # with_clusters reads, the positions are not guessed
    W = np.zeros((4, 4))
    W[1, 0] = W[0, 1] = W[3, 2] = W[2, 3] = 1.0
    W[2, 0] = W[3, 1] = 0.5
    perm = gc.ClusteredNetwork(W, [[3, 2], [1, 0]], nodes=[3, 2, 1, 0], convention="in")
    assert perm.cluster_positions == ((0, 1), (2, 3))
    assert perm.with_clusters(perm.clusters).cluster_positions == ((0, 1), (2, 3))
    assert gc.coarsest_equitable_refinement(perm) == ((3, 2), (1, 0))


def test_positions_where_names_are_expected_are_refused_with_the_fix(net):
    with pytest.raises(ClusteringError, match="never positions.*cluster_positions"):
        net.with_clusters(net.cluster_positions)
    # a bare matrix has no names: its nodes are 0..L-1, and the error says how
    # to keep a networkx graph's names and edge direction
    M = nx.to_numpy_array(net.to_networkx())
    with pytest.raises(ClusteringError, match="from_networkx"):
        gc.ClusteredNetwork(M, net.clusters)
    back = gc.ClusteredNetwork.from_networkx(net.to_networkx(), "cluster")
    assert back.nodes == net.nodes and back.clusters == net.clusters
    assert back.final_state_groups() == ((0, 1, 3), (2,), (4,))     # the paper's groups


def test_reports_show_names(net):
    rep = gc.analyze(net)
    assert "{C1, C2, C4} {C3} {C5}" in str(rep)
    broken = np.array(net.adjacency)
    broken[8, 4] = 0.3                              # edge 5 -> 9 weighs 0.3
    bad = gc.ClusteredNetwork(broken, dict(zip(net.cluster_names, net.clusters)),
                              nodes=net.nodes, convention="in")
    # the refinement splits C5 into agents 9 and 10, which hear 0.3 and 0.1 from C3
    assert "[[1, 2], [3, 4], [5, 6], [7, 8], [9], [10]]" in str(gc.analyze(bad))
    with pytest.raises(gc.NotEquitableError, match=r"'C5' receive from cluster 'C3' "
                                                   r"\{9: 0.3, 10: 0.1\}"):
        bad.check_equitable()
    x0 = gc.random_initial_state(net, 2, seed=0)
    K = gc.consensus_gain(A, B)[0]
    resp = gc.simulate(A, B, K, net, 2.5, np.linspace(0, 40, 401), x0)
    cg = gc.consensus_groups(resp)
    d = json.loads(json.dumps(cg.to_dict()))
    assert d["group_names"] == [["C1", "C2", "C4"], ["C3"], ["C5"]]
    assert "C1, C2, C4" in str(cg)


def test_diverging_run_leads_with_the_verdict(net):
    ag = ct.c2d(ct.ss(A, B, np.eye(2), 0), 0.5)
    Kd = gc.consensus_gain(ag)[0]
    x0 = gc.random_initial_state(net, 2, seed=0)
    with pytest.warns(gc.DivergenceWarning):
        resp = gc.simulate(ag, None, Kd, net, 2.5, np.arange(0, 201) * 0.5, x0)
    head = str(gc.consensus_groups(resp)).splitlines()[0]
    assert head.startswith("NO group consensus at t = 100")
    assert "state norm x" in head


def test_read_network_takes_a_cluster_mapping(tmp_path):
    g = tmp_path / "g.csv"
    g.write_text("a,b,1\nb,a,1\na,c,0.5\nb,d,0.5\nc,d,1\nd,c,1\n")
    net = gc.read_network(g, {"X": ["a", "b"], "Y": ["c", "d"]})
    assert net.cluster_names == ("X", "Y") and net.clusters == (("a", "b"), ("c", "d"))
    with pytest.raises(ClusteringError, match="'z'"):
        gc.read_network(g, {"X": ["a", "b"], "Y": ["c", "z"]})


def test_cli_paper_output_uses_the_papers_names(tmp_path, capsys):
    from gcons_control import cli
    assert cli.main(["paper", "--no-figures", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    text = json.dumps(out)
    assert "C1" in text and "C5" in text
