"""Files and commands that never lie: every input of the report on the readers,
writers, the CLI's exit statuses, sweeps and cached results, tried again.

Expected values are derived by hand in each test (the weights of a four-node
network, Assumption 1 by the in-weights per cluster), never from the package.
"""

import errno
import io
import json
import os
import pickle
import sys
import threading

import numpy as np
import pytest
import scipy.sparse as sp

import gcons_control
from gcons_control import ClusteredNetwork
from gcons_control.cli import main
from gcons_control.exceptions import (ClusteringError, FileFormatError,
                                      GconsError, ParameterError, SweepTaskError)
from gcons_control.io import read_clusters, read_network, write_network
from gcons_control.graph.final_states import final_state_factors, final_state_groups
from gcons_control.sweeps import sweep

# a, b form cluster A, c, d cluster B; c hears 0.3 from a, d hears 0.7 from b:
# the in-weights of c and d from A differ, so Assumption 1 fails
EDGES = "a,b,1\nb,a,1\nc,d,2\nd,c,2\na,c,0.3\nb,d,0.7\n"
CLUSTERS = "a,A\nb,A\nc,B\nd,B\n"


def write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def run(capsys, argv):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def one_line_error(rc, err, status=2):
    assert rc == status, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def weights_by_name(net):
    W = net.adjacency
    W = W.toarray() if sp.issparse(W) else np.asarray(W)
    return {(net.nodes[k], net.nodes[l]): float(W[l, k])
            for l, k in zip(*np.nonzero(W))}


# ---------------------------------------------------------------------------
# silently wrong networks
# ---------------------------------------------------------------------------

def test_csv_header_shorter_than_its_rows_is_refused(tmp_path, capsys):
    g = write(tmp_path / "g.csv", "source,target\n" + EDGES)
    c = write(tmp_path / "c.csv", CLUSTERS)
    with pytest.raises(FileFormatError) as ei:
        read_network(g, c)
    assert ei.value.line == 2 and "3 field(s)" in str(ei.value)
    rc, _, err = run(capsys, ["analyze", g, "--clusters", c])
    assert "line 2" in one_line_error(rc, err)
    # with the header naming the weights, the real network fails Assumption 1
    g2 = write(tmp_path / "g2.csv", "source,target,weight\n" + EDGES)
    rc, out, _ = run(capsys, ["analyze", g2, "--clusters", c])
    assert rc == 1 and "Assumption 1 fails" in out
    assert weights_by_name(read_network(g2, c))[("a", "c")] == 0.3


def test_csv_row_longer_or_shorter_than_the_header(tmp_path):
    c = write(tmp_path / "c.csv", CLUSTERS)
    for text, line in (("source,target,weight\na,b,1,9\n", 2),
                       ("source,target,weight\na,b,1\nb,a\n", 3)):
        with pytest.raises(FileFormatError) as ei:
            read_network(write(tmp_path / "g.csv", text), c)
        assert ei.value.line == line
    with pytest.raises(FileFormatError, match="names the column 'weight' twice"):
        read_network(write(tmp_path / "g.csv", "source,target,weight,weight\n"), c)
    with pytest.raises(FileFormatError, match=r"line 3: 3 field\(s\)"):
        read_clusters(write(tmp_path / "cl.csv", "node,cluster\na,A\nb,A,x\n"))


def node_link(nodes, edges):
    return {"directed": True, "multigraph": False, "graph": {},
            "nodes": [{"id": v, "cluster": c} for v, c in nodes],
            "edges": [{"source": u, "target": v, "weight": w} for u, v, w in edges]}


NODES = [("a", "A"), ("b", "A"), ("c", "B"), ("d", "B")]
EDGE_LIST = [("a", "b", 1), ("b", "a", 1), ("c", "d", 2), ("d", "c", 2),
             ("a", "c", 0.5), ("b", "d", 0.5)]


