"""The scripts in examples/ run headless and print what they promise."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(name, *args, cwd):
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    proc = subprocess.run([sys.executable, str(EXAMPLES / name), *map(str, args)],
                          capture_output=True, text=True, timeout=300, cwd=cwd, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    return proc.stdout


def test_every_example_is_tested():
    # beyond_the_paper.py is run by tests/test_pattern.py
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(
        ["paper_example.py", "custom_network.py", "compose_control.py",
         "beyond_the_paper.py", "equitable_refinement.py"])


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


def test_paper_example_default_directory(tmp_path):
    run_example("paper_example.py", cwd=tmp_path)
    assert (tmp_path / "figures" / "network.png").is_file()


def test_equitable_refinement(tmp_path):
    out = run_example("equitable_refinement.py", tmp_path / "figs", cwd=tmp_path)
    for line in (
        "Assumption 1 holds: False",
        "Assumption 1 fails for 1 pair(s) of clusters (i, j) [[4, 2]]",
        "refined clustering: ((0, 1), (2, 3), (4, 5), (6, 7), (8,), (9,)) "
        "(equitable: True, group consensusable: True)",
        "weighted refinement:   ((0, 1), (2, 3))",
        "unweighted refinement: ((0, 1), (2,), (3,))",
    ):
        assert line in out, line
    assert (tmp_path / "figs" / "refinement.png").stat().st_size > 0


def test_custom_network(tmp_path):
    out = run_example("custom_network.py", tmp_path / "files", cwd=tmp_path)
    for line in (
        "group consensusable                               yes",
        "Theorem 3 groups (squads): {A,B} {C} {D}",
        "same adjacency: True",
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


@pytest.mark.parametrize("name", ["paper_example.py", "custom_network.py",
                                  "compose_control.py", "beyond_the_paper.py",
                                  "equitable_refinement.py"])
def test_examples_are_importable_without_running(name):
    """Importing an example (e.g. by a doc tool) must not run it."""
    code = (f"import runpy, sys; sys.argv = ['x']; "
            f"runpy.run_path({str(EXAMPLES / name)!r}, run_name='not_main')")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env=dict(os.environ, MPLBACKEND="Agg"))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
