"""The benchmark scripts run (``--quick``), print their tables and meet
their accuracy targets.

Each script measures accuracy targets (an answer agrees with a dense or
brute-force reference) and speed / memory targets (ratios measured side by
side), printed with a verdict (``_bench.report``).  A FAILed accuracy
target makes a script exit 1 in every mode, and that is a failure here.
Speed and memory are judged only in the default and ``--full`` modes (the
measured figures quoted in README): in ``--quick`` mode (CI, a shared
2-core machine) they are printed but never decide the exit status, so no
timing is a test assertion.
"""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
SCRIPTS = ["bench_topology.py", "bench_spectral.py", "bench_simulation.py",
           "bench_refinement.py", "bench_admissible.py", "bench_modal.py", "bench_io.py"]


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


@pytest.mark.parametrize("name", SCRIPTS)
def test_quick_mode_meets_every_target(name, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(BENCH / name), "--quick"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600, env=env)
    assert "Traceback" not in proc.stderr, proc.stderr
    out = proc.stdout
    assert "quick mode" in out
    assert "| target | measured | verdict |" in out
    failed = [ln for ln in out.splitlines() if ln.endswith("| FAIL |")]
    assert not failed, "\n".join(failed)
    assert proc.returncode == 0, proc.stderr
    assert out.count("| PASS |") >= 1
