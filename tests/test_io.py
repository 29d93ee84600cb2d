"""Tests of gcons_control.io: reading networks and clusters from files."""

import json

import networkx as nx
import numpy as np
import pytest

from gcons_control import paper_network
from gcons_control.exceptions import (
    FileFormatError,
    GconsError,
    ClusteringError,
)
from gcons_control.io import read_clusters, read_network

# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------

def paper_digraph(names=None, attr="cluster"):
    """The paper's network as a networkx.DiGraph with named nodes and a
    cluster attribute "C1".."C5"."""
    net = paper_network()
    names = names or [f"a{i + 1}" for i in range(net.n_agents)]
    G = nx.DiGraph()
    for i, v in enumerate(names):
        G.add_node(v, **{attr: f"C{net.labels[i] + 1}"})
    W = np.asarray(net.adjacency)
    for l, k in zip(*np.nonzero(W)):
        G.add_edge(names[k], names[l], weight=float(W[l, k]))
    return G


def dense(net):
    A = net.adjacency
    return A.toarray() if hasattr(A, "toarray") else np.asarray(A)


def assert_same_as_paper(net, names=None):
    """net is the paper network, up to the node order given by net.nodes."""
    ref = paper_network()
    names = names or [f"a{i + 1}" for i in range(ref.n_agents)]
    pos = {v: i for i, v in enumerate(names)}
    perm = [pos[v] for v in net.nodes]      # file position -> paper index
    np.testing.assert_array_equal(dense(net), dense(ref)[np.ix_(perm, perm)])
    got = sorted(sorted(perm[k] for k in c) for c in net.cluster_positions)
    assert got == sorted(sorted(c) for c in ref.cluster_positions)
    assert net.is_equitable() and net.is_consensusable()
    # Theorem 3 groups, mapped back to the paper's clusters
    groups = net.final_state_groups()
    paper_of = {i: ref.labels[perm[net.cluster_positions[i][0]]] for i in range(net.n_clusters)}
    assert sorted(sorted(paper_of[i] for i in g) for g in groups) == [[0, 1, 3], [2], [4]]


def write(path, text):
    path.write_text(text)
    return path


def clusters_csv(tmp_path, G, name="clusters.csv", header=True):
    rows = [f"{v},{d['cluster']}" for v, d in G.nodes(data=True)]
    return write(tmp_path / name, ("node,cluster\n" if header else "") + "\n".join(rows) + "\n")


def expect_error(exc_info, path, line):
    """The error names the file and (when given) the line, in the message
    and in the attributes."""
    exc = exc_info.value
    msg = str(exc)
    assert str(path) in msg
    assert exc.path == str(path)
    if line is None:
        assert exc.line is None
    else:
        assert f"line {line}:" in msg, msg
        assert exc.line == line
    assert "\n" not in msg
    return msg


# ---------------------------------------------------------------------------
# round trips with networkx writers
# ---------------------------------------------------------------------------

def test_csv_round_trip_weighted_edgelist(tmp_path):
    G = paper_digraph()
    g = tmp_path / "edges.csv"
    nx.write_weighted_edgelist(G, g, delimiter=",")
    net = read_network(g, clusters_csv(tmp_path, G))
    assert_same_as_paper(net)
    assert all(isinstance(v, str) for v in net.nodes)
    assert net.is_sparse


def test_csv_round_trip_with_header_and_comments(tmp_path):
    G = paper_digraph()
    lines = ["# the paper's example", "source,target,weight", ""]
    lines += [f"{u},{v},{d['weight']}" for u, v, d in G.edges(data=True)]
    g = write(tmp_path / "edges.csv", "\n".join(lines) + "\n")
    assert_same_as_paper(read_network(g, clusters_csv(tmp_path, G, header=False)))


def test_csv_header_column_order_and_extra_columns(tmp_path):
    G = paper_digraph()
    lines = ["note,weight,target,source"]
    lines += [f"x,{d['weight']},{v},{u}" for u, v, d in G.edges(data=True)]
    g = write(tmp_path / "edges.csv", "\n".join(lines) + "\n")
    assert_same_as_paper(read_network(g, clusters_csv(tmp_path, G)))


def test_csv_custom_weight_column(tmp_path):
    G = paper_digraph()
    lines = ["source,target,w"] + [f"{u},{v},{d['weight']}" for u, v, d in G.edges(data=True)]
    g = write(tmp_path / "edges.csv", "\n".join(lines) + "\n")
    assert_same_as_paper(read_network(g, clusters_csv(tmp_path, G), weight="w"))
    with pytest.raises(FileFormatError) as ei:
        read_network(g, clusters_csv(tmp_path, G))       # weight="weight" missing
    assert "no column 'weight'" in expect_error(ei, g, 1)


def test_csv_without_a_weight_column_has_unit_weights(tmp_path):
    """An edge list without any weight column is unweighted: every edge 1."""
    c = write(tmp_path / "c.csv", "a,1\nb,1\nc,2\nd,2\n")
    for text in ("a,b\nb,a\nc,d\nd,c\na,c\nb,d\n",
                 "source,target\na,b\nb,a\nc,d\nd,c\na,c\nb,d\n"):
        net = read_network(write(tmp_path / "e.csv", text), c)
        idx = {v: i for i, v in enumerate(net.nodes)}
        W = dense(net)
        assert W[idx["b"], idx["a"]] == W[idx["c"], idx["a"]] == W[idx["d"], idx["b"]] == 1.0
        assert int((W > 0).sum()) == 6 and set(np.unique(W)) == {0.0, 1.0}


