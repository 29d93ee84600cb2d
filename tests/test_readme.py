"""README.md's quick start is what CI runs."""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _quick_start_commands():
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```(?:bash|sh)?\n(.*?)\n```", section, flags=re.S)


def test_quick_start_has_two_commands():
    cmds = _quick_start_commands()
    assert len(cmds) == 2, cmds
    assert all("\n" not in c.strip() for c in cmds), "each command is one line"
    assert "gcons-control paper" in cmds[0]
    assert "pytest" in cmds[1]


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    test_cmd = _quick_start_commands()[1].strip()
    assert test_cmd in [line.strip() for line in ci]


def _ci_after_readme_command():
    """The lines of .ci/run after README's test command (CI's later steps)."""
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    test_cmd = _quick_start_commands()[1].strip()
    return ci[[line.strip() for line in ci].index(test_cmd) + 1:]


def test_ci_runs_the_slow_tests_second():
    steps = [ln.strip() for ln in _ci_after_readme_command()
             if ln.strip() and not ln.lstrip().startswith("#")]
    assert any(s.startswith(".venv/bin/python -m pytest -m slow") for s in steps), steps


@pytest.mark.parametrize("pytest_status, ci_status", [(0, 0), (5, 0), (1, 1), (2, 2)])
def test_ci_slow_step_exit_status(tmp_path, pytest_status, ci_status):
    """Exit status 5 of the slow step (no test selected) passes CI; any other
    failure of pytest fails it. The steps run against stand-ins: a python whose
    ``-m pytest`` exits with ``pytest_status`` (every other use succeeds), and a
    pip and a ruff that succeed (the later lint and docs steps)."""
    bin_dir = tmp_path / ".venv" / "bin"
    bin_dir.mkdir(parents=True)
    stand_ins = {"python": f'#!/bin/sh\n[ "$1 $2" = "-m pytest" ] && exit {pytest_status}\nexit 0\n',
                 "pip": "#!/bin/sh\nexit 0\n", "ruff": "#!/bin/sh\nexit 0\n"}
    for name, text in stand_ins.items():
        (bin_dir / name).write_text(text)
        (bin_dir / name).chmod(0o755)
    script = "set -euo pipefail\n" + "\n".join(_ci_after_readme_command()) + "\n"
    proc = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True,
                          text=True)
    assert proc.returncode == ci_status, proc.stderr
