"""Tests of the gcons-control console script (gcons_control.cli)."""

import json
import os
import re
import subprocess
import sys

import networkx as nx
import numpy as np
import pytest

from gcons_control import harmonic_oscillator, paper_network
from gcons_control.cli import main, parse_matrix

# ---------------------------------------------------------------------------
# The numbers Liu & Wong print in Section IV-B, copied from the paper (not
# from the package): "K = B^T P = [0.4142, 1.3522]", "min Re lambda(L-hat)
# = 1.09 > 0 and lambda_underline = 0.2", "delta = 1/(2 lambda_underline) =
# 2.5", "delta = 1/min 2 Re lambda(L-hat) = 0.4587"; Fig. 3: three groups,
# C1, C2, C4 together; Fig. 4: five groups, one per cluster.  Each with the
# number of decimals it is printed with.
# ---------------------------------------------------------------------------
PAPER_K = ((0.4142, 4), (1.3522, 4))
PAPER_MIN_RE_REDUCED = (1.09, 2)
PAPER_LAMBDA_UNDERLINE = (0.2, 1)
PAPER_DELTA_PATTERN = (2.5, 1)
PAPER_DELTA_GROUP = (0.4587, 4)
PAPER_GROUPS_AT_2_5 = [[0, 1, 3], [2], [4]]               # {C1,C2,C4} {C3} {C5}
PAPER_GROUPS_AT_0_4587 = [[0], [1], [2], [3], [4]]        # five groups over 40 s
PAPER_HORIZON_S = 40
LONG_HORIZON_S = 300

FIGURES = ("fig1.png", "fig2.png", "fig3.png", "fig4.png", "fig4_long.png")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------------
# fixtures: the paper's network in the three file formats
# ---------------------------------------------------------------------------

def _paper_digraph():
    net = paper_network()
    names = [f"a{i + 1}" for i in range(net.n_agents)]
    G = nx.DiGraph()
    for i, v in enumerate(names):
        G.add_node(v, cluster=f"C{net.labels[i] + 1}")
    W = np.asarray(net.adjacency)
    for l, k in zip(*np.nonzero(W)):
        G.add_edge(names[k], names[l], weight=float(W[l, k]))
    return G


@pytest.fixture
def files(tmp_path):
    G = _paper_digraph()
    out = {"dir": tmp_path}
    out["csv"] = tmp_path / "edges.csv"
    nx.write_weighted_edgelist(G, out["csv"], delimiter=",")
    out["clusters"] = tmp_path / "clusters.csv"
    out["clusters"].write_text(
        "node,cluster\n" + "".join(f"{v},{d['cluster']}\n" for v, d in G.nodes(data=True)))
    out["graphml"] = tmp_path / "net.graphml"
    nx.write_graphml(G, out["graphml"])
    out["json"] = tmp_path / "net.json"
    out["json"].write_text(json.dumps(nx.node_link_data(G), indent=1))
    return out


def run(capsys, argv):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


# ---------------------------------------------------------------------------
# paper
# ---------------------------------------------------------------------------

def _row(out, start):
    lines = [ln for ln in out.splitlines() if ln.startswith(start)]
    assert len(lines) == 1, (start, lines)
    return lines[0]


def _printed(value, decimals):
    return round(float(value), decimals)


def _columns(line):
    """quantity, published, computed, check: columns separated by 2+ spaces."""
    import re

    cols = re.split(r"\s{2,}", line.strip())
    assert len(cols) == 4, cols
    return cols


def test_paper_table_shows_the_papers_numbers_computed(capsys, tmp_path):
    rc, out, err = run(capsys, ["paper", "--out", tmp_path / "figs"])
    assert rc == 0, err
    assert "Traceback" not in out + err
    numbers = {
        "K = B^T P": None,
        "min Re lambda(L-hat)": PAPER_MIN_RE_REDUCED,
        "lambda_underline": PAPER_LAMBDA_UNDERLINE,
        "delta = 1/(2 lambda_underline)": PAPER_DELTA_PATTERN,
        "delta = 1/(2 min Re lambda(L-hat))": PAPER_DELTA_GROUP,
    }
    for start, paper in numbers.items():
        _, published, computed, check = _columns(_row(out, start))
        assert check == "match"
        if paper is None:                                   # K: two entries
            pub = [float(v) for v in published.strip("[]").split(",")]
            got = [float(v) for v in computed.strip("[]").split(",")]
            assert pub == [v for v, _ in PAPER_K]
            assert [_printed(g, d) for g, (_, d) in zip(got, PAPER_K)] == pub
        else:
            value, decimals = paper
            assert float(published) == value
            assert _printed(computed, decimals) == value
    groups = {
        f"groups at delta = 2.5 (simulation, t = {PAPER_HORIZON_S} s)": "3: {C1,C2,C4} {C3} {C5}",
        "groups at delta >= 2.5 (Theorem 3": "3: {C1,C2,C4} {C3} {C5}",
        f"groups at delta = 0.4587 (simulation, t = {PAPER_HORIZON_S} s)":
            "5: {C1} {C2} {C3} {C4} {C5}",
    }
    for start, expected in groups.items():
        _, published, computed, check = _columns(_row(out, start))
        assert published == computed == expected and check == "match"
    assert _columns(_row(out, "C5 between C1 and C3"))[2].startswith("yes")
    assert _columns(_row(out, "Assumption 1 and cluster spanning trees"))[2] == "yes, yes"
    assert "MISMATCH" not in out
    assert "10/10 published quantities match" in out
    # the honesty notes: decay rate, both horizons, the merge
    assert "decay rate 0.0620 1/s" in out
    assert f"over the plotted horizon of {PAPER_HORIZON_S} s" in out and "5 groups" in out
    assert f"at t = {LONG_HORIZON_S} s" in out
    assert "merge into the three groups of Fig. 3" in out
    assert "reconstruction" in out
    assert "Fig.-1-like" in out
    for name in FIGURES:
        p = tmp_path / "figs" / name
        assert p.is_file() and p.stat().st_size > 1000, name
        assert p.read_bytes()[:8] == PNG_MAGIC