MISSING_WEIGHTS = [
    # a weighted file (first row has a weight): a row without one
    ("a,b,1\nb,a\nc,d,2\n", 2, "no weight (the first edge, line 1, has one)"),
    ("a,b,1\nb,a,\n", 2, "empty weight"),
    # an unweighted first row, then a weight: which one is meant is unclear
    ("a,b\nb,a,2\n", 2, "has a weight but the first edge (line 1) has none"),
    # a header with a weight column: every row needs it
    ("source,target,weight\na,b,1\nb,a,\n", 3, "no weight in column 'weight'"),
]


def test_unit_weights_when_asked_for_whatever_the_rows_hold(tmp_path):
    for text, _, _ in MISSING_WEIGHTS:
        g = write(tmp_path / "e.csv", text)
        nodes = sorted({v for ln in text.split()[1 if "source" in text else 0:]
                        for v in ln.split(",")[:2]})
        net = read_network(g, [nodes], weight=None, allow_trivial=True)
        assert set(np.unique(dense(net))) == {0.0, 1.0}


def test_csv_weight_none_gives_unit_weights(tmp_path):
    G = paper_digraph()
    g = tmp_path / "edges.csv"
    nx.write_weighted_edgelist(G, g, delimiter=",")
    net = read_network(g, clusters_csv(tmp_path, G), weight=None)
    assert set(np.unique(dense(net))) == {0.0, 1.0}


def test_whitespace_edgelist_round_trip(tmp_path):
    """networkx's default writer (space-delimited, no data)."""
    G = paper_digraph()
    g = tmp_path / "edges.txt"
    nx.write_edgelist(G, g, data=False)
    net = read_network(g, clusters_csv(tmp_path, G))
    assert net.n_agents == 10
    assert int((dense(net) > 0).sum()) == G.number_of_edges()


def test_tab_delimited(tmp_path):
    G = paper_digraph()
    g = tmp_path / "edges.tsv"
    nx.write_weighted_edgelist(G, g, delimiter="\t")
    assert_same_as_paper(read_network(g, clusters_csv(tmp_path, G)))


def test_integer_node_names_are_kept_as_strings_in_csv(tmp_path):
    names = [str(i + 1) for i in range(10)]
    G = paper_digraph(names)
    g = tmp_path / "edges.csv"
    nx.write_weighted_edgelist(G, g, delimiter=",")
    net = read_network(g, clusters_csv(tmp_path, G))
    assert_same_as_paper(net, names)
    assert set(net.nodes) == set(names)


def test_graphml_round_trip_cluster_attribute(tmp_path):
    G = paper_digraph()
    g = tmp_path / "net.graphml"
    nx.write_graphml(G, g)
    for clusters in (None, "cluster", clusters_csv(tmp_path, G), str(clusters_csv(tmp_path, G))):
        net = read_network(g, clusters)
        assert net.nodes == tuple(G.nodes)
        assert_same_as_paper(net)


def test_graphml_other_attribute_and_weight_names(tmp_path):
    G = paper_digraph(attr="group")
    for u, v, d in G.edges(data=True):
        d["w"] = d.pop("weight")
    g = tmp_path / "net.graphml"
    nx.write_graphml(G, g)
    assert_same_as_paper(read_network(g, "group", weight="w"))
    # the default weight="weight" is absent: an error naming the attribute,
    # the edge and its line, and the attribute the edges do have
    with pytest.raises(FileFormatError) as ei:
        read_network(g, "group")
    u, v = next(iter(G.edges()))
    text = g.read_text()
    msg = expect_error(ei, g, _line_containing(text, f'<edge source="{u}" target="{v}"'))
    assert f"edge '{u}' -> '{v}' has no weight attribute 'weight'" in msg
    assert "attributes are 'w'" in msg and "weight=None for unit weights" in msg
    # unit weights when asked for
    assert set(np.unique(dense(read_network(g, "group", weight=None)))) == {0.0, 1.0}


@pytest.mark.parametrize("kind", ["graphml", "json"])
def test_absent_weight_attribute_is_an_error(tmp_path, kind):
    """weight="w" on a graph without a w attribute, or edges without any
    attribute: an error, never silent unit weights."""
    G = paper_digraph()
    H = nx.DiGraph()
    H.add_nodes_from(G.nodes(data=True))
    H.add_edges_from(G.edges())                          # no attributes at all
    for graph, weight, found in ((G, "w", "attributes are 'weight'"),
                                 (H, "weight", "carry no attributes")):
        g = tmp_path / f"net.{kind}"
        if kind == "graphml":
            nx.write_graphml(graph, g)
        else:
            g.write_text(json.dumps(nx.node_link_data(graph)))
        with pytest.raises(FileFormatError) as ei:
            read_network(g, weight=weight)
        msg = str(ei.value)
        assert f"has no weight attribute {weight!r}" in msg and found in msg
        assert str(g) in msg
    # one edge of a weighted graph lacks its weight
    del G.edges["a1", "a2"]["weight"]
    g = tmp_path / f"one.{kind}"
    if kind == "graphml":
        nx.write_graphml(G, g)
    else:
        g.write_text(json.dumps(nx.node_link_data(G)))
    with pytest.raises(FileFormatError, match="edge 'a1' -> 'a2' has no weight"):
        read_network(g)


