"""Tests of gcons_control.plotting.graphs: layout, plot_network, plot_quotient.

What was drawn is read back from the returned ConsensusPlot: one node per
agent, one arrow per edge in the direction k -> l, one outline per cluster,
the quotient weights alpha_ij (Definition 2) on the quotient edges.
"""

import control
import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest

from gcons_control import ClusteredNetwork, paper_network
from gcons_control.exceptions import DimensionError, ParameterError, ParameterTypeError
from gcons_control.plotting import (
    ConsensusPlot,
    cluster_colors,
    cluster_labels,
    network_layout,
    plot_network,
    plot_quotient,
)


class TestLayout:
    def test_layout_deterministic_and_grouped(self, net):
        P = network_layout(net)
        np.testing.assert_array_equal(P, network_layout(paper_network()))
        assert P.shape == (10, 2)
        # each cluster's nodes are closer to each other than to any other node
        D = np.linalg.norm(P[:, None] - P[None], axis=-1)
        lab = np.asarray(net.labels)
        for members in net.cluster_positions:
            a, b = members
            others = D[a][lab != lab[a]].min()
            assert D[a, b] < others

    def test_spring_layout_seeded(self, net):
        P0 = network_layout(net, "spring", seed=0)
        np.testing.assert_array_equal(P0, network_layout(net, "spring", seed=0))
        assert not np.allclose(P0, network_layout(net, "spring", seed=1))

    def test_layout_unknown(self, net):
        with pytest.raises(ValueError, match="layout"):
            network_layout(net, "circle")