def test_paper_json_values_are_the_papers_numbers(capsys, tmp_path):
    """The computed values, rounded to the paper's printed precision, are the
    paper's numbers; and they agree with a brute-force recomputation."""
    import scipy.linalg as sla

    from tests.references import paper_adjacency, ref_reduced_laplacian

    rc, out, err = run(capsys, ["paper", "--json", "--no-figures", "--out", tmp_path / "f"])
    assert rc == 0, err
    d = json.loads(out)
    assert d["all_match"] is True and all(r["match"] for r in d["rows"])
    assert d["seed"] == 0 and d["figures"] == [] and not (tmp_path / "f").exists()
    v = {r["key"]: r["values"] for r in d["rows"]}
    assert [_printed(k, dec) for k, (_, dec) in zip(v["K"], PAPER_K)] == [k for k, _ in PAPER_K]
    for key, (value, dec) in (("min_re_reduced", PAPER_MIN_RE_REDUCED),
                              ("lambda_underline", PAPER_LAMBDA_UNDERLINE),
                              ("delta_pattern", PAPER_DELTA_PATTERN),
                              ("delta_group", PAPER_DELTA_GROUP)):
        assert _printed(v[key], dec) == value, key
    assert v["groups_at_delta_pattern"] == PAPER_GROUPS_AT_2_5
    assert v["groups_theorem3"] == PAPER_GROUPS_AT_2_5
    assert v["groups_at_delta_group"] == PAPER_GROUPS_AT_0_4587
    # brute force: Riccati (16) with Q = I, R = 1; eigenvalues of L-hat and L
    A, B = harmonic_oscillator()
    P = sla.solve_continuous_are(A, B, np.eye(2), np.eye(1))
    np.testing.assert_allclose(v["K"], (B.T @ P).ravel(), rtol=1e-9)
    W = paper_adjacency()
    clusters = [[0, 1], [2, 3], [4, 5], [6, 7], [8, 9]]
    mre = min(np.linalg.eigvals(ref_reduced_laplacian(W, clusters)).real)
    ev = np.linalg.eigvals(np.diag(W.sum(axis=1)) - W)
    lam = min(ev.real[np.abs(ev) > 1e-9])
    assert v["min_re_reduced"] == pytest.approx(mre, rel=1e-9)
    assert v["lambda_underline"] == pytest.approx(lam, rel=1e-9)
    assert v["delta_pattern"] == pytest.approx(1 / (2 * lam), rel=1e-9)
    assert v["delta_group"] == pytest.approx(1 / (2 * mre), rel=1e-9)
    # decay rate of the slowest inter-cluster mode, lambda = 0.2 in sigma(L_G)
    notes = {n["key"]: n["values"] for n in d["notes"]}
    rate = -max(np.linalg.eigvals(A - 1 / (2 * mre) * 0.2 * B @ B.T @ P).real)
    assert notes["inter_cluster_decay_rate"]["decay_rate"] == pytest.approx(rate, rel=1e-6)
    assert notes["inter_cluster_decay_rate"]["stable"] is True
    assert notes["groups_on_paper_horizon"]["n_groups"] == 5
    assert notes["groups_on_long_horizon"]["n_groups"] == 3
    assert notes["groups_on_long_horizon"]["groups"] == PAPER_GROUPS_AT_2_5


def test_paper_reports_a_mismatch_with_exit_1(capsys, monkeypatch):
    """The comparison can fail: a published number that is not what the
    package computes is a MISMATCH and exit status 1."""
    from gcons_control.paper import reproduction

    monkeypatch.setitem(reproduction.PAPER_PUBLISHED, "lambda_underline", 0.3)
    rc, out, _ = run(capsys, ["paper", "--no-figures"])
    assert rc == 1
    _, published, _, check = _columns(_row(out, "lambda_underline"))
    assert published == "0.3" and check == "MISMATCH"
    assert "9/10 published quantities match  (MISMATCH above)" in out


def test_paper_other_seed_still_matches(capsys):
    rc, out, _ = run(capsys, ["paper", "--json", "--no-figures", "--seed", "7"])
    assert rc == 0
    assert json.loads(out)["seed"] == 7


def test_paper_bad_seed_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as ei:
        main(["paper", "--seed", "minus"])
    assert ei.value.code == 2
    assert "--seed" in capsys.readouterr().err