@pytest.mark.parametrize("edges_key", ["edges", "links"])
def test_json_node_link_round_trip(tmp_path, edges_key):
    G = paper_digraph()
    g = tmp_path / "net.json"
    g.write_text(json.dumps(nx.node_link_data(G, edges=edges_key), indent=1))
    net = read_network(g)
    assert net.nodes == tuple(G.nodes)
    assert_same_as_paper(net)


def test_json_integer_nodes_match_string_cluster_names(tmp_path):
    G = nx.relabel_nodes(paper_digraph(), {f"a{i + 1}": i for i in range(10)})
    g = tmp_path / "net.json"
    g.write_text(json.dumps(nx.node_link_data(G)))
    net = read_network(g, clusters_csv(tmp_path, G))      # CSV names are "0", "1", ...
    assert net.nodes == tuple(range(10))
    np.testing.assert_array_equal(dense(net), dense(paper_network()))
    cj = write(tmp_path / "c.json", json.dumps({str(v): d["cluster"] for v, d in G.nodes(data=True)}))
    assert read_network(g, cj).cluster_positions == paper_network().cluster_positions


def test_clusters_naming_one_graph_node_twice(tmp_path):
    """Integer node 0 of a JSON graph is named twice in a clusters file:
    once as 0, once as "0" (matched by its string form). The file's own
    check sees two names; the partition check sees node 0 in two clusters
    and the error names the second entry's line."""
    G = nx.relabel_nodes(paper_digraph(), {f"a{i + 1}": i for i in range(10)})
    g = tmp_path / "net.json"
    g.write_text(json.dumps(nx.node_link_data(G)))
    c = write(tmp_path / "c.json", '[[0, 1],\n [2, 3],\n [4, 5],\n [6, 7],\n [8, 9, "0"]]')
    with pytest.raises(FileFormatError) as ei:
        read_network(g, c)
    msg = expect_error(ei, c, 5)
    assert "node '0' matches graph node 0, which is already assigned" in msg


def test_partition_check_is_the_one_parser(tmp_path, monkeypatch):
    """io asks gcons_control._clusters.parse_clusters whether the file's
    clusters partition the nodes (one parser in the package)."""
    import gcons_control._clusters as clusters_module
    import gcons_control.io as gio

    calls = []

    def spy(clusters, n, nodes=None, *, name="clusters"):
        calls.append((clusters, n))
        return clusters_module.parse_clusters(clusters, n, nodes, name=name)

    monkeypatch.setattr(gio, "parse_clusters", spy)
    g = write(tmp_path / "edges.csv", GOOD_EDGES)
    c = write(tmp_path / "c.csv", GOOD_CLUSTERS)
    assert read_network(g, c).clusters == (("a", "b"), ("c", "d"))
    assert calls == [([[0, 1], [2, 3]], 4)]


def test_explicit_format_overrides_suffix(tmp_path):
    G = paper_digraph()
    g = tmp_path / "net.dat"
    nx.write_graphml(G, g)
    assert_same_as_paper(read_network(g, format="graphml"))
    with pytest.raises(FileFormatError) as ei:
        read_network(g)
    expect_error(ei, g, None)
    assert "format" in str(ei.value)


def test_python_clusters_are_accepted(tmp_path):
    G = paper_digraph()
    g = tmp_path / "net.graphml"
    nx.write_graphml(G, g)
    mapping = {v: d["cluster"] for v, d in G.nodes(data=True)}
    assert_same_as_paper(read_network(g, mapping))
    parts = [[f"a{2 * i + 1}", f"a{2 * i + 2}"] for i in range(5)]
    assert_same_as_paper(read_network(g, parts))
    with pytest.raises(ClusteringError):
        read_network(g, {"a1": 0})


def test_net_kwargs_are_passed(tmp_path):
    g = write(tmp_path / "e.csv", "a,b\nb,a\n")
    c = write(tmp_path / "c.csv", "a,1\nb,1\n")
    with pytest.raises(ClusteringError):
        read_network(g, c)
    net = read_network(g, c, allow_trivial=True)
    assert net.n_clusters == 1


def test_self_loops_ignore(tmp_path):
    g = write(tmp_path / "e.csv", "a,b\nb,a\na,a\nc,d\nd,c\na,c\nb,d\n")
    c = write(tmp_path / "c.csv", "a,1\nb,1\nc,2\nd,2\n")
    net = read_network(g, c, self_loops="ignore")
    assert np.all(np.diag(dense(net)) == 0)


# ---------------------------------------------------------------------------
# read_clusters
# ---------------------------------------------------------------------------

