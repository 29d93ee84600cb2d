"""The shared progress bar and the agent-model / sampling-time checks."""

import time

import control
import numpy as np
import pytest

from gcons_control._progress import progress_bar
from gcons_control._validation import check_agent, check_dt, is_discrete
from gcons_control.exceptions import ParameterError, ParameterTypeError, SamplingWarning


def test_bar_is_silent_for_short_work(capsys, monkeypatch):
    import gcons_control._progress as prog

    # work that ends before the delay prints nothing; the delay is made long
    # so that the verdict does not depend on how busy the machine is
    monkeypatch.setattr(prog, "DELAY", 1e6)
    with progress_bar(10, desc="short") as bar:
        for _ in range(10):
            bar.update()
    assert capsys.readouterr().err == ""


def test_bar_appears_after_the_delay(capsys, monkeypatch):
    import gcons_control._progress as prog

    monkeypatch.setattr(prog, "DELAY", 0.0)
    monkeypatch.setattr(prog, "_setting", "always")     # capsys is not a terminal
    with progress_bar(3, desc="eigenvalues of L-hat", unit="block") as bar:
        for _ in range(3):
            time.sleep(0.05)
            bar.update()
    err = capsys.readouterr().err
    assert "eigenvalues of L-hat" in err and "block" in err


def test_disabled_bar_is_silent_and_counts(capsys, monkeypatch):
    import gcons_control._progress as prog

    monkeypatch.setattr(prog, "DELAY", 0.0)
    with progress_bar(None, desc="quiet", enabled=False) as bar:
        bar.update(5)
        assert bar.n == 5
    assert capsys.readouterr().err == ""
    with pytest.raises(ParameterTypeError, match="progress"):
        with progress_bar(1, desc="x", enabled="yes"):
            pass


@pytest.mark.parametrize("dt, expected", [(0, 0), (None, 0), (False, 0), (0.0, 0),
                                          (True, True), (0.1, 0.1), (2, 2.0)])
def test_dt_has_python_controls_meaning(dt, expected):
    got = check_dt(dt)
    assert got == expected and type(got) is type(expected)
    assert is_discrete(got) is (expected is True or expected not in (0,))


@pytest.mark.parametrize("dt", [-0.1, float("nan"), float("inf"), "0.1", [0.1]])
def test_bad_dt(dt):
    with pytest.raises(ParameterError, match="dt"):
        check_dt(dt)


def test_a_discrete_statespace_carries_its_dt():
    sys = control.c2d(control.ss([[0, 1], [-1, 0]], [[0], [1]], np.eye(2), 0), 0.1)
    A, B, dt = check_agent(sys)
    assert dt == 0.1
    # the zero-order-hold matrices, by hand: rotation by 0.1 rad
    c, s = np.cos(0.1), np.sin(0.1)
    assert np.allclose(A, [[c, s], [-s, c]], atol=1e-14)
    assert np.allclose(B, [[1 - c], [s]], atol=1e-14)
    assert check_agent(sys, dt=0.1)[2] == 0.1
    with pytest.raises(ParameterError, match="disagrees"):
        check_agent(sys, dt=0.2)
    with pytest.raises(ParameterError, match="B must be None"):
        check_agent(sys, [[0], [1]])


def test_arrays_and_a_continuous_statespace():
    A, B, dt = check_agent([[0, 1], [-1, 0]], [[0], [1]])
    assert dt == 0 and A.shape == (2, 2) and B.shape == (2, 1)
    with pytest.warns(SamplingWarning, match="look like continuous"):     # angle pi/2
        assert check_agent([[0, 1], [-1, 0]], [[0], [1]], dt=0.5)[2] == 0.5
    sys = control.ss([[0, 1], [-1, 0]], [[0], [1]], np.eye(2), 0)
    assert check_agent(sys)[2] == 0
    with pytest.raises(ParameterTypeError, match="B"):
        check_agent([[0, 1], [-1, 0]])