# ---------------------------------------------------------------------------
# analyze
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("fmt", ["csv", "graphml", "json"])
def test_analyze_each_format(capsys, files, fmt):
    argv = ["analyze", files[fmt]]
    if fmt == "csv":
        argv += ["--clusters", files["clusters"]]
    rc, out, err = run(capsys, argv)
    assert rc == 0, err
    assert "10 agents, 5 clusters" in out
    assert "Assumption 1 (external equitable partition)       yes" in out
    assert "group consensusable" in _row(out, "group consensusable") and \
        _row(out, "group consensusable").endswith("yes")
    assert "final groups (Theorem 3)" in out
    assert "\n  C1: a1, a2\n" in out and "\n  C5: a9, a10\n" in out
    assert out.rstrip().endswith("verdict: passes every check (exit status 0)")
    assert err == ""


def test_analyze_with_dynamics_prints_gain_bounds_and_stability(capsys, files):
    rc, out, err = run(capsys, ["analyze", files["graphml"], "--A", "0 1; -1 0",
                                "--B", "0; 1"])
    assert rc == 0, err
    assert "K = [[0.41421, 1.35219]]" in out
    assert "Coupling bounds" in out and "0.45867" in out and "2.5" in out
    assert "group bound, eq. (17)" in out and "pattern bound, eq. (23)" in out
    assert "NOT stable" not in out
    rc, out, err = run(capsys, ["analyze", files["graphml"], "--A", "[[0,1],[-1,0]]",
                                "--B", "[[0],[1]]", "--delta", "0.01"])
    assert rc == 0
    assert "delta = 0.01 (--delta)" in out


@pytest.mark.parametrize("fmt", ["csv", "graphml", "json"])
def test_analyze_json_parses(capsys, files, fmt):
    argv = ["analyze", files[fmt], "--json", "--A", "0 1; -1 0", "--B", "0; 1",
            "--delta", "0.3"]
    if fmt == "csv":
        argv += ["--clusters", files["clusters"]]
    rc, out, err = run(capsys, argv)
    assert rc == 0, err
    d = json.loads(out)
    assert d["analysis"]["consensusable"] is True
    # the paper's groups {C1, C2, C4} {C3} {C5}, in the file's cluster names
    assert d["analysis"]["final_state_groups"] == [["C1", "C2", "C4"], ["C3"], ["C5"]]
    assert d["nodes"][0] == "a1"
    assert np.allclose(d["gain"]["K"], [[0.41421356, 1.35219345]])
    assert d["bounds"]["pattern"] == pytest.approx(2.5)
    (ms,) = d["modal_stability"]
    assert ms["delta"] == 0.3 and ms["group_consensus"] is True


def test_analyze_not_equitable_reports_and_exits_1(capsys, tmp_path):
    g = tmp_path / "e.csv"
    g.write_text("a,b\nb,a\nc,d\nd,c\na,c\n")          # d hears nothing from {a, b}
    c = tmp_path / "c.csv"
    c.write_text("a,1\nb,1\nc,2\nd,2\n")
    rc, out, err = run(capsys, ["analyze", g, "--clusters", c, "--A", "0 1; -1 0",
                                "--B", "0; 1"])
    assert rc == 1, err
    assert "Assumption 1 fails" in out
    assert "Coupling bounds: none" in out
    assert out.rstrip().endswith("verdict: fails: Assumption 1 fails (exit status 1)")


def test_analyze_unit_weights_option(capsys, files):
    from gcons_control import analyze
    from gcons_control.io import read_network

    rc, out, _ = run(capsys, ["analyze", files["graphml"], "--weight", "none", "--json"])
    assert rc == 0
    got = json.loads(out)["analysis"]["lambda_underline"]
    expected = analyze(read_network(files["graphml"], weight=None)).lambda_underline
    assert got == pytest.approx(expected)
    assert got != pytest.approx(0.2)            # the weighted network's value


# ---------------------------------------------------------------------------
# errors: one line on stderr, exit status 2, no traceback
# ---------------------------------------------------------------------------

def _assert_one_line_error(rc, out, err, *needles):
    assert rc == 2
    assert "Traceback" not in out + err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("gcons-control: error: ")
    for s in needles:
        assert str(s) in lines[0], (s, lines[0])


def test_malformed_csv_graph_exit_2(capsys, files):
    bad = files["dir"] / "bad.csv"
    bad.write_text("source,target,weight\na1,a2,1\na2,a1,one\n")
    rc, out, err = run(capsys, ["analyze", bad, "--clusters", files["clusters"]])
    _assert_one_line_error(rc, out, err, bad, "line 3", "not a number")


def test_malformed_clusters_file_exit_2(capsys, files):
    bad = files["dir"] / "badclusters.csv"
    bad.write_text(files["clusters"].read_text() + "ghost,C9\n")
    rc, out, err = run(capsys, ["analyze", files["csv"], "--clusters", bad])
    _assert_one_line_error(rc, out, err, bad, "line 12", "unknown node 'ghost'")


def test_undirected_graphml_and_bad_json_exit_2(capsys, files):
    und = files["dir"] / "und.graphml"
    nx.write_graphml(_paper_digraph().to_undirected(), und)
    rc, out, err = run(capsys, ["analyze", und])
    _assert_one_line_error(rc, out, err, und, "line ", "undirected")
    bad = files["dir"] / "bad.json"
    bad.write_text('{"directed": true,\n "nodes": [}\n')
    rc, out, err = run(capsys, ["analyze", bad])
    _assert_one_line_error(rc, out, err, bad, "line 2", "invalid JSON")