def test_read_clusters_forms(tmp_path):
    expected = {"C1": ["a", "b"], "C2": ["c", "d"]}
    assert read_clusters(write(tmp_path / "c1.csv", "node,cluster\na,C1\nb,C1\nc,C2\nd,C2\n")) == expected
    assert read_clusters(write(tmp_path / "c2.csv", "cluster,node\nC1,a\nC1,b\nC2,c\nC2,d\n")) == expected
    assert read_clusters(write(tmp_path / "c3.csv", "a,C1\nb,C1\n\n# c\nc,C2\nd,C2\n")) == expected
    assert read_clusters(write(tmp_path / "c4.json", json.dumps({"a": "C1", "b": "C1", "c": "C2", "d": "C2"}))) == expected
    assert read_clusters(write(tmp_path / "c5.json", json.dumps(expected))) == expected
    assert read_clusters(write(tmp_path / "c6.json", json.dumps([["a", "b"], ["c", "d"]]))) == {0: ["a", "b"], 1: ["c", "d"]}


def test_clusters_file_order_sets_cluster_order_and_representatives(tmp_path):
    g = write(tmp_path / "e.csv", "a,b\nb,a\nc,d\nd,c\na,c\nb,d\n")
    c = write(tmp_path / "c.json", json.dumps([["d", "c"], ["b", "a"]]))
    net = read_network(g, c)
    assert net.clusters == (("d", "c"), ("b", "a"))


# ---------------------------------------------------------------------------
# malformed files: the error names the file and the line
# ---------------------------------------------------------------------------

GOOD_CLUSTERS = "a,1\nb,1\nc,2\nd,2\n"
GOOD_EDGES = "a,b\nb,a\nc,d\nd,c\na,c\nb,d\n"


@pytest.mark.parametrize("text, line, what", [
    ("source,target,weight\na,b,1\nb,a,x\n", 3, "weight 'x' is not a number"),
    ("a,b,1\nb,a,heavy\n", 2, "not a number"),
    ("u,v,w\na,b,1\n", 1, "not a number"),                   # a header with other names
    ("source,weight\na,1\n", 1, "no column 'target'"),
    ("target,weight\na,1\n", 1, "no column 'source'"),
    ("a,b\nc\n", 2, "expected 2 or 3 fields"),
    ("a,b\nc,d,1,2\n", 2, "expected 2 or 3 fields"),
    ("a,b\n,d\n", 2, "empty source"),
    ("a,b,1\nb,a,-0.5\n", 2, "negative"),
    ("a,b,1\n\n\nb,a,inf\n", 4, "not finite"),
    ("a,b,1\nb,b,1\n", 2, "self-loop"),
    ("a,b,1\nb,a,1\na,b,2\n", 3, "duplicate edge 'a' -> 'b' (first on line 1)"),
    ("source,target\nx,\"y\n", 2, "malformed CSV"),             # unterminated quote
    # every row has one field per header column, whatever weight= says
    ("source,target,weight\na,b,1\nb,a\n", 3,
     "2 field(s), but the header (line 1) names 3 columns"),
    ("source,target\na,b,1\n", 2, "3 field(s), but the header (line 1) names 2 columns"),
] + MISSING_WEIGHTS)
def test_malformed_csv_graph(tmp_path, text, line, what):
    g = write(tmp_path / "edges.csv", text)
    c = write(tmp_path / "c.csv", GOOD_CLUSTERS)
    with pytest.raises(FileFormatError) as ei:
        read_network(g, c)
    msg = expect_error(ei, g, line)
    assert what in msg
    if (text, line, what) in MISSING_WEIGHTS:
        assert "weight=None for unit weights" in msg


def test_empty_csv_graph(tmp_path):
    g = write(tmp_path / "edges.csv", "# nothing\nsource,target,weight\n")
    with pytest.raises(FileFormatError) as ei:
        read_network(g, write(tmp_path / "c.csv", GOOD_CLUSTERS))
    assert "no edges" in expect_error(ei, g, None)


@pytest.mark.parametrize("text, line, what", [
    ("a,1\nb,1\nc,2\nd,2\nz,3\n", 5, "unknown node 'z'"),
    ("node,cluster\na,1\nb,1\nc,2\nd,2\na,2\n", 6, "node 'a' is assigned twice (first on line 2)"),
    ("a,1\nb\nc,2\nd,2\n", 2, "expected 2 fields"),
    ("a,1\nb,1,x\nc,2\nd,2\n", 2, "expected 2 fields"),
    ("node,group\na,1\n", 1, "no column 'cluster'"),
    ("a,1\nb,\nc,2\nd,2\n", 2, "empty cluster label"),
    ("a,1\nb,1\nc,2\n", None, "no cluster for 1 node(s)"),
])
def test_malformed_clusters_csv(tmp_path, text, line, what):
    g = write(tmp_path / "edges.csv", GOOD_EDGES)
    c = write(tmp_path / "clusters.csv", text)
    with pytest.raises(FileFormatError) as ei:
        read_network(g, c)
    assert what in expect_error(ei, c, line)


