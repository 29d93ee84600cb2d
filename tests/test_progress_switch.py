"""progress=False reaches every inner call; the global switch; no bar into files."""

import time

import control
import numpy as np
import pytest

import gcons_control as gc
import gcons_control._progress as prog
from gcons_control.exceptions import ParameterError


@pytest.fixture
def loud(monkeypatch):
    """Bars at once, even into capsys's (non-terminal) stderr."""
    monkeypatch.setattr(prog, "DELAY", 0.0)
    monkeypatch.setattr(prog, "_setting", "always")
    monkeypatch.delenv(prog.ENV_VAR, raising=False)


@pytest.fixture
def paper():
    A, B = gc.harmonic_oscillator()
    return A, B, gc.consensus_gain(A, B)[0], gc.paper_network()


def test_admissible_coupling_quiet_includes_its_spectra(paper, loud, capsys):
    A, B, K, net = paper
    gc.admissible_coupling(A, B, K, net, progress=False)
    assert capsys.readouterr().err == ""
    # the same call with its switch on does draw (so the check above can fail)
    gc.admissible_coupling(A, B, K, net.with_clusters(net.clusters), progress=True)
    assert "admissible_coupling" in capsys.readouterr().err


def test_coupling_bounds_takes_progress(paper, loud, capsys):
    *_, net = paper
    b = gc.coupling_bounds(net, progress=False)
    assert capsys.readouterr().err == ""
    assert b.pattern == pytest.approx(2.5)          # 1 / (2 * 0.2), Section IV-B
    with pytest.raises(gc.ParameterTypeError, match="progress"):
        gc.coupling_bounds(net, progress="no")


def test_simulate_quiet_and_readable_units(paper, loud, capsys):
    A, B, K, net = paper
    x0 = np.arange(20.0)
    t = np.linspace(0, 1, 101)
    gc.simulate(A, B, K, net, 2.5, t, x0, method="krylov", progress=False)
    assert capsys.readouterr().err == ""
    gc.simulate(A, B, K, net, 2.5, t, x0, method="krylov", progress=True)
    err = capsys.readouterr().err
    assert " points/s" in err and "time point/s" not in err


def test_global_switch_silences_default_calls(paper, monkeypatch, capsys):
    A, B, K, net = paper
    monkeypatch.setattr(prog, "DELAY", 0.0)
    monkeypatch.delenv(prog.ENV_VAR, raising=False)
    old = gc.set_progress("never")
    try:
        assert gc.get_progress() == "never"
        gc.simulate(A, B, K, net, 2.5, np.linspace(0, 1, 11), np.ones(20), method="krylov")
        assert capsys.readouterr().err == ""
    finally:
        assert gc.set_progress(old) == "never"


def test_environment_variable(monkeypatch, capsys):
    monkeypatch.setattr(prog, "_setting", None)
    monkeypatch.setattr(prog, "DELAY", 0.0)
    for value, mode in [("0", "never"), ("off", "never"), ("always", "always"),
                        ("1", "always"), ("", "auto"), ("AUTO", "auto")]:
        monkeypatch.setenv(prog.ENV_VAR, value)
        assert gc.get_progress() == mode
    monkeypatch.setenv(prog.ENV_VAR, "sometimes")
    with pytest.raises(ParameterError, match="GCONS_PROGRESS"):
        gc.get_progress()
    with pytest.raises(ParameterError, match="mode"):
        gc.set_progress("loud")


def test_no_bar_when_stderr_is_not_a_terminal(monkeypatch, capsys):
    monkeypatch.setattr(prog, "_setting", "auto")
    monkeypatch.setattr(prog, "DELAY", 0.0)
    with prog.progress_bar(3, desc="table", unit="rows") as bar:
        for _ in range(3):
            time.sleep(0.01)
            bar.update()
    assert capsys.readouterr().err == ""           # capsys's stderr is no terminal


def test_quiet_reaches_nested_calls(loud, capsys):
    @prog.honours_progress
    def outer(*, progress=True):
        with prog.progress_bar(2, desc="inner", unit="rows") as bar:   # inner: default on
            bar.update(2)
    outer(progress=False)
    assert capsys.readouterr().err == ""
    outer()
    assert "inner" in capsys.readouterr().err


def test_discrete_statespace_progress_off(loud, capsys):
    A, B = gc.harmonic_oscillator()
    agent = control.c2d(control.ss(A, B, np.eye(2), 0), 0.5)
    gc.coupling_bounds(agent, gc.paper_network(), progress=False)
    assert capsys.readouterr().err == ""