def test_missing_file_and_bad_clusters_argument_exit_2(capsys, files):
    rc, out, err = run(capsys, ["analyze", files["dir"] / "nope.csv", "--clusters",
                                files["clusters"]])
    _assert_one_line_error(rc, out, err, "nope.csv", "No such file")
    rc, out, err = run(capsys, ["analyze", files["csv"]])
    _assert_one_line_error(rc, out, err, "edges.csv", "no clusters given")
    rc, out, err = run(capsys, ["analyze", files["csv"], "--clusters", "C"])
    _assert_one_line_error(rc, out, err, "edges.csv", "neither an existing file")


def test_bad_dynamics_exit_2(capsys, files):
    rc, out, err = run(capsys, ["analyze", files["graphml"], "--A", "0 1; -1 0",
                                "--B", "1; 2; 3"])
    _assert_one_line_error(rc, out, err, "--A/--B", "B matrix")
    rc, out, err = run(capsys, ["analyze", files["graphml"], "--A", "1 0; 0 1",
                                "--B", "0; 1"])
    _assert_one_line_error(rc, out, err, "not stabilizable")


@pytest.mark.parametrize("argv, needle", [
    (["analyze", "g.csv", "--A", "0 1; x 0", "--B", "1"], "--A"),
    (["analyze", "g.csv", "--A", "1 2; 3", "--B", "1"], "row 2"),
    (["analyze", "g.csv", "--A", "0 1; -1 0"], "--A and --B"),
    (["analyze", "g.csv", "--delta", "1"], "need --A and --B"),
    (["analyze", "g.csv", "--A", "1", "--B", "1", "--delta", "0"], "--delta"),
    (["analyze", "g.csv", "--format", "xls"], "--format"),
    ([], "COMMAND"),
])
def test_argument_errors_exit_2(capsys, argv, needle):
    with pytest.raises(SystemExit) as ei:
        main(argv)
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_hurwitz_warning_is_one_line(capsys, files):
    rc, out, err = run(capsys, ["analyze", files["graphml"], "--A", "-1 0; 0 -2",
                                "--B", "1; 1"])
    assert rc == 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gcons-control: warning: HurwitzWarning")


# ---------------------------------------------------------------------------
# parse_matrix
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("text, expected", [
    ("0 1; -1 0", [[0, 1], [-1, 0]]),
    ("[0, 1; -1, 0]", [[0, 1], [-1, 0]]),
    ("0;1", [[0], [1]]),
    ("2", [[2]]),
    ("1e-3 2.5", [[1e-3, 2.5]]),
    ("[[0, 1], [-1, 0]]", [[0, 1], [-1, 0]]),
    ("[0, 1]", [0, 1]),
    ("0 1;\n-1 0;", [[0, 1], [-1, 0]]),
])
def test_parse_matrix(text, expected):
    np.testing.assert_array_equal(parse_matrix(text), np.array(expected, dtype=float))


@pytest.mark.parametrize("text", ["", "a b", "1 2; 3", "[[1, 2], [3]]", "[1 2", "1 inf",
                                  "[[1,", "1;;2"])
def test_parse_matrix_errors(text):
    with pytest.raises(ValueError):
        parse_matrix(text)


# ---------------------------------------------------------------------------
# entry points (each test starts fresh interpreters: seconds each, marked slow)
# ---------------------------------------------------------------------------

def _env():
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("PYTHONWARNINGS", None)
    return env


@pytest.mark.slow
def test_python_dash_m_entry_point(files):
    proc = subprocess.run(
        [sys.executable, "-m", "gcons_control", "analyze", str(files["csv"]),
         "--clusters", str(files["clusters"]), "--json"],
        capture_output=True, text=True, env=_env())
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["analysis"]["consensusable"] is True
    bad = files["dir"] / "bad.csv"
    bad.write_text("a1,a2\na2\n")
    proc = subprocess.run(
        [sys.executable, "-m", "gcons_control", "analyze", str(bad),
         "--clusters", str(files["clusters"])],
        capture_output=True, text=True, env=_env())
    assert proc.returncode == 2
    assert "Traceback" not in proc.stdout + proc.stderr
    assert f"{bad}, line 2:" in proc.stderr


@pytest.mark.slow
def test_console_script_if_installed(files):
    exe = os.path.join(os.path.dirname(sys.executable), "gcons-control")
    if not os.path.exists(exe):
        pytest.skip("gcons-control console script not installed next to python")
    proc = subprocess.run([exe, "analyze", str(files["json"])], capture_output=True,
                          text=True, env=_env())
    assert proc.returncode == 0, proc.stderr
    assert "group consensusable" in proc.stdout


# ---------------------------------------------------------------------------
# exit status: 0 passes every check, 1 analysed and fails one, 2 bad input
# ---------------------------------------------------------------------------

def _files(tmp_path, edges, clusters):
    g = tmp_path / "g.csv"
    g.write_text("source,target,weight\n" + "".join(f"{u},{v},{w}\n" for u, v, w in edges))
    c = tmp_path / "c.csv"
    c.write_text("node,cluster\n" + "".join(f"{v},{k}\n" for v, k in clusters))
    return g, c