@pytest.mark.parametrize("text, line, what", [
    ('{"a": 1,\n "b": 1,\n "c": 2\n "d": 2}', 4, "invalid JSON"),
    ('[["a", "b"],\n ["c", "d"],\n ["zz"]]', 3, "unknown node 'zz'"),
    ('{"a": 1,\n "b": 1,\n "c": 2,\n "d": 2,\n "q": 3}', 5, "unknown node 'q'"),
    ('{"a": [1], "b": 2}', 1, "neither a cluster label"),
    ('"a"', 1, "expected a JSON object"),
    ('[["a", "b"],\n ["c", "a"]]', 2, "assigned to two clusters"),
])
def test_malformed_clusters_json(tmp_path, text, line, what):
    g = write(tmp_path / "edges.csv", GOOD_EDGES)
    c = write(tmp_path / "clusters.json", text)
    with pytest.raises(FileFormatError) as ei:
        read_network(g, c)
    assert what in expect_error(ei, c, line)


def test_malformed_json_graph(tmp_path):
    G = paper_digraph()
    good = nx.node_link_data(G)
    cases = []
    g = write(tmp_path / "syntax.json", '{"directed": true,\n "nodes": [\n ,]}')
    cases.append((g, 3, "invalid JSON"))
    und = nx.node_link_data(G.to_undirected())
    g = write(tmp_path / "undirected.json", json.dumps(und, indent=1))
    cases.append((g, 2, "undirected"))
    d = dict(good)
    del d["directed"]
    cases.append((write(tmp_path / "nodir.json", json.dumps(d)), None, '"directed": true'))
    d = json.loads(json.dumps(good))
    d["edges"][0]["target"] = "ghost"
    cases.append((write(tmp_path / "ghost.json", json.dumps(d)), None, "not listed"))
    d = json.loads(json.dumps(good))
    d["edges"][0]["weight"] = "heavy"
    cases.append((write(tmp_path / "weight.json", json.dumps(d)), None, "not a number"))
    cases.append((write(tmp_path / "list.json", "[1, 2]"), 1, "expected a JSON object"))
    for g, line, what in cases:
        with pytest.raises(FileFormatError) as ei:
            read_network(g)
        assert what in expect_error(ei, g, line), g


def _graphml_text(G):
    return "\n".join(nx.generate_graphml(G)) + "\n"


def _line_containing(text, token, start=0):
    for i, ln in enumerate(text.splitlines(), 1):
        if i > start and token in ln:
            return i
    raise AssertionError(token)


def test_malformed_graphml(tmp_path):
    G = paper_digraph()
    good = _graphml_text(G)
    # undirected: the line of the <graph> element
    und = _graphml_text(G.to_undirected())
    g = write(tmp_path / "und.graphml", und)
    with pytest.raises(FileFormatError) as ei:
        read_network(g)
    assert "undirected" in expect_error(ei, g, _line_containing(und, "<graph "))
    # invalid XML
    bad = good.replace("</graphml>", "</graph>")
    g = write(tmp_path / "xml.graphml", bad)
    with pytest.raises(FileFormatError) as ei:
        read_network(g)
    assert "invalid XML" in expect_error(ei, g, len(bad.splitlines()))
    # a <graph> where the closing tag should be: refused where it opens
    bad = good.replace("</graph>", "<graph>")
    g = write(tmp_path / "nested.graphml", bad)
    with pytest.raises(FileFormatError) as ei:
        read_network(g)
    assert "<graph> inside <graph>" in expect_error(ei, g, _line_containing(bad, "<graph>"))
    # non-numeric weight declared as double: line of the <data> element
    first = _line_containing(good, "<edge ")
    lines = good.splitlines()
    k = next(i for i in range(first, len(lines)) if "<data" in lines[i])
    lines[k] = lines[k].split(">")[0] + ">abc</data>"
    g = write(tmp_path / "w.graphml", "\n".join(lines) + "\n")
    with pytest.raises(FileFormatError) as ei:
        read_network(g)
    assert "abc" in expect_error(ei, g, k + 1)
    # non-numeric weight declared as string: line of the <edge> element
    G2 = paper_digraph()
    u, v = next(iter(G2.edges()))
    for a, b, d in G2.edges(data=True):
        d["weight"] = str(d["weight"])
    G2[u][v]["weight"] = "heavy"
    text = _graphml_text(G2)
    g = write(tmp_path / "ws.graphml", text)
    with pytest.raises(FileFormatError) as ei:
        read_network(g)
    line = _line_containing(text, f'<edge source="{u}" target="{v}"')
    assert "'heavy' is not a number" in expect_error(ei, g, line)
    # a node without the cluster attribute: the line of that node
    G3 = paper_digraph()
    del G3.nodes["a5"]["cluster"]
    text = _graphml_text(G3)
    g = write(tmp_path / "attr.graphml", text)
    with pytest.raises(FileFormatError) as ei:
        read_network(g)
    assert "'a5'" in expect_error(ei, g, _line_containing(text, '<node id="a5"'))


def test_graphml_parallel_edges(tmp_path):
    G = nx.MultiDiGraph(paper_digraph())
    G.add_edge("a1", "a2", weight=0.5)
    text = _graphml_text(G)
    g = write(tmp_path / "multi.graphml", text)
    with pytest.raises(FileFormatError) as ei:
        read_network(g)
    first = _line_containing(text, '<edge source="a1" target="a2"')
    second = _line_containing(text, '<edge source="a1" target="a2"', first)
    # the rule of every format: a repeated edge is refused, naming both lines
    assert f"duplicate edge 'a1' -> 'a2' (first on line {first})" in expect_error(ei, g, second)


