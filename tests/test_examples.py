"""The scripts in examples/ run headless and print what they promise.

What they print is checked against the paper's printed numbers or against
facts derived here independently (brute force with numpy/scipy: dense
eigenvalues of ``A - delta lambda BK``, ``scipy.linalg.expm`` of eq. (4)).
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from tests.references import paper_adjacency, ref_laplacian, ref_reduced_laplacian

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
EXAMPLE_NAMES = ["paper_example.py", "custom_network.py", "compose_control.py",
                 "beyond_the_paper.py", "equitable_refinement.py", "discrete_time.py",
                 "output_feedback.py"]   # output_feedback: tests/test_output_feedback_example.py


def run_example(name, *args, cwd):
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    proc = subprocess.run([sys.executable, str(EXAMPLES / name), *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    return proc.stdout


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(EXAMPLE_NAMES)


@pytest.mark.slow
def test_paper_example(tmp_path):
    out_dir = tmp_path / "figs"
    out = run_example("paper_example.py", out_dir, cwd=tmp_path)
    for line in (
        "K = B^T P = [0.4142, 1.3522]",
        "min Re lambda(L-hat) = 1.0901",
        "lambda_underline     = 0.2000",
        "pattern bound 1/(2 lambda_underline)    = 2.5000",
        "group bound 1/(2 min Re lambda(L-hat))  = 0.4587",
        "Theorem 3 groups: {C1,C2,C4} {C3} {C5}",
        "delta = 2.5000: 3 groups at t = 40 s: {C1,C2,C4} {C3} {C5}",
        "delta = 0.4587: 5 groups at t = 40 s: {C1} {C2} {C3} {C4} {C5}",
        "decay rate 0.0620 1/s",
        "delta = 0.4587: 3 groups at t = 300 s: {C1,C2,C4} {C3} {C5}",
    ):
        assert line in out, line
    pngs = sorted(p.name for p in out_dir.glob("*.png"))
    assert pngs == ["delta_0.4587.png", "delta_0.4587_long.png", "delta_2.5.png",
                    "network.png", "spectrum.png"]
    assert all((out_dir / p).stat().st_size > 1000 for p in pngs)


@pytest.mark.slow
def test_paper_example_default_directory(tmp_path):
    run_example("paper_example.py", cwd=tmp_path)
    assert (tmp_path / "figures" / "network.png").is_file()


@pytest.mark.slow
def test_equitable_refinement(tmp_path):
    out = run_example("equitable_refinement.py", tmp_path / "figs", cwd=tmp_path)
    for line in (
        "Assumption 1 holds: False",
        # in the paper's names: C5 = {9, 10} hears unequally from C3; 9 and 10 split
        "Assumption 1 fails for 1 pair(s) of clusters (i, j) [['C5', 'C3']]",
        "refined clustering: ((1, 2), (3, 4), (5, 6), (7, 8), (9,), (10,)) "
        "(equitable: True, group consensusable: True)",
        "weighted refinement:   ((0, 1), (2, 3))",
        "unweighted refinement: ((0, 1), (2,), (3,))",
    ):
        assert line in out, line
    assert (tmp_path / "figs" / "refinement.png").stat().st_size > 0


@pytest.mark.slow
def test_custom_network(tmp_path):
    out = run_example("custom_network.py", tmp_path / "files", cwd=tmp_path)
    for line in (
        "group consensusable                               yes",
        "Theorem 3 groups (squads): {A,B} {C} {D}",
        "squads A, B, C, D; same adjacency: True",
        "agree: True",
        "Assumption 1 holds: False",
        "Assumption 1 fails for 1 pair(s) of clusters",
        "suggested equitable clusters: [['a1', 'a2', 'a3'], ['b1', 'b2'], ['c1'], "
        "['c2'], ['c3'], ['d1', 'd2', 'd3']]",
        "cluster spanning trees: False; group consensusable: False",
        "cannot be spanned by one directed tree (Theorem 2)",
        "coupling_bounds refuses: the network is not group consensusable",
    ):
        assert line in out, line
    assert (tmp_path / "files" / "robots.csv").is_file()
    assert (tmp_path / "files" / "squads.csv").is_file()
    # what it says of the command line holds: every check passes, exit status 0
    from gcons_control.cli import main

    assert main(["analyze", str(tmp_path / "files" / "robots.csv"), "--clusters",
                 str(tmp_path / "files" / "squads.csv"), "--A", "0 1; 0 0",
                 "--B", "0; 1"]) == 0


@pytest.mark.slow
def test_compose_control(tmp_path):
    out = run_example("compose_control.py", cwd=tmp_path)
    for line in (
        "closed loop: 20 states, 10 inputs",
        "1. initial_response of the 10 positions: 3 groups",
        "split: C1, C4; not reachable from agent 7: C3; reached but intact: C2, C5",
        "a cluster-wise input keeps the group consensus manifold invariant",
        "4. interconnect: 21 states",
        "poles of error_system == modal_stability poles: True",
    ):
        assert line in out, line
    err_line = next(ln for ln in out.splitlines() if ln.startswith("3. step"))
    errors = [float(tok) for tok in err_line.replace(",", " ").split() if "e-" in tok]
    assert len(errors) == 5 and max(errors) < 1e-8


_IMPORT_EACH = """
import contextlib, io, json, runpy, sys, traceback
found, paths = {}, sys.argv[1:]
for path in paths:
    sys.argv = ["x"]
    out, names = io.StringIO(), {}
    try:
        with contextlib.redirect_stdout(out):
            names = runpy.run_path(path, run_name="not_main")
        err = None
    except BaseException:
        err = traceback.format_exc()
    found[path] = [out.getvalue(), err, callable(names.get("main"))]