def test_json_repeated_edge_node_or_key_is_refused(tmp_path):
    d = node_link(NODES, EDGE_LIST + [("a", "b", 7)])
    with pytest.raises(FileFormatError, match=r"edges\[6\].*duplicate edge 'a' -> 'b' "
                                              r"\(first as edges\[0\]"):
        read_network(write(tmp_path / "e.json", json.dumps(d)))
    d = node_link(NODES + [("a", "B")], EDGE_LIST)
    with pytest.raises(FileFormatError, match=r"nodes\[4\] repeats the id 'a' of nodes\[0\]"):
        read_network(write(tmp_path / "n.json", json.dumps(d)))
    text = '{"directed": true,\n "directed": true, "nodes": [], "edges": []}'
    with pytest.raises(FileFormatError) as ei:
        read_network(write(tmp_path / "k.json", text))
    assert ei.value.line == 2 and "'directed' appears twice" in str(ei.value)
    # a clusters file naming a node twice: refused, not "the last cluster wins"
    g = write(tmp_path / "g.csv", "source,target,weight\n" + EDGES)
    c = write(tmp_path / "c.json", '{"a": "A",\n "b": "A",\n "c": "B",\n "d": "B",\n'
                                    ' "a": "B"}')
    with pytest.raises(FileFormatError) as ei:
        read_network(g, c)
    assert ei.value.line == 5 and "'a' appears twice" in str(ei.value)


GRAPHML_HEAD = ('<?xml version="1.0" encoding="UTF-8"?>\n'
                '<graphml xmlns="http://graphml.graphdrawing.org/xmlns">\n'
                '<key id="w" for="edge" attr.name="weight" attr.type="double"/>\n'
                '<key id="c" for="node" attr.name="cluster" attr.type="string"/>\n')


def graphml(nodes, edges, head=GRAPHML_HEAD, graphs=1):
    body = "".join(f'<node id="{v}"><data key="c">{c}</data></node>\n' for v, c in nodes)
    body += "".join(f'<edge source="{u}" target="{v}">'
                    + ("" if w is None else f'<data key="w">{w}</data>') + "</edge>\n"
                    for u, v, w in edges)
    graph = f'<graph edgedefault="directed">\n{body}</graph>\n'
    return head + graph * graphs + "</graphml>\n"


def test_graphml_repeated_node_default_and_second_graph(tmp_path):
    text = graphml(NODES + [("a", "B")], EDGE_LIST)
    with pytest.raises(FileFormatError) as ei:
        read_network(write(tmp_path / "n.graphml", text))
    assert ei.value.line == 10 and "node 'a' is listed twice (first on line 6)" in str(ei.value)
    with pytest.raises(FileFormatError) as ei:
        read_network(write(tmp_path / "two.graphml", graphml(NODES, EDGE_LIST, graphs=2)))
    assert ei.value.line == 17 and "a second <graph> (the first is on line 5)" in str(ei.value)
    # <default> 0.5 applies to the two inter-cluster edges that carry no weight
    head = GRAPHML_HEAD.replace('attr.type="double"/>',
                                'attr.type="double"><default>0.5</default></key>')
    edges = EDGE_LIST[:4] + [("a", "c", None), ("b", "d", None)]
    net = read_network(write(tmp_path / "d.graphml", graphml(NODES, edges, head)))
    assert weights_by_name(net) == {("a", "b"): 1.0, ("b", "a"): 1.0, ("c", "d"): 2.0,
                                    ("d", "c"): 2.0, ("a", "c"): 0.5, ("b", "d"): 0.5}
    assert net.is_equitable()


@pytest.mark.parametrize("weight", ["0_5", "1_000", "\uff11", "0x1p3", " nan", "1e400",
                                    "1" + "0" * 400])
def test_numbers_as_the_format_writes_them(tmp_path, weight):
    g = write(tmp_path / "g.csv", EDGES.replace("0.3", weight))
    with pytest.raises(FileFormatError) as ei:
        read_network(g, write(tmp_path / "c.csv", CLUSTERS))
    assert ei.value.line == 5