def test_missing_files_and_unknown_clusters_argument(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_network(tmp_path / "nope.csv", "x.csv")
    g = write(tmp_path / "e.csv", GOOD_EDGES)
    with pytest.raises(FileNotFoundError):
        read_network(g, str(tmp_path / "missing.csv"))
    with pytest.raises(ClusteringError, match="neither an existing file nor a node attribute"):
        read_network(g, "cluster")
    with pytest.raises(ClusteringError, match="no clusters given"):
        read_network(g)
    with pytest.raises(FileNotFoundError):
        read_network(tmp_path / "nope.graphml")


def test_every_error_is_a_gcons_error_or_oserror(tmp_path):
    """What the CLI relies on: nothing else escapes for a bad file."""
    g = write(tmp_path / "e.csv", b"\xff\xfe\x00bad".decode("latin-1"))
    g.write_bytes(b"a,b\n\xff\xfe,c\n")
    with pytest.raises(GconsError) as ei:
        read_network(g, write(tmp_path / "c.csv", GOOD_CLUSTERS))
    expect_error(ei, g, 2)


# ---------------------------------------------------------------------------
# cluster names from a clusters file
# ---------------------------------------------------------------------------

def test_clusters_file_labels_are_the_cluster_names(tmp_path):
    """The file's labels name the clusters, in the file's order (which is
    not the sorted order of the labels here), with its representatives."""
    import pickle

    g = write(tmp_path / "e.csv", GOOD_EDGES)
    c = write(tmp_path / "c.csv", "node,cluster\nd,beta\nc,beta\nb,alpha\na,alpha\n")
    net = read_network(g, c)
    assert net.cluster_names == ("beta", "alpha")
    assert net.clusters == (("d", "c"), ("b", "a"))
    assert isinstance(net, gc_ClusteredNetwork())
    cj = write(tmp_path / "c.json", json.dumps({"x": ["a", "b"], "y": ["c", "d"]}))
    assert read_network(g, cj).cluster_names == ("x", "y")
    cj = write(tmp_path / "c2.json", json.dumps({"a": 7, "b": 7, "c": 3, "d": 3}))
    assert read_network(g, cj).cluster_names == (7, 3)
    cj = write(tmp_path / "c3.json", json.dumps([["a", "b"], ["c", "d"]]))
    assert read_network(g, cj).cluster_names == (0, 1)
    # the names travel with the network: networkx, pickling; another
    # clustering gets its own names
    G = net.to_networkx()
    assert G.nodes["d"]["cluster"] == "beta" and G.nodes["a"]["cluster"] == "alpha"
    assert pickle.loads(pickle.dumps(net)).cluster_names == ("beta", "alpha")
    assert net.with_clusters([["a", "b"], ["c", "d"]]).cluster_names == (0, 1)


def gc_ClusteredNetwork():
    from gcons_control import ClusteredNetwork

    return ClusteredNetwork


# ---------------------------------------------------------------------------
# write_network: round trips
# ---------------------------------------------------------------------------

def _named_paper(partition=True):
    """The paper's network with string nodes, named clusters, the clusters
    out of name order and non-first representatives (partition form), or
    in label form."""
    import tempfile

    from gcons_control import ClusteredNetwork

    ref = paper_network()
    nodes = [f"agent {i + 1}" for i in range(ref.n_agents)]
    if not partition:
        return ClusteredNetwork(ref.adjacency, [f"C{i + 1}" for i in ref.labels],
                                nodes=nodes, convention="in")
    # named clusters in file order come from a clusters file (read_network)
    G = nx.DiGraph()
    G.add_nodes_from(nodes)
    W = dense(ref)
    G.add_weighted_edges_from((nodes[k], nodes[l], W[l, k]) for l, k in zip(*np.nonzero(W)))
    d = tempfile.mkdtemp()
    g, c = os.path.join(d, "g.json"), os.path.join(d, "c.json")
    with open(g, "w") as fh:
        json.dump(nx.node_link_data(G), fh)
    with open(c, "w") as fh:
        json.dump({f"C{i + 1}": [nodes[k] for k in reversed(ref.cluster_positions[i])]
                   for i in reversed(range(ref.n_clusters))}, fh)
    net = read_network(g, c)
    assert net.cluster_names == ("C5", "C4", "C3", "C2", "C1")
    assert net.nodes[net.representatives[0]] == "agent 10"
    return net


import os  # noqa: E402


def _by_name(net):
    """The network as plain data keyed by the text of the names."""
    W = net.csr.adjacency.tocoo()
    edges = {(str(net.nodes[k]), str(net.nodes[l])): w
             for k, l, w in zip(W.col.tolist(), W.row.tolist(), W.data.tolist())}
    clusters = [[str(v) for v in c] for c in net.clusters]
    return edges, clusters, [str(c) for c in net.cluster_names]


@pytest.mark.parametrize("graph, clusters", [
    ("g.csv", "c.csv"), ("g.csv", "c.json"), ("g.graphml", "c.csv"),
    ("g.graphml", "c.json"), ("g.json", "c.csv"), ("g.json", "c.json")])
def test_write_network_round_trip_with_clusters_file(tmp_path, graph, clusters):
    from gcons_control.io import write_network

    net = _named_paper()
    write_network(net, tmp_path / graph, tmp_path / clusters)
    back = read_network(tmp_path / graph, tmp_path / clusters)
    assert _by_name(back) == _by_name(net)
    assert back.cluster_names == ("C5", "C4", "C3", "C2", "C1")
    if not graph.endswith(".csv"):                 # GraphML, JSON keep the node order
        assert back.nodes == net.nodes and back.clusters == net.clusters
        np.testing.assert_array_equal(dense(back), dense(net))
    assert back.final_state_groups() is not None and back.is_equitable()


@pytest.mark.parametrize("graph", ["g.graphml", "g.json"])
def test_write_network_cluster_attribute_round_trip(tmp_path, graph):
    """Without a clusters file the graph's "cluster" attribute holds the
    clusters; a label-form network comes back identical."""
    from gcons_control.io import write_network

    net = _named_paper(partition=False)
    write_network(net, tmp_path / graph)
    back = read_network(tmp_path / graph)
    assert back.nodes == net.nodes and back.clusters == net.clusters
    assert back.cluster_names == net.cluster_names == ("C1", "C2", "C3", "C4", "C5")
    np.testing.assert_array_equal(dense(back), dense(net))


def test_write_network_custom_weight_name_and_format(tmp_path):
    from gcons_control.io import write_network

    net = _named_paper()
    write_network(net, tmp_path / "g.dat", tmp_path / "c.csv", format="graphml",
                  weight="strength")
    assert 'attr.name="strength"' in (tmp_path / "g.dat").read_text()
    back = read_network(tmp_path / "g.dat", tmp_path / "c.csv", format="graphml",
                        weight="strength")
    np.testing.assert_array_equal(dense(back), dense(net))
    write_network(net, tmp_path / "g.csv", tmp_path / "c.csv", weight="w")
    assert (tmp_path / "g.csv").read_text().splitlines()[0] == "source,target,w"
    assert _by_name(read_network(tmp_path / "g.csv", tmp_path / "c.csv", weight="w")) \
        == _by_name(net)


def test_write_network_csv_text(tmp_path):
    """The CSV files, written out: edges by source then target, weights as
    exact reprs, quoted names, clusters in order with representatives first."""
    from gcons_control import ClusteredNetwork
    from gcons_control.io import write_network

    W = np.zeros((4, 4))
    W[1, 0] = W[0, 1] = 0.1 + 0.2          # 0.30000000000000004
    W[3, 2] = W[2, 3] = 1e-300
    W[2, 0] = W[3, 1] = 7.0
    net = ClusteredNetwork(W, [["b", "a,1"], ['c "x"', "d"]], nodes=["a,1", "b", 'c "x"', "d"], convention="in")
    write_network(net, tmp_path / "g.csv", tmp_path / "c.csv")
    assert (tmp_path / "g.csv").read_text() == (
        "source,target,weight\n"
        '"a,1",b,0.30000000000000004\n'
        '"a,1","c ""x""",7.0\n'
        'b,"a,1",0.30000000000000004\n'
        "b,d,7.0\n"
        '"c ""x""",d,1e-300\n'
        'd,"c ""x""",1e-300\n')
    assert (tmp_path / "c.csv").read_text() == (
        'node,cluster\nb,0\n"a,1",0\n"c ""x""",1\nd,1\n')
    back = read_network(tmp_path / "g.csv", tmp_path / "c.csv")
    assert _by_name(back)[:2] == _by_name(net)[:2]
    assert back.cluster_names == ("0", "1")        # CSV is text


def test_write_network_refuses_what_the_files_cannot_hold(tmp_path):
    from gcons_control import ClusteredNetwork
    from gcons_control.exceptions import ParameterError, ParameterTypeError
    from gcons_control.io import write_network

    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])

    def named(nodes, clusters=((0, 1), (2, 3))):
        return ClusteredNetwork(W, [[nodes[k] for k in c] for c in clusters], nodes=nodes, convention="in")

    g, c = tmp_path / "g.csv", tmp_path / "c.csv"
    cases = [
        (named(["a", " b", "c", "d"]), g, c, "whitespace"),
        (named(["a", "b", "#c", "d"]), g, c, "comment"),
        (named(["a", "b\nx", "c", "d"]), g, c, "line break"),
        (named(["a", "b", "c", ""]), g, c, "empty"),
        (named(["a", "b\tx", "c", "d"]), tmp_path / "g.graphml", None, "control"),
        (named(["a", 1, "1", "d"]), tmp_path / "g.json", c, "same text"),
        (named([("a",), "b", "c", "d"]), tmp_path / "g.json", None, "strings or integers"),
        (named(list("abcd")), g, None, "clusters_path"),
        (named(list("abcd")), tmp_path / "g.xls", c, "suffix"),
        (ClusteredNetwork(W, ["x", "x", 2, 2], convention="in"), tmp_path / "g.graphml", None, "mix"),
    ]
    for net, gp, cp, what in cases:
        with pytest.raises(GconsError, match=what):
            write_network(net, gp, cp)
    iso = ClusteredNetwork(np.array([[0, 1.0, 0], [1, 0, 0], [0, 0, 0]]), [0, 0, 1])
    with pytest.raises(ParameterError, match="no edge"):
        write_network(iso, g, c)
    write_network(iso, tmp_path / "iso.json")                  # JSON holds it
    assert read_network(tmp_path / "iso.json").n_agents == 3
    with pytest.raises(ParameterTypeError, match="ClusteredNetwork"):
        write_network(W, g, c)
    with pytest.raises(ParameterTypeError, match="weight"):
        write_network(named(list("abcd")), g, c, weight=None)
    with pytest.raises(ParameterError, match="source or target"):
        write_network(named(list("abcd")), g, c, weight="Target")