def _verdict(out):
    return out.rstrip().splitlines()[-1]


def _analyze_pq(capsys, tmp_path, edges, *extra):
    """`analyze` of a graph on nodes a, b (cluster P) and c, d (cluster Q)."""
    g, c = _files(tmp_path, edges, [("a", "P"), ("b", "P"), ("c", "Q"), ("d", "Q")])
    return run(capsys, ["analyze", g, "--clusters", c, *extra])


def test_exit_1_when_not_weakly_connected(capsys, tmp_path):
    """{a, b} and {c, d}, each a two-way pair, no edge between them: the
    clustering is equitable (no inter-cluster weights), each cluster is
    spanned by a tree and G's forest (2 trees) equals the quotient's (two
    isolated clusters), but G is not weakly connected (Sec. II-C)."""
    edges = [("a", "b", 1), ("b", "a", 1), ("c", "d", 1), ("d", "c", 1)]
    rc, out, err = _analyze_pq(capsys, tmp_path, edges)
    assert rc == 1, err
    assert _verdict(out) == ("verdict: fails: not weakly connected (Sec. II-C) "
                             "(exit status 1)")
    rc, out, _ = _analyze_pq(capsys, tmp_path, edges, "--json")
    d = json.loads(out)
    assert rc == 1 and d["exit_status"] == 1
    assert d["checks_failed"] == ["not weakly connected (Sec. II-C)"]


def test_exit_1_without_cluster_spanning_trees(capsys, tmp_path):
    """Cluster Q = {c, d} hears nobody (c -> a and d -> b only): c and d are
    both roots, so no tree spans Q (Theorem 2); G needs 2 trees, the quotient
    (Q -> P) one (Theorem 1).  P's nodes each hear 1 from Q: equitable."""
    rc, out, err = _analyze_pq(capsys, tmp_path, [("a", "b", 1), ("b", "a", 1),
                                                  ("c", "a", 1), ("d", "b", 1)])
    assert rc == 1, err
    assert _verdict(out) == ("verdict: fails: no cluster spanning trees (Theorem 2); "
                             "not group consensusable (Theorem 1) (exit status 1)")
    assert "\n  P: a, b\n  Q: c, d\n" in out


def test_exit_1_when_delta_gives_no_group_consensus(capsys, tmp_path):
    """Scalar unstable agents x' = x + u: the Riccati gain (Q = R = 1) is
    K = 1 + sqrt(2) (2P - P^2 + 1 = 0), and 1 - delta lambda K < 0 needs
    delta > 1 / (K Re lambda); with delta = 1e-3 and the eigenvalues of
    L-hat of this network (at most 2.5) the mode is unstable."""
    edges = [("a", "b", 1), ("b", "a", 1), ("c", "d", 1), ("d", "c", 1),
             ("a", "c", 0.5), ("b", "d", 0.5)]
    rc, out, err = _analyze_pq(capsys, tmp_path, edges, "--A", "1", "--B", "1",
                               "--delta", "0.001")
    assert rc == 1, err
    assert "K = [[2.41421]]" in out
    assert "group consensus, sigma(L-hat) modes (Theorem 1): stable: no" in out
    assert _verdict(out) == "verdict: fails: no group consensus at delta = 0.001 (exit status 1)"
    # at a delta above 1 / (K min Re lambda(L-hat)) every mode is stable
    rc, out, _ = _analyze_pq(capsys, tmp_path, edges, "--A", "1", "--B", "1", "--delta", "10")
    assert rc == 0 and "stable: yes" in out and "stable: no" not in out


def test_help_documents_the_exit_status(capsys):
    for argv in (["--help"], ["analyze", "--help"], ["paper", "--help"]):
        with pytest.raises(SystemExit) as ei:
            main(argv)
        assert ei.value.code == 0
        out = capsys.readouterr().out
        assert "exit status:" in out
        assert "0  paper: every published number matches; analyze: the network passes" in out
        assert "2  bad input" in out
    from gcons_control import cli

    assert "Exit status" in cli.__doc__ and "2     Bad input" in cli.__doc__


# ---------------------------------------------------------------------------
# errors in command-line terms
# ---------------------------------------------------------------------------

_PYTHON_KEYWORD = re.compile(r"\b[a-z_]+=")


def _assert_cli_terms(err, *options):
    assert _PYTHON_KEYWORD.search(err) is None, err       # no `clusters=`, `weight=None`
    for o in options:
        assert o in err, (o, err)


