"""Sampling slips and divergence are said, not guessed.

References: python-control's c2d (zero-order hold) and dare, dense matrix
powers of the closed loop, the exact admissible set (0, 1.8287) of the
sampled example at h = 0.5 (README, Discrete-time agents)."""

import json
import warnings

import control as ct
import numpy as np
import pytest

import gcons_control as gc
from gcons_control.exceptions import DivergenceWarning, SamplingWarning

A, B = gc.harmonic_oscillator()


def _agent(h):
    return ct.c2d(ct.ss(A, B, np.eye(2), 0), h)


def test_continuous_arrays_with_dt_warn():
    with pytest.warns(SamplingWarning, match="c2d"):
        gc.consensus_gain(A, B, dt=0.5)
    with pytest.warns(SamplingWarning, match="continuous-time"):
        gc.consensus_gain([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], dt=0.1)   # eigenvalue 0


def test_sampled_forms_are_quiet_and_agree():
    ag = _agent(0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        K1 = gc.consensus_gain(ag)[0]
        K2 = gc.consensus_gain(ag.A, ag.B, dt=0.5)[0]
        gc.consensus_gain(A, B)                                # continuous, continuous
    Kref = ct.dlqr(ag.A, ag.B, np.eye(2), np.eye(1))[0]       # python-control's gain
    np.testing.assert_allclose(K1, Kref, rtol=1e-8)
    np.testing.assert_allclose(K2, Kref, rtol=1e-8)


def test_sampled_arrays_without_dt_warn_unless_dt0():
    ag = _agent(0.5)
    with pytest.warns(SamplingWarning, match="dt=h"):
        gc.consensus_gain(ag.A, ag.B)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gc.consensus_gain(ag.A, ag.B, dt=0)                    # said: continuous


def test_diverging_sampled_run_is_said():
    ag = _agent(0.5)
    Kd = gc.consensus_gain(ag)[0]
    net = gc.paper_network()
    x0 = gc.random_initial_state(net, 2, seed=0)
    t = np.arange(0, 201) * 0.5
    with pytest.warns(DivergenceWarning, match="admissible_coupling"):
        resp = gc.simulate(ag, None, Kd, net, 2.5, t, x0)      # 2.5 outside (0, 1.8287)
    # independent: dense powers of the closed loop
    M = gc.closed_loop(ag, None, Kd, net, 2.5).A
    ref = np.linalg.matrix_power(M, 200) @ x0
    growth = np.linalg.norm(ref) / np.linalg.norm(x0)
    assert growth > 1e6
    assert resp.growth == pytest.approx(growth, rel=1e-6)
    cg = gc.consensus_groups(resp)
    assert cg.growth == pytest.approx(growth, rel=1e-6)
    head = str(cg).splitlines()[0]
    assert "state norm x" in head and f"{growth:.3g}" in head
    assert json.loads(json.dumps(cg.to_dict()))["growth"] == pytest.approx(growth, rel=1e-6)
    assert "state norm x" in str(resp)
    assert json.loads(json.dumps(resp.to_dict()))["growth"] == pytest.approx(growth,
                                                                          rel=1e-6)


def test_converging_run_is_quiet():
    ag = _agent(0.5)
    Kd = gc.consensus_gain(ag)[0]
    net = gc.paper_network()
    x0 = gc.random_initial_state(net, 2, seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DivergenceWarning)
        resp = gc.simulate(ag, None, Kd, net, 1.0, np.arange(0, 201) * 0.5, x0)
    M = gc.closed_loop(ag, None, Kd, net, 1.0).A
    ref = np.linalg.matrix_power(M, 200) @ x0
    assert resp.growth == pytest.approx(np.linalg.norm(ref) / np.linalg.norm(x0), rel=1e-6)
    assert gc.consensus_groups(np.ones((10, 2)), net).growth is None


def test_auto_route_of_the_papers_defective_example():
    # the paper's Laplacian is defective: its eigenvector matrix is singular (numpy)
    net = gc.paper_network()
    _, V = np.linalg.eig(np.asarray(net.laplacian))
    assert np.linalg.cond(V) > 1e10
    K = gc.consensus_gain(A, B)[0]
    x0 = gc.random_initial_state(net, 2, seed=0)
    t = np.linspace(0, 40, 101)
    r = gc.simulate(A, B, K, net, 2.5, t, x0)
    assert r.params["method"] == "initial_response"
    ref = gc.simulate(A, B, K, net, 2.5, t, x0, method="krylov")
    np.testing.assert_allclose(r.states, ref.states, rtol=1e-7, atol=1e-9)
    # a small diagonalizable network keeps the one-window Krylov route
    from gcons_control.graph.generators import random_equitable_network
    small = random_equitable_network(2, 3, seed=0)
    _, V = np.linalg.eig(small.laplacian.toarray())           # a sparse network
    assert np.linalg.cond(V) < 1e3
    r2 = gc.simulate(A, B, K, small, 1.0, t, np.ones(12))
    assert r2.params["method"] == "krylov"


@pytest.mark.parametrize("h, warns", [(0.5, False), (1.0, False), (1.05, True), (2.0, True)])
def test_the_one_radian_edge_within_round_off(h, warns):
    """The oscillator sampled at h has eigenvalues exp(+-i h): an angle of h rad
    per step.  h = 1 is on the edge (computed 1 + 2e-16) and stays quiet;
    beyond it the arrays cannot come from a sampling that follows the mode."""
    Ad = np.array([[np.cos(h), np.sin(h)], [-np.sin(h), np.cos(h)]])   # e^{A h} by hand
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        gc.consensus_gain(Ad, _agent(h).B, dt=h)
    assert any(issubclass(x.category, SamplingWarning) for x in w) is warns