def test_quoted_hash_is_a_name_not_a_comment(tmp_path):
    g = write(tmp_path / "g.csv", '"#a",b,1\nb,"#a",1\nc,d,2\nd,c,2\n"#a",c,0.5\nb,d,0.5\n'
                                  "# a comment\n")
    c = write(tmp_path / "c.csv", '"#a",A\nb,A\nc,B\nd,B\n')
    net = read_network(g, c)
    assert net.nodes == ("#a", "b", "c", "d") and net.n_edges == 6
    assert weights_by_name(net)[("#a", "c")] == 0.5


# ---------------------------------------------------------------------------
# lost data: atomic writers
# ---------------------------------------------------------------------------

def paper_like_net():
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 2], [0, .5, 2, 0]])
    return ClusteredNetwork(W, [["a", "b"], ["c", "d"]], nodes=list("abcd"), convention="in")


def other_net():
    W = np.array([[0, 3, 0, 0], [3, 0, 0, 0], [.25, 0, 0, 1], [0, .25, 1, 0]])
    return ClusteredNetwork(W, [["b", "a"], ["d", "c"]], nodes=list("abcd"), convention="in")


def failing_open(after_chars, exc, fail_on=None):
    """An _open_temp whose file raises ``exc`` once ``after_chars`` characters
    have been written (only for the temporary file of ``fail_on``)."""
    real = open

    def fake(path):
        fh = real(path, "w", encoding="utf-8", newline="")
        if fail_on is not None and not os.path.basename(path).startswith(f".{fail_on}."):
            return fh
        write_real, count = fh.write, [0]

        def write_some(s):
            if count[0] + len(s) > after_chars:
                write_real(s[:max(after_chars - count[0], 0)])
                raise exc
            count[0] += len(s)
            return write_real(s)

        fh.write = write_some
        return fh
    return fake


@pytest.mark.parametrize("graph, clusters", [("g.csv", "c.csv"), ("g.json", "c.json"),
                                             ("g.graphml", "c.csv")])
@pytest.mark.parametrize("exc", [OSError(errno.ENOSPC, "No space left on device"),
                                 KeyboardInterrupt()])
@pytest.mark.parametrize("fail_on", ["g", "c"])
def test_full_disk_or_interrupt_leaves_the_old_pair(tmp_path, monkeypatch, graph,
                                                    clusters, exc, fail_on):
    g, c = tmp_path / graph, tmp_path / clusters
    write_network(paper_like_net(), g, c)
    old = (g.read_bytes(), c.read_bytes())
    monkeypatch.setattr(gcons_control.io, "_open_temp",
                        failing_open(10, exc, fail_on=fail_on))
    with pytest.raises(type(exc)):
        write_network(other_net(), g, c)
    assert (g.read_bytes(), c.read_bytes()) == old
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([graph, clusters])
    back = read_network(g, c)
    assert weights_by_name(back)[("a", "c")] == 0.5            # the old network
    monkeypatch.undo()
    write_network(other_net(), g, c)                            # and a good write works
    assert weights_by_name(read_network(g, c))[("a", "c")] == 0.25


def test_written_file_keeps_the_old_permissions(tmp_path):
    g, c = tmp_path / "g.json", tmp_path / "c.json"
    write_network(paper_like_net(), g, c)
    os.chmod(g, 0o640)
    write_network(other_net(), g, c)
    assert g.stat().st_mode & 0o777 == 0o640


def test_writer_refuses_same_path_and_colliding_weight_names(tmp_path):
    net = paper_like_net()
    for same in ("x.json", "./x.json"):
        with pytest.raises(ParameterError, match="same file"):
            write_network(net, tmp_path / "x.json", tmp_path / same)
    for graph, weight in (("g.json", "source"), ("g.json", "target"), ("g.json", "key"),
                          ("g.csv", "Source"), ("g.csv", "w\nx")):
        with pytest.raises(ParameterError, match="weight="):
            write_network(net, tmp_path / graph, tmp_path / "c.csv", weight=weight)
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    with pytest.raises(ParameterError, match="weight='source'"):
        read_network(write(tmp_path / "g.json", json.dumps(node_link(NODES, EDGE_LIST))),
                     weight="source")


