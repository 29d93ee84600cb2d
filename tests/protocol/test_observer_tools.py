"""The package's tools with the observer-based agent as a python-control agent.

``gc.agent_port(obs.sys, inputs="w", outputs="z")`` makes the observer
agent's network port; every tool then takes it in place of ``(A, B, K)``.
Expected values are computed here: the error modes ``A - delta lambda F C``
with ``F`` from ``control.lqe``, the closed loop assembled by ``np.kron``
from the observer equations and ``scipy.linalg.expm``.
"""

import control
import numpy as np
import pytest
import scipy.linalg as sla

import gcons_control as gc

from tests.references import PAPER_CLUSTERS, paper_adjacency, ref_laplacian, ref_reduced_laplacian

A = np.array([[0.0, 1.0], [-1.0, 0.0]])
B = np.array([[0.0], [1.0]])
C = np.array([[1.0, 0.0]])


def lqe_gain(Am, Cm):
    return control.lqe(Am, np.eye(2), Cm, np.eye(2), 1)[0]


def hand_loop(Am, Bm, Cm, K, F, L, delta):
    """Agent-major closed loop ([x_l; v_l] per agent) of the observer equations."""
    M_x = np.hstack([Am, -Bm @ K])
    M_v = np.hstack([np.zeros_like(Am), Am - Bm @ K])
    A_ag = np.vstack([M_x, M_v])
    Bw = np.vstack([np.zeros_like(F), -F])
    Cz = np.hstack([Cm, -Cm])
    return np.kron(np.eye(L.shape[0]), A_ag) - delta * np.kron(L, Bw @ Cz)


@pytest.fixture
def port():
    obs = gc.observer_protocol(A, B, C)
    return gc.agent_port(obs.sys, inputs="w", outputs="z"), obs


def test_port_blocks_are_the_observer(port):
    p, obs = port
    Aa, Bw, Cz = obs.port_matrices
    np.testing.assert_array_equal(p.A, Aa)
    np.testing.assert_array_equal(p.B_w, Bw)
    np.testing.assert_array_equal(p.C_z, Cz)
    np.testing.assert_array_equal(p.D_zw, 0)
    s = 0.8 + 0.3j
    np.testing.assert_allclose(p.mode_matrix(s), obs.mode(s))


def test_closed_loop_of_the_port(port):
    p, _ = port
    net = gc.paper_network()
    L = ref_laplacian(paper_adjacency())
    K = control.lqr(A, B, np.eye(2), 1)[0]
    F = lqe_gain(A, C)
    sys = gc.closed_loop(p, net, 0.7)
    np.testing.assert_allclose(np.asarray(sys.A)[:40, :40],
                               hand_loop(A, B, C, K, F, L, 0.7), atol=1e-12)


@pytest.mark.parametrize("delta", [0.05, 0.2, 0.4587, 2.5])
def test_modal_stability_verdict(port, delta):
    p, _ = port
    lam = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    F = lqe_gain(A, C)
    K = control.lqr(A, B, np.eye(2), 1)[0]
    absc = max(max(np.linalg.eigvals(A - delta * l * F @ C).real.max() for l in lam),
               np.linalg.eigvals(A - B @ K).real.max())
    ms = gc.modal_stability(p, gc.paper_network(), delta, progress=False)
    assert ms.abscissa == pytest.approx(absc, abs=1e-9)
    assert bool(ms.is_stable) == (absc < 0)


def test_admissible_coupling_discrete_against_scan():
    h = 0.5
    plant = control.c2d(control.ss(A, B, C, 0), h)
    obs = gc.observer_protocol(plant)
    p = gc.agent_port(obs.sys, inputs="w", outputs="z")
    net = gc.paper_network()
    adm = gc.admissible_coupling(p, net, progress=False)
    lam = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    F = control.dlqe(plant.A, np.eye(2), plant.C, np.eye(2), 1)[0]
    for d in np.linspace(0.02, 2.5, 60):
        ok = all(max(abs(np.linalg.eigvals(plant.A - d * l * F @ plant.C))) < 1
                 for l in lam)
        assert ok == (d in adm), d


def test_simulate_pattern_from_x0_minus_v0(port):
    p, _ = port
    net = gc.paper_network()
    L = ref_laplacian(paper_adjacency())
    R0, L0 = sla.null_space(L), sla.null_space(L.T).T
    Pi = R0 @ np.linalg.solve(L0 @ R0, L0)
    rng = np.random.default_rng(1)
    x0, v0 = rng.normal(size=(10, 2)), rng.normal(size=(10, 2))
    X0 = np.hstack([x0, v0])
    t = np.linspace(0, 80, 401)
    resp = gc.simulate(p, net, 2.5, t, X0, progress=False)
    XT = np.asarray(resp.states)[:, -1].reshape(10, 4)
    expect = (Pi @ (x0 - v0)) @ sla.expm(A * t[-1]).T
    np.testing.assert_allclose(XT[:, :2], expect, atol=1e-6)
    np.testing.assert_allclose(XT[:, 2:], 0, atol=1e-6)


def test_every_tool_takes_the_observer_result_itself():
    """The result of observer_protocol stands for its agent (its port w -> z)
    wherever an agent goes, indexes like the tuple it unpacks into, and the
    default port of its system (1 input, 2 outputs) is refused with the fix."""
    import control as ct

    from gcons_control.exceptions import DimensionError

    A, B = gc.harmonic_oscillator()
    obs = gc.observer_protocol(A, B, [[1.0, 0.0]])
    net = gc.paper_network()
    t = np.linspace(0, 2, 21)
    x0 = np.random.default_rng(0).standard_normal(4 * net.n_agents)
    by_result = gc.simulate(obs, net, 2.5, t, x0)
    by_matrices = gc.simulate(*obs.port_matrices, net, 2.5, t, x0)
    np.testing.assert_array_equal(by_result.states, by_matrices.states)
    assert gc.modal_stability(obs, net, 2.5).is_stable
    assert obs[0] is obs.sys and np.array_equal(obs[1], obs.K) and len(obs) == 3
    with pytest.raises(DimensionError, match="agent_port"):
        gc.simulate(obs.sys, net, 2.5, t, x0)
    assert isinstance(obs.sys, ct.StateSpace)


def test_consensus_gain_takes_a_system_and_weights_as_lqr_does():
    """consensus_gain(sys, Q, R) is consensus_gain(A, B, Q, R), as
    control.lqr(sys, Q, R) is control.lqr(A, B, Q, R)."""
    import control as ct

    A, B = gc.harmonic_oscillator()
    Q, R = np.diag([2.0, 1.0]), np.array([[3.0]])
    K, S, E = gc.consensus_gain(ct.ss(A, B, np.eye(2), 0), Q, R)
    K_ref, S_ref, E_ref = ct.lqr(A, B, Q, R)
    np.testing.assert_allclose(K, K_ref, rtol=1e-10)
    np.testing.assert_allclose(S, S_ref, rtol=1e-10)
    np.testing.assert_allclose(np.sort_complex(E), np.sort_complex(E_ref), rtol=1e-10)