# ---------------------------------------------------------------------------
# write_network: property test over random networks and names
# ---------------------------------------------------------------------------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

# names: printable text with commas, quotes, spaces inside, non-ASCII
_TEXT = st.text(st.characters(codec="utf-8", exclude_categories=("Cc", "Cs", "Zl", "Zp")),
                min_size=1, max_size=6).filter(
    lambda s: s == s.strip() and not s.startswith("#") and "\x85" not in s)
_NAME = st.one_of(_TEXT, st.integers(-10**6, 10**6))


@st.composite
def random_networks(draw):
    """A ClusteredNetwork with random size, edges, weights (down to 1e-300
    and up to 1e300), names (strings or integers with distinct texts) and
    clustering (partition form with random representatives, or labels)."""
    from gcons_control import ClusteredNetwork

    L = draw(st.integers(2, 9))
    nodes = draw(st.lists(_NAME, min_size=L, max_size=L, unique_by=str))
    labels = draw(st.lists(st.integers(0, L - 1), min_size=L, max_size=L))
    used = sorted(set(labels))
    names = draw(st.lists(_NAME, min_size=len(used), max_size=len(used), unique_by=str))
    weight = st.one_of(st.floats(1e-300, 1e300, allow_subnormal=False),
                       st.sampled_from([1.0, 0.1, 1 / 3]))
    W = np.zeros((L, L))
    for k in range(L):                       # every node on an edge (CSV needs it)
        W[(k + 1) % L, k] = draw(weight)
    for l, k in draw(st.lists(st.tuples(st.integers(0, L - 1), st.integers(0, L - 1)),
                              max_size=2 * L)):
        if l != k:
            W[l, k] = draw(weight)
    if draw(st.booleans()):                  # partition form: order and representatives
        parts = [[nodes[k] for k in range(L) if labels[k] == c] for c in used]
        parts = [draw(st.permutations(p)) for p in draw(st.permutations(parts))]
        net = ClusteredNetwork(W, parts, nodes=nodes, allow_trivial=True, convention="in")
        # the clusters file carries names; partition form numbers them
        return net, None
    if len({type(n) for n in names}) > 1:
        names = [str(n) for n in names]      # one type: sortable labels
    rename = dict(zip(used, names))
    net = ClusteredNetwork(W, [rename[c] for c in labels], nodes=nodes, allow_trivial=True, convention="in")
    return net, tuple(net.cluster_names)