def test_error_messages_use_command_line_options(capsys, files, tmp_path):
    rc, out, err = run(capsys, ["analyze", files["csv"]])
    _assert_one_line_error(rc, out, err, "no clusters given")
    _assert_cli_terms(err, "--clusters FILE")
    assert "Python" not in err
    # GraphML edges carry "weight", asked for "w"
    rc, out, err = run(capsys, ["analyze", files["graphml"], "--weight", "w"])
    _assert_one_line_error(rc, out, err, "has no weight attribute 'w'")
    _assert_cli_terms(err, "--weight NAME", "--weight none")
    # a CSV row without its weight
    bad = tmp_path / "row.csv"
    bad.write_text("a1,a2,1\na2,a1\n")
    rc, out, err = run(capsys, ["analyze", bad, "--clusters", files["clusters"]])
    _assert_one_line_error(rc, out, err, "line 2", "no weight")
    _assert_cli_terms(err, "--weight none")
    # a self-loop, a trivial clustering, an unknown suffix
    loop = tmp_path / "loop.csv"
    loop.write_text("a,b\nb,a\na,a\n")
    one = tmp_path / "one.csv"
    one.write_text("a,X\nb,X\n")
    rc, out, err = run(capsys, ["analyze", loop, "--clusters", one])
    _assert_one_line_error(rc, out, err, "line 3", "self-loop")
    _assert_cli_terms(err, "--self-loops")
    rc, out, err = run(capsys, ["analyze", loop, "--clusters", one, "--self-loops"])
    _assert_one_line_error(rc, out, err)
    _assert_cli_terms(err, "--allow-trivial")
    rc, out, err = run(capsys, ["analyze", loop, "--clusters", one, "--self-loops",
                                "--allow-trivial"])
    assert rc in (0, 1) and err == ""
    dat = tmp_path / "g.dat"
    dat.write_text(files["csv"].read_text())
    rc, out, err = run(capsys, ["analyze", dat, "--clusters", files["clusters"]])
    _assert_one_line_error(rc, out, err, "cannot tell the graph format")
    _assert_cli_terms(err, "--format {csv,graphml,json}")
    rc, out, err = run(capsys, ["analyze", files["csv"], "--clusters", "C"])
    _assert_one_line_error(rc, out, err, "--clusters 'C' is neither")


def test_cli_message_translation():
    from gcons_control.cli import _cli_message

    assert _cli_message("pass weight=None for unit weights") == \
        "pass --weight none for unit weights"
    assert _cli_message("name it with weight=, or pass weight=None") == \
        "name it with --weight NAME, or pass --weight none"
    assert _cli_message("spread by more than eep_tol=1e-09 times") == \
        "spread by more than --eep-tol 1e-09 times"
    assert _cli_message("remove it or pass self_loops='ignore'") == \
        "remove it or pass --self-loops"
    assert _cli_message("a\n  b") == "a b"


# ---------------------------------------------------------------------------
# reports in the user's names
# ---------------------------------------------------------------------------

def test_names_of_the_files_in_text_and_json(capsys, files, tmp_path):
    rc, out, _ = run(capsys, ["analyze", files["csv"], "--clusters", files["clusters"],
                              "--json"])
    d = json.loads(out)
    assert d["cluster_names"] == ["C1", "C2", "C3", "C4", "C5"]
    assert d["cluster_members"][0] == ["a1", "a2"]
    assert d["analysis"]["cluster_names"] == ["C1", "C2", "C3", "C4", "C5"]
    # a clusters file out of name order: the file's order and names
    c = tmp_path / "rev.csv"
    c.write_text("".join(f"a{k},G{5 - (k - 1) // 2}\n" for k in range(10, 0, -1)))
    rc, out, _ = run(capsys, ["analyze", files["csv"], "--clusters", c, "--json"])
    d = json.loads(out)
    assert rc == 0
    assert d["cluster_names"] == ["G1", "G2", "G3", "G4", "G5"]
    assert d["cluster_members"] == [["a10", "a9"], ["a8", "a7"], ["a6", "a5"],
                                    ["a4", "a3"], ["a2", "a1"]]
    # integer node names of a JSON graph stay integers in JSON
    G = nx.relabel_nodes(_paper_digraph(), {f"a{i + 1}": 100 + i for i in range(10)})
    g = tmp_path / "int.json"
    g.write_text(json.dumps(nx.node_link_data(G)))
    rc, out, _ = run(capsys, ["analyze", g, "--json"])
    d = json.loads(out)
    assert d["nodes"][:3] == [100, 101, 102] and d["cluster_members"][0] == [100, 101]
    rc, out, _ = run(capsys, ["analyze", g])
    assert "\n  C1: 100, 101\n" in out


def test_yes_no_rather_than_symbols(capsys, files):
    rc, out, _ = run(capsys, ["analyze", files["graphml"], "--A", "0 1; -1 0",
                              "--B", "0; 1"])
    mine = [ln for ln in out.splitlines() if "Theorem 1): " in ln or "Theorem 3): " in ln]
    assert mine and all(re.search(r"stable: (yes|no) \(spectral abscissa", ln)
                        for ln in mine)


# ---------------------------------------------------------------------------
# pipes that close early: no traceback, no "Broken pipe"
# ---------------------------------------------------------------------------

def _big_network_files(tmp_path, L=20000):
    """L agents in two-agent clusters on a ring of clusters (weights 1):
    a large output for --json."""
    g = tmp_path / "big.csv"
    rows = ["source,target,weight"]
    for i in range(0, L, 2):
        j = (i + 2) % L
        rows += [f"n{i},n{i + 1},1", f"n{i + 1},n{i},1", f"n{i},n{j},1", f"n{i + 1},n{j + 1},1"]
    g.write_text("\n".join(rows) + "\n")
    c = tmp_path / "big_clusters.csv"
    c.write_text("".join(f"n{i},K{i // 2}\n" for i in range(L)))
    return g, c


def _cli(*args):
    return [sys.executable, "-m", "gcons_control", *map(str, args)]