# ---------------------------------------------------------------------------
# bounded cost (correct answers here; the linear cost is in benchmarks/bench_io.py)
# ---------------------------------------------------------------------------

def test_graphml_with_many_self_loops(tmp_path, capsys):
    n = 2000
    nodes = [(f"v{i}", "A" if i % 2 == 0 else "B") for i in range(n)]
    edges = [(f"v{i}", f"v{i}", 1.0) for i in range(n)]
    edges += [(f"v{i}", f"v{(i + 2) % n}", 1.0) for i in range(n)]   # two rings
    edges += [(f"v{i}", f"v{i + 1}", 0.5) for i in range(0, n, 2)]   # A -> B, 0.5 each
    g = write(tmp_path / "loops.graphml", graphml(nodes, edges))
    with pytest.raises(FileFormatError) as ei:
        read_network(g)
    assert ei.value.line == 5 + n + 1 and "self-loop 'v0'" in str(ei.value)
    net = read_network(g, self_loops="ignore")
    assert net.n_edges == n + n // 2 and net.is_equitable()
    rc, out, _ = run(capsys, ["analyze", g, "--self-loops"])
    assert rc == 0, out


def test_json_clusters_with_many_non_ascii_entries(tmp_path):
    n = 20_000
    names = [f"n\u00e9{i}\u4e2d" for i in range(n)]
    labels = ["\u03b1" if i < n // 2 else "\u03b2" for i in range(n)]
    text = "{\n" + ",\n".join(f'"{v}": "{c}"' for v, c in zip(names, labels)) + "\n}\n"
    cl = read_clusters(write(tmp_path / "c.json", text))
    assert list(cl) == ["\u03b1", "\u03b2"] and cl["\u03b2"][0] == names[n // 2]
    # an unknown node deep in the file: its line, found only for the error
    g = write(tmp_path / "g.csv", "".join(f"{names[i]},{names[i + 1]}\n"
                                          for i in range(n - 2)))
    with pytest.raises(FileFormatError) as ei:
        read_network(g, tmp_path / "c.json")
    assert ei.value.line == n + 1 and repr(names[-1]) in str(ei.value)


def test_plotting_a_huge_network_is_refused_before_any_work():
    n = 100_000
    src = np.arange(n)
    net = ClusteredNetwork.from_edges(src, (src + 1) % n, None,
                                      (src >= n // 2).astype(int), n_agents=n)
    with pytest.raises(ParameterError, match=r"max_size=\(2000, 20000\)"):
        net.plot()


# ---------------------------------------------------------------------------
# crashes that read as verdicts: every one is a clear error, exit 2 (or 3)
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("name, text, needle", [
    ("deep.json", "[" * 100_000 + "]" * 100_000, "nested more than 100 levels"),
    ("digits.json", '{"directed": true, "nodes": [{"id": ' + "1" * 4301 + "}], "
                    '"edges": []}', "4301 digits"),
    ("zeros.json", json.dumps(node_link(NODES, EDGE_LIST)).replace(
        '"weight": 0.5', '"weight": 1' + "0" * 400, 1), "overflows a 64-bit float"),
    ("list.json", json.dumps(node_link(NODES, EDGE_LIST)).replace(
        '"source": "a"', '"source": ["a"]', 1), "edges[0].source is [\"a\"]"),
    ("nan.json", json.dumps(node_link(NODES, EDGE_LIST)).replace(
        '"weight": 0.5', '"weight": NaN', 1), "NaN is not a JSON value"),
    ("zeros.csv", EDGES.replace("0.3", "1" + "0" * 400), "overflows a 64-bit float"),
    ("big.csv", EDGES.replace("0.3", "1e308").replace("d,c,2", "d,c,1e308"),
     "in-degree (sum of in-weights) of node 2 overflows"),
])
def test_hostile_files_exit_2(tmp_path, capsys, name, text, needle):
    g = write(tmp_path / name, text)
    c = write(tmp_path / "c.csv", CLUSTERS)
    rc, out, err = run(capsys, ["analyze", g, "--clusters", c])
    line = one_line_error(rc, err)
    assert needle in line and str(g) in line
    assert out == ""


def test_in_degree_overflow_is_an_adjacency_error():
    W = np.array([[0, 1e308, 1e308], [1, 0, 0], [1, 0, 0]])
    with pytest.raises(ParameterError, match="in-degree .* of node 0 overflows"):
        ClusteredNetwork(W, [[0], [1, 2]])
    W[0, 2] = 1e307                                # sums to 1.1e308: finite, accepted
    assert ClusteredNetwork(W, [[0], [1, 2]]).max_in_degree == 1e308 + 1e307


def test_subnormal_weights_with_dynamics_exit_2(tmp_path, capsys):
    g = write(tmp_path / "g.csv", "".join(f"{ln.rsplit(',', 1)[0]},1e-309\n"
                                          for ln in EDGES.replace("0.3", "1").replace(
                                              "0.7", "1").split()))
    c = write(tmp_path / "c.csv", CLUSTERS)
    rc, _, err = run(capsys, ["analyze", g, "--clusters", c, "--A", "0 1; -1 0",
                              "--B", "0; 1"])
    line = one_line_error(rc, err)
    assert "coupling bounds" in line and "delta must be finite" not in line


def test_deeply_nested_matrix_argument_exit_2(tmp_path, capsys):
    g = write(tmp_path / "g.csv", "source,target,weight\n" + EDGES)
    c = write(tmp_path / "c.csv", CLUSTERS)
    for A in ("[" * 5000 + "]" * 5000, "[[0, " + "[" * 5000 + "]" * 5000 + "]]"):
        with pytest.raises(SystemExit) as ei:         # argparse's own usage error
            main(["analyze", str(g), "--clusters", str(c), "--A", A, "--B", "1"])
        err = capsys.readouterr().err
        assert ei.value.code == 2 and "Traceback" not in err and len(err) < 2000
        assert "argument --A: invalid matrix" in err


def test_non_ascii_names_on_an_ascii_stdout_exit_2(tmp_path, capsys, monkeypatch):
    g = write(tmp_path / "g.csv", "source,target,weight\n" + EDGES.replace("a", "\u00e4"))
    c = write(tmp_path / "c.csv", CLUSTERS.replace("a", "\u00e4"))
    buf = io.BytesIO()
    monkeypatch.setattr(sys, "stdout", io.TextIOWrapper(buf, encoding="ascii"))
    rc = main(["analyze", str(g), "--clusters", str(c)])
    sys.stdout.flush()
    err = capsys.readouterr().err
    assert "PYTHONIOENCODING=utf-8" in one_line_error(rc, err)
    assert buf.getvalue() == b""                     # nothing half-written


def test_internal_error_exit_3_and_debug_traceback(tmp_path, capsys, monkeypatch):
    g = write(tmp_path / "g.csv", "source,target,weight\n" + EDGES)
    c = write(tmp_path / "c.csv", CLUSTERS)

    def broken(net):
        raise np.linalg.LinAlgError("a bug")

    monkeypatch.setattr(gcons_control.graph.analysis, "analyze", broken)
    rc, out, err = run(capsys, ["analyze", g, "--clusters", c])
    line = one_line_error(rc, err, status=3)
    assert "internal error: LinAlgError: a bug" in line and "report" in line
    assert "--debug" in line and out == ""
    for argv in (["--debug", "analyze", g, "--clusters", c],
                 ["analyze", g, "--clusters", c, "--debug"]):
        rc, _, err = run(capsys, argv)
        assert rc == 3 and "Traceback" in err and "LinAlgError: a bug" in err


def test_help_documents_status_3(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "  3  internal error" in out and "--debug" in out


# ---------------------------------------------------------------------------
# sweeps: first failure, Ctrl-C, exceptions that cannot unpickle
# ---------------------------------------------------------------------------
CALLS = []


def recorded(k, rng):
    CALLS.append(k)
    if k == 2:
        raise ValueError("task two fails")
    return {"x": k}


def interrupted(k, rng):
    CALLS.append(k)
    if k == 1:
        raise KeyboardInterrupt
    return {"x": k}


def test_serial_sweep_stops_at_the_first_failure_and_on_ctrl_c():
    CALLS.clear()
    with pytest.raises(SweepTaskError) as ei:
        sweep(recorded, [{"k": k} for k in range(6)], executor="serial", progress=False)
    assert CALLS == [0, 1, 2] and isinstance(ei.value.__cause__, ValueError)
    CALLS.clear()
    with pytest.raises(KeyboardInterrupt):
        sweep(interrupted, [{"k": k} for k in range(6)], executor="serial", progress=False)
    assert CALLS == [0, 1]


class NeedsTwoArguments(Exception):
    # the lock keeps it from pickling whatever reducers are installed (importing
    # dask's distributed registers tblib's for every exception class, which
    # would rebuild this one without calling __init__)
    def __init__(self, a, b):
        super().__init__(f"{a} and {b}")
        self.lock = threading.Lock()


def raises_unpicklable(k, rng):
    raise NeedsTwoArguments("first", "second")


def slow_or_failing(k, rng, flag):
    import time

    if k == 0:
        raise ValueError("fails at once")
    time.sleep(20)                       # only reached if the sweep waits for it
    with open(flag, "w") as fh:
        fh.write("finished")
    return {"x": k}


def test_process_pool_returns_the_unpicklable_exception_as_text():
    with pytest.raises(SweepTaskError, match="NeedsTwoArguments: first and second") as ei:
        sweep(raises_unpicklable, [{"k": 0}], progress=False, max_workers=1)
    assert ei.value.__cause__ is None and "Traceback" in ei.value.remote_traceback


def test_process_pool_reports_the_first_failure_without_waiting(tmp_path):
    flag = str(tmp_path / "flag")
    with pytest.raises(SweepTaskError, match="fails at once"):
        sweep(slow_or_failing, [{"k": 1, "flag": flag}, {"k": 0, "flag": flag},
                                {"k": 2, "flag": flag}], progress=False, max_workers=2)
    assert not os.path.exists(flag)


# ---------------------------------------------------------------------------
# stale answers: data the network owns cannot be changed
# ---------------------------------------------------------------------------

def test_cached_arrays_cannot_be_reopened():
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    for net in (ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"),
                ClusteredNetwork(sp.csr_array(W), [[0, 1], [2, 3]])):
        r = net.reaches()
        arrays = [r.frobenius_order, *r.blocks, net.labels, net.cluster_order,
                  net.in_degree, net.csr.adjacency.data, net.csr.laplacian.data,
                  net.csr.adjacency.indices]
        if not net.is_sparse:
            arrays.append(net.adjacency)
        # Theorem 3's memoized factors and groups (sparse and as arrays)
        U, V = final_state_factors(net, sparse=True)
        arrays += [U.data, U.indices, V.data, V.indptr,
                   *final_state_groups(net, outputs="arrays"),
                   gcons_control.graph.topology.condensation(net).labels]
        ev = gcons_control.eigenvalues(net)      # the caller's own copy
        before = ev.copy()
        ev[:] = 99.0
        np.testing.assert_array_equal(gcons_control.eigenvalues(net), before)
        for a in arrays:
            for target in (a, a.base):
                if isinstance(target, np.ndarray):
                    with pytest.raises(ValueError):
                        target.setflags(write=True)
        assert W[2, 0] == 0.5                       # the caller's array untouched
        back = pickle.loads(pickle.dumps(net))
        for a in (back.labels, back.in_degree, back.csr.adjacency.data,
                  back.reaches().frobenius_order):
            assert not a.flags.writeable
            with pytest.raises(ValueError):
                a.setflags(write=True)
        assert back.is_equitable() and back.reaches().frobenius_order.tolist() == \
            r.frobenius_order.tolist()


def test_cluster_names_keyword():
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    net = ClusteredNetwork(W, [[1, 0], [2, 3]], cluster_names=["left", "right"], convention="in")
    assert net.cluster_names == ("left", "right") and net.clusters == ((1, 0), (2, 3))
    assert ClusteredNetwork(W, [[1, 0], [2, 3]], convention="in").cluster_names == (0, 1)
    assert ClusteredNetwork(W, ["x", "x", "y", "y"], convention="in").cluster_names == ("x", "y")
    for bad in (["one"], ["s", "s"], "ab", [["u"], "v"]):
        with pytest.raises(ClusteringError, match="cluster_names"):
            ClusteredNetwork(W, [[0, 1], [2, 3]], cluster_names=bad)
    assert net.with_clusters([[0, 1], [2, 3]]).cluster_names == (0, 1)


def test_read_network_names_clusters_with_the_keyword(tmp_path):
    g = write(tmp_path / "g.csv", "source,target,weight\n" + EDGES)
    net = read_network(g, write(tmp_path / "c.csv", "d,B\nc,B\na,A\nb,A\n"))
    assert type(net) is ClusteredNetwork and net.cluster_names == ("B", "A")
    assert net.clusters == (("d", "c"), ("a", "b"))


@pytest.mark.parametrize("fmt", ["csv", "graphml", "json"])
def test_read_network_returns_a_plain_clustered_network(tmp_path, fmt):
    """Every reader returns the public class itself (no private subclass):
    names, nodes, equality, pickling and with_clusters behave as for a
    network built in memory."""
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    built = ClusteredNetwork(W, [["p", "q"], ["r", "s"]], nodes=["p", "q", "r", "s"],
                             cluster_names=["left", "right"], convention="in")
    graph = tmp_path / f"g.{fmt}"
    clusters = tmp_path / ("c.json" if fmt == "json" else "c.csv")
    write_network(built, graph, clusters)
    net = read_network(graph, clusters)
    assert type(net) is ClusteredNetwork
    assert type(pickle.loads(pickle.dumps(net))) is ClusteredNetwork
    assert type(net.with_clusters([["p", "q", "r", "s"]], allow_trivial=True)) is ClusteredNetwork
    assert net.nodes == built.nodes and net.cluster_names == ("left", "right")
    np.testing.assert_array_equal(net.csr.adjacency.toarray(), W)


def test_every_reader_error_is_typed(tmp_path):
    """What the CLI relies on: a bad file raises a GconsError or an OSError."""
    g = write(tmp_path / "g.graphml", "<!DOCTYPE x [<!ENTITY a 'b'>]><graphml/>")
    with pytest.raises(GconsError, match="DOCTYPE"):
        read_network(g)


def test_clusters_are_in_place_before_the_graph_is_replaced(tmp_path, monkeypatch):
    """If the last step (a rename) fails, the graph on disk is still the old
    one: the clusters file is renamed first."""
    g, c = tmp_path / "g.json", tmp_path / "c.json"
    write_network(paper_like_net(), g, c)
    old_graph = g.read_bytes()
    real, calls = os.replace, []

    def replace_once(src, dst):
        calls.append(os.path.basename(dst))
        if len(calls) == 2:
            raise OSError(errno.EIO, "rename failed")
        return real(src, dst)

    monkeypatch.setattr(gcons_control.io.os, "replace", replace_once)
    with pytest.raises(OSError):
        write_network(other_net(), g, c)
    assert calls == ["c.json", "g.json"] and g.read_bytes() == old_graph
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.json", "g.json"]


def test_to_networkx_round_trip_is_as_documented():
    """to_networkx + from_networkx(G, "cluster") gives the same graph and the
    same clusters as node sets, renumbered in label form."""
    net = other_net()                                # partition form, reps b and d
    back = ClusteredNetwork.from_networkx(net.to_networkx(), "cluster")
    assert weights_by_name(back) == weights_by_name(net)
    as_sets = lambda n: {frozenset(c) for c in n.clusters}  # noqa: E731
    assert as_sets(back) == as_sets(net) == {frozenset("ab"), frozenset("cd")}
    assert [back.nodes[k] for k in back.representatives] == ["a", "c"]   # lowest node
    assert [net.nodes[k] for k in net.representatives] == ["b", "d"]