def _round_trip(net, graph, clusters):
    import tempfile

    from gcons_control.io import write_network

    with tempfile.TemporaryDirectory() as d:
        g = os.path.join(d, graph)
        c = None if clusters is None else os.path.join(d, clusters)
        write_network(net, g, c)
        return read_network(g, c, allow_trivial=True)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_networks(), st.sampled_from(["csv", "json"]))
def test_write_network_round_trip_json_exact(example, cfmt):
    """JSON graph: node names (strings and integers), node order, weights
    (bit for bit), clusters and representatives; cluster names exact from a
    JSON clusters file, as text from a CSV one."""
    net, _ = example
    back = _round_trip(net, "g.json", f"c.{cfmt}")
    assert back.nodes == net.nodes
    assert back.clusters == net.clusters
    np.testing.assert_array_equal(dense(back), dense(net))
    want = net.cluster_names if cfmt == "json" else tuple(map(str, net.cluster_names))
    assert back.cluster_names == want or (want == tuple(map(str, range(len(want))))
                                          and back.cluster_names == tuple(range(len(want))))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_networks(), st.sampled_from(["g.csv", "g.graphml"]))
def test_write_network_round_trip_text_formats(example, graph):
    """CSV and GraphML keep every name as text, weights bit for bit and the
    clusters; GraphML also the node order."""
    net, _ = example
    back = _round_trip(net, graph, "c.json")
    assert _by_name(back)[:2] == _by_name(net)[:2]
    assert back.cluster_names == net.cluster_names
    if graph.endswith(".graphml"):
        assert back.nodes == tuple(map(str, net.nodes))
        assert back.clusters == tuple(tuple(map(str, c)) for c in net.clusters)
        np.testing.assert_array_equal(dense(back), dense(net))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_networks())
def test_write_network_round_trip_cluster_attribute(example):
    """A label-form network through the graph's "cluster" attribute alone."""
    net, names = example
    if names is None:
        return
    back = _round_trip(net, "g.json", None)
    assert back.nodes == net.nodes and back.clusters == net.clusters
    assert back.cluster_names == net.cluster_names
    np.testing.assert_array_equal(dense(back), dense(net))