class TestPlotNetwork:
    def test_returns_controlplot(self, net):
        out = plot_network(net)
        assert isinstance(out, ConsensusPlot)
        assert isinstance(out, control.ControlPlot)
        assert out.axes.shape == (1, 1)
        assert out.figure is out.axes[0, 0].figure
        assert out.legend is None
        assert out.artists["nodes"] in out.lines[0, 0]

    def test_one_node_per_agent_coloured_by_cluster(self, net):
        out = plot_network(net)
        nodes = out.artists["nodes"]
        np.testing.assert_allclose(nodes.get_offsets(), network_layout(net))
        colors = cluster_colors(net.n_clusters)
        np.testing.assert_allclose(nodes.get_facecolors(), colors[net.labels])

    def test_one_arrow_per_edge_in_direction_k_to_l(self, net):
        out = plot_network(net)
        arrows, edges = out.artists["edges"], out.artists["edge_list"]
        W = np.asarray(net.adjacency)
        assert len(arrows) == len(edges) == np.count_nonzero(W) == 19
        P = out.artists["positions"]
        for arrow, (k, l, w) in zip(arrows, edges):
            assert W[l, k] == w > 0          # adjacency[l, k] is the edge k -> l
            (xa, ya), (xb, yb) = arrow._posA_posB   # tail, head
            np.testing.assert_allclose([xa, ya], P[k])
            np.testing.assert_allclose([xb, yb], P[l])
            assert arrow.get_arrowstyle().__class__.__name__ == "CurveFilledB"
        # width grows with the weight: intra-cluster edges (1) > inter (0.1)
        widths = {w: a.get_linewidth() for a, (_, _, w) in zip(arrows, edges)}
        assert widths[1.0] > widths[0.1]
        # reciprocal edges bend, one-way edges are straight
        pairs = {(k, l) for k, l, _ in edges}
        for arrow, (k, l, _) in zip(arrows, edges):
            rad = float(arrow.get_connectionstyle().rad)
            assert (rad != 0) == ((l, k) in pairs)

    def test_one_outline_per_cluster_around_its_nodes(self, net):
        out = plot_network(net)
        patches = out.artists["clusters"]
        assert len(patches) == net.n_clusters
        P = out.artists["positions"]
        colors = cluster_colors(net.n_clusters)
        for i, (patch, members) in enumerate(zip(patches, net.cluster_positions)):
            path = patch.get_path()
            assert path.contains_points(P[list(members)]).all()
            others = [k for k in range(net.n_agents) if k not in members]
            assert not path.contains_points(P[others]).any()
            np.testing.assert_allclose(patch.get_edgecolor()[:3], colors[i][:3])
        box = plot_network(net, cluster_kw={"shape": "box"}).artists["clusters"]
        assert len(box) == net.n_clusters
        assert plot_network(net, cluster_kw={"shape": None}).artists["clusters"] == []

    def test_labels(self, net):
        out = plot_network(net, one_based=True)
        assert [t.get_text() for t in out.artists["node_labels"]] == [str(i) for i in range(1, 11)]
        names = [t.get_text() for t in out.artists["cluster_names"]]
        assert names == cluster_labels(net, one_based=True)
        assert plot_network(net, node_kw={"labels": False}).artists["node_labels"] == []
        custom = plot_network(net, node_kw={"labels": list("abcdefghij")})
        assert [t.get_text() for t in custom.artists["node_labels"]] == list("abcdefghij")
        el = plot_network(net, edge_kw={"labels": True}).artists
        assert ([t.get_text() for t in el["edge_labels"]]
                == [f"{w:.3g}" for *_, w in el["edge_list"]])

    def test_legend_option(self, net):
        out = plot_network(net, legend_loc=True, one_based=True)
        assert [t.get_text() for t in out.legend.get_texts()] == cluster_labels(net, one_based=True)
        assert out.legend._loc == 1                      # "upper right"
        assert plot_network(net, legend_loc="lower left").legend._loc == 3

    def test_pos_forms_and_given_ax(self, net):
        P = np.arange(20, dtype=float).reshape(10, 2) ** 1.5
        fig, ax = plt.subplots()
        out = plot_network(net, ax=ax, pos=P)
        assert out.axes[0, 0] is ax and out.figure is fig
        np.testing.assert_allclose(out.artists["nodes"].get_offsets(), P)
        out2 = plot_network(net, pos={v: P[k] for k, v in enumerate(net.nodes)})   # by name
        np.testing.assert_allclose(out2.artists["nodes"].get_offsets(), P)
        with pytest.raises(DimensionError, match=r"\(10, 2\)"):
            plot_network(net, pos=P[:5])
        with pytest.raises(ValueError, match="no position"):
            plot_network(net, pos={0: (0, 0)})
        with pytest.raises(ValueError, match="shape"):
            plot_network(net, cluster_kw={"shape": "circle"})

    def test_networkx_node_names(self):
        import networkx as nx

        G = nx.DiGraph()
        G.add_weighted_edges_from([("a", "b", 1.0), ("b", "a", 1.0), ("a", "c", 0.5),
                                   ("b", "d", 0.5), ("c", "d", 2.0), ("d", "c", 2.0)])
        net = ClusteredNetwork.from_networkx(G, [["a", "b"], ["c", "d"]])
        out = plot_network(net, one_based=True)
        assert [t.get_text() for t in out.artists["node_labels"]] == ["a", "b", "c", "d"]
        assert len(out.artists["edges"]) == 6

    def test_sparse_network(self):
        out = plot_network(paper_network(sparse=True))
        assert len(out.artists["edges"]) == 19


# ---------------------------------------------------------------------------
# plot_quotient
# ---------------------------------------------------------------------------