print(json.dumps(found))
"""


@pytest.fixture(scope="module")
def imported_examples():
    """Every example imported (``run_name != "__main__"``) in one fresh
    interpreter: ``{path: [what it printed, traceback or None, whether it
    defines main()]}``; the interpreter prints nothing else."""
    paths = [str(EXAMPLES / name) for name in EXAMPLE_NAMES]
    proc = subprocess.run([sys.executable, "-c", _IMPORT_EACH, *paths], capture_output=True,
                          text=True, env=dict(os.environ, MPLBACKEND="Agg"))
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_examples_are_importable_without_running(name, imported_examples):
    """Importing an example (e.g. by a doc tool) must not run it."""
    printed, err, has_main = imported_examples[str(EXAMPLES / name)]
    assert err is None, err
    assert printed == "" and has_main


# ---------------------------------------------------------------------------
# beyond_the_paper.py: every printed claim re-derived by brute force
# ---------------------------------------------------------------------------

A_OSC = np.array([[0.0, 1.0], [-1.0, 0.0]])          # eq. (33)
B_OSC = np.array([[0.0], [1.0]])
PAPER_CLUSTERS = [[0, 1], [2, 3], [4, 5], [6, 7], [8, 9]]


def _riccati_gain():
    P = sla.solve_continuous_are(A_OSC, B_OSC, np.eye(2), np.eye(1))    # eq. (16)
    return B_OSC.T @ P


def _abscissa(K, delta, lam):
    """max Re eig(A - delta lambda B K), dense."""
    return max(np.linalg.eigvals(A_OSC - delta * lam * B_OSC @ K).real)


def _all_hurwitz(K, delta, lams):
    return all(_abscissa(K, delta, lam) < 0 for lam in lams)


def _nonzero(ev, n_zero):
    """ev without its n_zero eigenvalues nearest 0."""
    return ev[np.argsort(np.abs(ev))[n_zero:]]


def _ring_adjacency(n_clusters=12, size=2, intra=2.0, inter=1.0):
    """The script's ring, from its description: every agent of cluster i+1
    hears inter/size from each agent of cluster i; a directed path inside
    each cluster."""
    L = n_clusters * size
    W = np.zeros((L, L))
    for i in range(n_clusters):
        nxt = (i + 1) % n_clusters
        W[nxt * size:(nxt + 1) * size, i * size:(i + 1) * size] = inter / size
        for a in range(i * size, (i + 1) * size - 1):
            W[a + 1, a] = intra
    return W, [list(range(i * size, (i + 1) * size)) for i in range(n_clusters)]


def _asymptotic_groups(W, clusters, K, delta, T, seed=0, rtol=1e-6):
    """Groups of clusters whose mean states agree at time T: scipy expm of
    eq. (4) from a random x0, clusters joined when closer than rtol times
    the largest cluster state."""
    L = W.shape[0]
    M = np.kron(np.eye(L), A_OSC) - delta * np.kron(ref_laplacian(W), B_OSC @ K)
    x = (sla.expm(M * T) @ np.random.default_rng(seed).normal(size=2 * L)).reshape(L, 2)
    means = np.array([x[c].mean(axis=0) for c in clusters])
    scale = np.linalg.norm(means, axis=1).max()
    groups = []
    for i, m in enumerate(means):
        for g in groups:
            if np.linalg.norm(means[g[0]] - m) <= rtol * scale:
                g.append(i)
                break
        else:
            groups.append([i])
    return groups


def _line(out, pattern):
    m = re.search(pattern, out, re.M)
    assert m is not None, pattern
    return m


@pytest.fixture(scope="module")
def beyond_output(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("beyond")
    out = run_example("beyond_the_paper.py", cwd=cwd)
    return out, cwd


@pytest.mark.slow
def test_beyond_the_paper_riccati_gain_works_for_every_delta(beyond_output):
    out, _ = beyond_output
    K = _riccati_gain()
    W = paper_adjacency()
    red = np.linalg.eigvals(ref_reduced_laplacian(W, PAPER_CLUSTERS))
    lap = _nonzero(np.linalg.eigvals(ref_laplacian(W)), 2)      # two root components
    for what, lams in (("group consensus", red), ("Theorem 3 pattern", lap)):
        m = _line(out, rf"^{what}\s+paper bound ([0-9.]+)\s+exact set (\S+ \S+)")
        assert m.group(2) == "(0, inf)"
        assert all(_all_hurwitz(K, d, lams) for d in np.geomspace(1e-4, 1e4, 81)), what
    assert float(_line(out, r"^group consensus\s+paper bound ([0-9.]+)").group(1)) == \
        pytest.approx(1 / (2 * min(red.real)), abs=5e-5)          # 0.4587, eq. (17)
    assert float(_line(out, r"^Theorem 3 pattern\s+paper bound ([0-9.]+)").group(1)) == \
        pytest.approx(1 / (2 * min(lap.real)), abs=5e-5)          # 2.5, eq. (23)


@pytest.mark.slow
def test_beyond_the_paper_non_riccati_gain_has_a_bounded_set(beyond_output):
    out, _ = beyond_output
    K2 = np.array([[-0.5, 1.0]])
    red = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    d_star = float(_line(out, r"group consensus, sigma\(L-hat\): \(0, ([0-9.]+)\)").group(1))
    assert _all_hurwitz(K2, d_star * (1 - 1e-5), red)
    assert not _all_hurwitz(K2, d_star * (1 + 1e-5), red)
    assert all(_all_hurwitz(K2, d, red) for d in np.linspace(1e-3, d_star * 0.999, 60))
    assert not any(_all_hurwitz(K2, d, red) for d in np.geomspace(d_star * 1.01, 1e3, 40))
    lam = float(_line(out, r"boundary [0-9.]+ set by lambda = ([0-9.]+)$").group(1))
    crit = red[np.argmin(np.abs(red - lam))]
    assert abs(crit - lam) < 1e-4
    assert abs(_abscissa(K2, d_star, crit)) < 1e-5


@pytest.mark.slow
def test_beyond_the_paper_merge_rates_are_the_quotient_mode_rates(beyond_output):
    """The group (C1, C2, C4) merges at -max Re eig(A - delta 0.2 BK):
    lambda = 0.2 is the nonzero eigenvalue of L_G."""
    out, _ = beyond_output
    K = _riccati_gain()
    red = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    rows = re.findall(r"^\{C1, C2, C4\}\s+([0-9.]+)\s+([0-9.]+)\s+0\.2\s+3$", out, re.M)
    assert len(rows) == 2                                     # delta = 0.4587 and 2.5
    for (rate, tau), delta in zip(rows, (1 / (2 * min(red.real)), 2.5)):
        expected = -_abscissa(K, delta, 0.2)
        assert float(rate) == pytest.approx(expected, rel=1e-3)
        assert float(tau) == pytest.approx(1 / expected, rel=1e-3)


@pytest.mark.slow
def test_beyond_the_paper_three_groups_for_every_delta(beyond_output):
    out, _ = beyond_output
    m = _line(out, r"groups for every delta in \[([0-9.]+), ([0-9.]+)\]: \[(\d+)\]")
    assert (float(m.group(1)), float(m.group(2)), m.group(3)) == (0.01, 100.0, "3")
    K = _riccati_gain()
    W = paper_adjacency()
    for delta in (0.01, 0.3, 2.5, 100.0):
        T = 30.0 / -_abscissa(K, delta, 0.2)                  # exp(-30): merged
        assert _asymptotic_groups(W, PAPER_CLUSTERS, K, delta, T) == [[0, 1, 3], [2], [4]]


@pytest.mark.slow
def test_beyond_the_paper_ring_threshold_and_groups(beyond_output):
    out, cwd = beyond_output
    K = _riccati_gain()
    W, clusters = _ring_adjacency()
    ev = np.linalg.eigvals(ref_laplacian(W))
    lams = _nonzero(ev, 1)                                    # one root: the whole ring
    m = _line(out, r"Theorem 3 pattern, sigma\(L\) minus 0: \(([0-9.]+), inf\)\n"
                   r"\s+paper bound: delta >= ([0-9.]+)\s+\(exact threshold [0-9.]+ vs "
                   r"paper [0-9.]+: the paper's bound is ([0-9.]+) times too large\)")
    d_star, paper, ratio = (float(g) for g in m.groups())
    assert _all_hurwitz(K, d_star * (1 + 1e-5), lams)
    assert not _all_hurwitz(K, d_star * (1 - 1e-5), lams)
    assert all(_all_hurwitz(K, d, lams) for d in np.geomspace(d_star * 1.001, 1e3, 40))
    assert paper == pytest.approx(1 / (2 * min(lams.real)), rel=1e-5)     # eq. (23)
    assert ratio == pytest.approx(paper / d_star, abs=0.006)
    # below the threshold the twelve clusters drift apart; above, one group
    n_groups = {float(d): int(g) for d, g in re.findall(
        r"^delta = ([0-9.]+): (\d+) asymptotic groups", out, re.M)}
    assert n_groups == {0.2: 12, 1.0: 1}
    assert len(_asymptotic_groups(W, clusters, K, 0.2, 200.0)) == 12
    rate = -max(_abscissa(K, 1.0, lam) for lam in lams)
    assert len(_asymptotic_groups(W, clusters, K, 1.0, 30.0 / rate)) == 1
    pngs = sorted(p.name for p in (cwd / "figures").glob("*.png"))
    assert pngs == ["admissible_coupling.png", "consensus_region.png",
                    "pattern_vs_coupling.png"]


# ---------------------------------------------------------------------------
# discrete_time.py: the sampled example, re-derived with scipy only
# ---------------------------------------------------------------------------

def _zoh_dare(h):
    """ZOH sampling (expm of [[A, B], [0, 0]] h) and the discrete Riccati gain
    K = (R + B'PB)^-1 B'PA, Q = I, R = 1."""
    M = np.zeros((3, 3))
    M[:2, :2], M[:2, 2:] = A_OSC, B_OSC
    E = sla.expm(M * h)
    Ad, Bd = E[:2, :2], E[:2, 2:]
    P = sla.solve_discrete_are(Ad, Bd, np.eye(2), np.eye(1))
    return Ad, Bd, np.linalg.solve(np.eye(1) + Bd.T @ P @ Bd, Bd.T @ P @ Ad)


def _radius(h, delta):
    Ad, Bd, K = _zoh_dare(h)
    red = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    return max(max(abs(np.linalg.eigvals(Ad - delta * lam * Bd @ K))) for lam in red)


@pytest.mark.slow
def test_discrete_time(tmp_path):
    out = run_example("discrete_time.py", tmp_path / "figs", cwd=tmp_path)
    Ad, Bd, K = _zoh_dare(0.5)
    k = [float(v) for v in _line(out, r"^K = .* = \[([^\]]*)\]").group(1).split(",")]
    assert k == pytest.approx(K.ravel(), abs=1e-6)
    upper = float(_line(out, r"^group consensus for delta in \(0, ([0-9.]+)\)").group(1))
    assert upper == pytest.approx(1.828722, abs=1e-5)          # reference number
    assert _radius(0.5, upper * (1 - 1e-6)) < 1 < _radius(0.5, upper * (1 + 1e-6))
    assert "Theorem 3 pattern for delta in (0, 1.82872" in out
    assert "same gain from the StateSpace (its dt = 0.5): True" in out
    r25 = float(_line(out, r"^delta = 2.5 .*: NO group consensus \(spectral radius of "
                           r"the error modes ([0-9.]+)\)").group(1))
    assert r25 == pytest.approx(_radius(0.5, 2.5), abs=1e-4)
    r04 = float(_line(out, r"^delta = 0.4587 .*: group consensus \(spectral radius of "
                           r"the error modes ([0-9.]+)\)").group(1))
    assert r04 == pytest.approx(_radius(0.5, 0.4587), abs=1e-4) and r04 < 1
    assert re.search(r"^simulated delta = 2.5 .*: diverges", out, re.M)
    assert "simulated delta = 0.4587 (eq. (17)): 5 groups at t = 40 s" in out
    for hk, u in re.findall(r"^  h = ([0-9.]+) s: delta < ([0-9.]+)$", out, re.M):
        hk, u = float(hk), float(u)
        assert _radius(hk, u * (1 - 1e-3)) < 1 < _radius(hk, u * (1 + 1e-3)), hk
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert pngs == ["coupling_vs_sampling.png", "sampled_trajectories.png"]
    assert all((tmp_path / "figs" / p).stat().st_size > 10000 for p in pngs)
