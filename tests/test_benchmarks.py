"""The benchmark scripts run (``--quick``) and print their tables.

Only that they run and report is tested here: their speed and memory
targets are measured figures, printed with a PASS/FAIL verdict by the
scripts themselves, never asserted in the test suite.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
SCRIPTS = ["bench_topology.py", "bench_spectral.py", "bench_simulation.py",
           "bench_refinement.py"]


def test_bench_all_lists_every_script():
    assert sorted(p.name for p in BENCH.glob("bench_*.py")) == sorted(SCRIPTS + ["bench_all.py"])
    text = (BENCH / "bench_all.py").read_text()
    assert all(name in text for name in SCRIPTS)


@pytest.mark.parametrize("name", SCRIPTS)
def test_quick_mode_prints_tables(name, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(BENCH / name), "--quick"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600, env=env)
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode in (0, 1), proc.stderr       # 1: a target FAILed (reported)
    out = proc.stdout
    assert "quick mode" in out
    assert "| target | measured | verdict |" in out
    n_verdicts = out.count("| PASS |") + out.count("| FAIL |")
    assert n_verdicts >= 2