@pytest.mark.slow
def test_output_into_a_closed_pipe_is_quiet(files, tmp_path):
    """The reader is gone before anything is written (EPIPE on the first
    write, whatever the pipe's capacity): the exit status is the analysis',
    nothing on stderr."""
    bad = tmp_path / "e.csv"                        # not weakly connected: status 1
    bad.write_text("a,b\nb,a\nc,d\nd,c\n")
    (tmp_path / "c.csv").write_text("a,1\nb,1\nc,2\nd,2\n")
    for argv, status in ((("analyze", files["json"]), 0),
                         (("analyze", bad, "--clusters", tmp_path / "c.csv"), 1)):
        proc = subprocess.Popen(_cli(*argv), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, env=_env())
        proc.stdout.close()
        err = proc.stderr.read().decode()
        assert proc.wait() == status
        assert err == "", err


@pytest.mark.slow
def test_head_dash_1(tmp_path):
    """`gcons-control analyze ... --json | head -1`: head reads one line of a
    ~1 MB output and exits."""
    g, c = _big_network_files(tmp_path)
    p1 = subprocess.Popen(_cli("analyze", g, "--clusters", c, "--json"),
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    p2 = subprocess.Popen(["head", "-1"], stdin=p1.stdout, stdout=subprocess.PIPE)
    p1.stdout.close()
    first = p2.communicate()[0].decode()
    err = p1.stderr.read().decode()
    assert p1.wait() == 0
    assert first == "{\n"
    assert "Broken pipe" not in err and "Traceback" not in err and err == "", err
    # --help into a closed pipe is quiet too
    proc = subprocess.Popen(_cli("--help"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=_env())
    proc.stdout.close()
    assert proc.wait() == 0 and proc.stderr.read() == b""


# ---------------------------------------------------------------------------
# paper --dt H: the example sampled.  Reference numbers verified
# independently (brute force over delta, spectral radius of the error modes
# of the ZOH-sampled oscillators with the discrete Riccati gain, Q = I, R = 1).
# ---------------------------------------------------------------------------
SAMPLED_UPPER = {0.1: 7.387540, 0.5: 1.828722}       # group set (0, upper)
SAMPLED_FIGURES = ("sampled_coupling.png", "fig3_sampled.png", "fig4_sampled.png")


def _sampled_line(out, start):
    lines = [ln.strip() for ln in out.splitlines() if ln.strip().startswith(start)]
    assert len(lines) == 1, (start, lines)
    return lines[0]


def test_paper_dt_prints_the_reference_numbers(capsys):
    rc, out, err = run(capsys, ["paper", "--dt", "0.5", "--no-figures"])
    assert rc == 0, err
    assert "Sampled agents, h = 0.5 s" in out
    for start in ("group consensus, lambda in sigma(L-hat):",
                  "Theorem 3 pattern, nonzero lambda in sigma(L):"):
        m = re.search(r"\((\S+), (\S+)\)$", _sampled_line(out, start))
        assert float(m.group(1)) == 0.0
        assert float(m.group(2)) == pytest.approx(SAMPLED_UPPER[0.5], abs=2e-6)
    m = re.search(r"^group consensus: \((\S+), (\S+)\);",
                  _sampled_line(out, "group consensus: ("))
    assert (float(m.group(1)), float(m.group(2))) == pytest.approx((0.2687, 0.8091),
                                                                   abs=1e-4)
    assert "r = 0.7071 suffices" in out                  # 1/sqrt(2)
    line = _sampled_line(out, "delta = 2.5 (eq. (23))")
    assert "NO group consensus" in line
    assert float(re.search(r"spectral radius of the error modes ([0-9.]+)",
                           line).group(1)) == pytest.approx(1.724, abs=5e-4)
    assert re.search(r"delta = 2.5 \(eq. \(23\)\).*\n\s+sampled simulation: diverges", out)
    line = _sampled_line(out, "delta = 0.4587 (eq. (17))")
    assert ": group consensus:" in line
    assert re.search(r"delta = 0.4587 \(eq. \(17\)\).*\n\s+sampled simulation: 5 groups "
                     r"\{C1\} \{C2\} \{C3\} \{C4\} \{C5\}", out)
    m = re.search(r"at h = ([0-9.]+) s", _sampled_line(out, "delta = 2.5 leaves"))
    assert float(m.group(1)) == pytest.approx(0.3346, abs=1e-4)


def test_paper_dt_0_1_delta_2_5_works(capsys):
    rc, out, _ = run(capsys, ["paper", "--dt", "0.1", "--no-figures"])
    assert rc == 0
    m = re.search(r"\(0, (\S+)\)$", _sampled_line(out, "group consensus, lambda in"))
    assert float(m.group(1)) == pytest.approx(SAMPLED_UPPER[0.1], abs=2e-6)
    line = _sampled_line(out, "delta = 2.5 (eq. (23))")
    assert ": group consensus:" in line
    assert re.search(r"delta = 2.5 \(eq. \(23\)\).*\n\s+sampled simulation: 3 groups "
                     r"\{C1,C2,C4\} \{C3\} \{C5\}", out)


def test_paper_dt_json(capsys):
    rc, out, _ = run(capsys, ["paper", "--dt", "0.5", "--json", "--no-figures"])
    d = json.loads(out)
    assert rc == 0 and d["dt"] == 0.5 and d["exit_status"] == 0
    assert d["discrete"]["group_upper"] == pytest.approx(SAMPLED_UPPER[0.5], abs=2e-6)
    assert [r["group_consensus"] for r in d["discrete"]["deltas"]] == [False, True]


@pytest.mark.slow
def test_paper_dt_writes_the_sampled_figures(capsys, tmp_path):
    rc, out, _ = run(capsys, ["paper", "--dt", "0.1", "--out", tmp_path / "figs"])
    assert rc == 0
    for name in FIGURES + SAMPLED_FIGURES:
        data = (tmp_path / "figs" / name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 20000, name
        assert name in out


@pytest.mark.slow
def test_paper_without_dt_writes_no_sampled_figure(capsys, tmp_path):
    rc, out, _ = run(capsys, ["paper", "--out", tmp_path / "figs"])
    assert rc == 0 and "Sampled agents" not in out
    assert not any((tmp_path / "figs" / n).exists() for n in SAMPLED_FIGURES)


@pytest.mark.parametrize("value", ["0", "-0.1", "abc", "nan", "inf", "50", ""])
def test_paper_bad_dt_is_an_argparse_error(capsys, value):
    with pytest.raises(SystemExit) as ei:
        main(["paper", "--dt", value, "--no-figures"])
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert "argument --dt" in err and "Traceback" not in err


# ---------------------------------------------------------------------------
# many clusters: the report summarised, every set in a file on request
# ---------------------------------------------------------------------------

def _teams(tmp_path, n_roots=30, seed=4):
    """Clusters of 2 (a two-way pair each): roots R0.. alone, and one
    follower F<i> per root hearing roots p and p + 1 (mod n_roots), agent k
    from agent k of each, weights 1 and r.  Returns the files and the final
    groups by hand: a root alone; followers together iff they hear the same
    two roots with the same weight on each (x_p + r x_q) / (1 + r); and the
    reach of each root: itself and the followers hearing it."""
    rng = np.random.default_rng(seed)
    edges, clusters = [], []
    for i in range(n_roots):
        edges += [(f"r{i}a", f"r{i}b", 1), (f"r{i}b", f"r{i}a", 1)]
        clusters += [(f"r{i}a", f"R{i}"), (f"r{i}b", f"R{i}")]
    expected = {frozenset([f"R{i}"]) for i in range(n_roots)}
    reaches = {f"R{i}": {f"R{i}"} for i in range(n_roots)}
    by_key = {}
    for i in range(n_roots):
        p = int(rng.integers(0, n_roots // 3))         # few pairs: shared states
        q, r = (p + 1) % n_roots, float(rng.choice([1.0, 2.0]))
        edges += [(f"f{i}a", f"f{i}b", 1), (f"f{i}b", f"f{i}a", 1)]
        for k in "ab":
            edges += [(f"r{p}{k}", f"f{i}{k}", 1), (f"r{q}{k}", f"f{i}{k}", r)]
        clusters += [(f"f{i}a", f"F{i}"), (f"f{i}b", f"F{i}")]
        by_key.setdefault((p, q, r), set()).add(f"F{i}")
        reaches[f"R{p}"].add(f"F{i}")
        reaches[f"R{q}"].add(f"F{i}")
    expected |= {frozenset(v) for v in by_key.values()}
    g, c = _files(tmp_path, edges, clusters)
    return g, c, expected, {frozenset(v) for v in reaches.values()}


def test_many_clusters_are_summarised_and_written_whole_on_request(capsys, tmp_path):
    g, c, expected, reaches = _teams(tmp_path)
    out_file = tmp_path / "groups.tsv"
    rc, out, err = run(capsys, ["analyze", g, "--clusters", c, "--groups", out_file])
    assert rc == 1 and "Traceback" not in err        # 30 teams: not weakly connected
    listed = [ln for ln in out.splitlines() if re.match(r"  [RF]\d+: ", ln)]
    assert len(listed) == 20                          # of 60 clusters
    assert "  ... and 40 more (2 agents each; all of them in" in out
    assert "(all of them: --groups FILE or --json)" in out and "write_groups" not in out
    assert f"to {out_file}" in out
    rows = [ln.split("\t") for ln in out_file.read_text().splitlines()]
    groups = {frozenset(r[2:]) for r in rows if r[0] == "group"}
    assert groups == expected
    assert len([r for r in rows if r[0] == "group"]) == len(expected)
    assert {frozenset(r[2:]) for r in rows if r[0] == "reach"} == reaches
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_groups_file_in_json_and_refused_paths(capsys, tmp_path):
    g, c, _, _ = _teams(tmp_path, n_roots=6)
    out_file = tmp_path / "sets.tsv"
    rc, out, _ = run(capsys, ["analyze", g, "--clusters", c, "--groups", out_file, "--json"])
    assert json.loads(out)["groups_file"] == str(out_file) and out_file.exists()
    for bad, needle in ((c, "is an input file"), (tmp_path / "no" / "x.tsv", "no such folder"),
                        (tmp_path, "a folder rather than a file")):
        before = c.read_text()
        with pytest.raises(SystemExit) as ei:
            main(["analyze", str(g), "--clusters", str(c), "--groups", str(bad)])
        assert ei.value.code == 2
        err = capsys.readouterr().err
        assert needle in err and "--groups" in err and "Traceback" not in err
        assert c.read_text() == before