class TestPlotQuotient:
    def test_edges_and_alpha_labels(self, net):
        out = plot_quotient(net, one_based=True)
        alpha = np.asarray(net.quotient_adjacency)
        edges = out.artists["edge_list"]
        assert len(out.artists["edges"]) == len(edges) == np.count_nonzero(alpha)
        labels = [t.get_text() for t in out.artists["edge_labels"]]
        assert labels == [f"{alpha[i, j]:.3g}" for j, i, _ in edges]
        for j, i, w in edges:                    # edge j -> i weighs alpha_ij
            assert w == alpha[i, j]
        Q = net.quotient_graph()
        assert sorted(Q.edges(data="weight")) == sorted(edges)
        P = out.artists["positions"]
        for arrow, (j, i, _) in zip(out.artists["edges"], edges):
            np.testing.assert_allclose(arrow._posA_posB[0], P[j])
            np.testing.assert_allclose(arrow._posA_posB[1], P[i])

    def test_label_format(self, net):
        out = plot_quotient(net, edge_kw={"fmt": "{:.2f}"})
        assert {t.get_text() for t in out.artists["edge_labels"]} == {"0.10", "0.20"}
        assert plot_quotient(net, edge_kw={"labels": False}).artists["edge_labels"] == []

    def test_colours_and_positions_match_network(self, net):
        q = plot_quotient(net)
        n = plot_network(net)
        colors = cluster_colors(net.n_clusters)
        np.testing.assert_allclose(q.artists["nodes"].get_facecolors(), colors)
        Pn = n.artists["positions"]
        centres = np.array([Pn[list(c)].mean(axis=0) for c in net.cluster_positions])
        np.testing.assert_allclose(q.artists["nodes"].get_offsets(), centres)
        assert [t.get_text() for t in q.artists["node_labels"]] == cluster_labels(net)

    def test_pos(self, net):
        P = np.random.default_rng(0).normal(size=(5, 2))
        out = plot_quotient(net, pos=P)
        np.testing.assert_allclose(out.artists["nodes"].get_offsets(), P)
        with pytest.raises(DimensionError, match=r"\(5, 2\)"):
            plot_quotient(net, pos=P[:3])



class TestStyleDicts:
    def test_matplotlib_keywords_pass_through(self, net):
        out = plot_network(net, node_kw={"s": 100, "marker": "s", "linewidths": 2.5},
                           edge_kw={"color": "red", "linewidth": 1.5, "rad": 0.4},
                           cluster_kw={"linewidth": 3.0, "cmap": "viridis"})
        assert out.artists["nodes"].get_sizes().tolist() == [100]
        assert out.artists["nodes"].get_linewidths()[0] == 2.5
        red = matplotlib.colors.to_rgba("red")
        for arrow in out.artists["edges"]:
            assert arrow.get_edgecolor() == red and arrow.get_linewidth() == 1.5
            assert float(arrow.get_connectionstyle().rad) in (0.0, 0.4)
        assert {p.get_linewidth() for p in out.artists["clusters"]} == {3.0}
        np.testing.assert_allclose(out.artists["nodes"].get_facecolors(),
                                   cluster_colors(net.n_clusters, "viridis")[net.labels])

    def test_cluster_names(self, net):
        names = ["a", "b", "c", "d", "e"]
        out = plot_network(net, label=names, legend_loc=True)
        assert [t.get_text() for t in out.artists["cluster_names"]] == names
        assert [t.get_text() for t in out.legend.get_texts()] == names
        assert plot_network(net, cluster_kw={"names": False}).artists["cluster_names"] == []
        q = plot_quotient(net, label=names)
        assert [t.get_text() for t in q.artists["node_labels"]] == names
        with pytest.raises(ParameterTypeError, match="label="):
            plot_network(net, cluster_kw={"names": names})

    def test_bad_style_dicts(self, net):
        with pytest.raises(ParameterError, match=r"edge_kw.*'colour'"):
            plot_network(net, edge_kw={"colour": "red"})
        with pytest.raises(ParameterError, match=r"node_kw.*'rad'"):
            plot_network(net, node_kw={"rad": 1})
        with pytest.raises(ParameterTypeError, match="cluster_kw"):
            plot_quotient(net, cluster_kw="hull")
        with pytest.raises(ParameterError, match="max_size"):
            plot_network(net, max_size=10)
        with pytest.raises(ParameterError, match="layout"):
            plot_network(net, pos="circle")

    def test_layout_by_name(self, net):
        out = plot_network(net, pos="spring", seed=3)
        np.testing.assert_allclose(out.artists["positions"],
                                   network_layout(net, "spring", seed=3))


def test_quotient_positions_are_checked_as_node_positions(net):
    P = {i: (float(i), 0.0) for i in range(net.n_clusters)}
    out = plot_quotient(net, pos=P)
    np.testing.assert_array_equal(out.artists["positions"], [P[i] for i in range(5)])
    del P[3]
    with pytest.raises(ParameterError, match=r"no position for 1 cluster"):
        plot_quotient(net, pos=P)
    with pytest.raises(ParameterError, match="finite"):
        plot_quotient(net, pos=[[0, 0]] * 4 + [[np.nan, 0]])
