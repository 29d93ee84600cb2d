"""The benchmark scripts run (``--quick``), print their tables and give the
right answers.

Each script measures accuracy targets (an answer agrees with a dense or
brute-force reference) and speed / memory targets (ratios measured side
by side), printed with a verdict (``_bench.report``).  Only the accuracy
rows are checked here: a test fails for a wrong answer, never for a time
or a ratio (those are judged in the scripts' default and ``--full``
modes, run by hand; the figures quoted in README).  Running every script
takes minutes, so that test is marked ``slow`` (CI's second step).
"""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
SCRIPTS = ["bench_topology.py", "bench_spectral.py", "bench_simulation.py",
           "bench_refinement.py", "bench_admissible.py", "bench_modal.py", "bench_io.py",
           "bench_agent.py"]


def _bench_module():
    spec = importlib.util.spec_from_file_location("_bench", BENCH / "_bench.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_bench_all_lists_every_script():
    assert sorted(p.name for p in BENCH.glob("bench_*.py")) == sorted(SCRIPTS + ["bench_all.py"])
    text = (BENCH / "bench_all.py").read_text()
    assert all(name in text for name in SCRIPTS)


def test_a_failed_target_is_exit_status_1(capsys):
    report = _bench_module().report
    assert report([("same", True, "1e-15"), ("fast", True, "1 s", "speed")]) == 0
    assert report([("same", False, "0.1"), ("fast", True, "1 s", "speed")]) == 1
    assert report([("same", True, "1e-15"), ("small", False, "3 GB", "memory")]) == 1
    out = capsys.readouterr().out
    assert "| small | 3 GB | FAIL |" in out and "| fast | 1 s | PASS |" in out
    assert "| same | 0.1 | FAIL |" in out


def test_quick_mode_does_not_judge_timings(capsys):
    report = _bench_module().report
    assert report([("same", True, "1e-15"), ("fast", False, "9 s", "speed")],
                  quick=True) == 0
    assert report([("same", False, "0.1"), ("fast", True, "1 s", "speed")],
                  quick=True) == 1
    out = capsys.readouterr().out
    assert "| fast | 9 s | not met (quick mode, not judged) |" in out


def test_every_script_reports_through_bench_report():
    """The exit status of every script is its report's."""
    for name in SCRIPTS:
        text = (BENCH / name).read_text()
        assert "_bench.report(targets, quick=args.quick)" in text, name
        assert "sys.exit(main())" in text, name


def _verdicts(out):
    """``[(target, verdict), ...]`` of the ``| target | measured | verdict |``
    table."""
    lines = out.splitlines()
    start = lines.index("| target | measured | verdict |") + 2
    rows = []
    for ln in lines[start:]:
        if not ln.startswith("|"):
            break
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rows.append((cells[0], cells[-1]))
    return rows


def test_verdicts_of_a_quick_table(capsys):
    report = _bench_module().report
    report([("same", True, "1e-15"), ("wrong", False, "0.1"),
            ("fast", True, "1 s", "speed"), ("slow", False, "9 s", "speed"),
            ("small", True, "1 MB", "memory")], quick=True)
    assert _verdicts(capsys.readouterr().out) == [
        ("same", "PASS"), ("wrong", "FAIL"), ("fast", "met (quick mode, not judged)"),
        ("slow", "not met (quick mode, not judged)"), ("small", "met (quick mode, not judged)")]


@pytest.mark.slow
@pytest.mark.parametrize("name", SCRIPTS)
def test_quick_mode_answers_agree_with_references(name, tmp_path):
    """Every accuracy row of the script's quick run PASSes (speed and memory
    rows are printed, not judged, and not read here)."""
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(BENCH / name), "--quick"], cwd=tmp_path,
                          capture_output=True, text=True, env=env)
    assert "Traceback" not in proc.stderr, proc.stderr
    out = proc.stdout
    assert "quick mode" in out
    accuracy = [(k, v) for k, v in _verdicts(out) if v in ("PASS", "FAIL")]
    assert accuracy, out
    failed = [k for k, v in accuracy if v == "FAIL"]
    assert not failed, "\n".join(failed)
    assert proc.returncode == 0, proc.stderr
