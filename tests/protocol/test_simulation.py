"""Tests of gcons_control.protocol.simulation: simulate (every method and
output), the prediction (24) and random initial states.

Every trajectory is compared with ``scipy.linalg.expm`` of the dense
Kronecker matrix built here with numpy.
"""

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp

from gcons_control import _routes, _tolerances
from gcons_control.exceptions import (
    DenseTooLargeError,
    DimensionError,
    NotConsensusableError,
    NotEquitableError,
)
from gcons_control.graph.generators import random_equitable_network
from gcons_control.graph.network import ClusteredNetwork
from gcons_control.paper.example import paper_network
from gcons_control.protocol import simulation
from gcons_control.protocol.closedloop import closed_loop
from gcons_control.protocol.design import consensus_gain, coupling_bounds
from gcons_control.protocol.groups import consensus_groups
from gcons_control.protocol.modal import modal_stability
from gcons_control.protocol.simulation import (
    predicted_trajectory,
    random_initial_state,
    simulate,
)
from tests.references import PAPER_CLUSTERS, consensusable_lift, paper_adjacency

OSC_A = np.array([[0.0, 1.0], [-1.0, 0.0]])
OSC_B = np.array([[0.0], [1.0]])
OSC_K = consensus_gain(OSC_A, OSC_B)[0]
A3 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-0.5, -1.0, 0.2]])
B3 = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
K3 = consensus_gain(A3, B3)[0]

METHODS = ["initial_response", "krylov"]


def not_consensusable_network():
    W = np.zeros((4, 4))
    W[2, 0] = W[3, 1] = 1.0
    W[3, 2] = 0.5
    return ClusteredNetwork(W, [(0, 1), (2, 3)], convention="in")


def _states(resp):
    return np.asarray(resp.states)


def dense_M(A, B, K, net, delta):
    lap = net.laplacian
    lap = lap.toarray() if sp.issparse(lap) else np.asarray(lap)
    return np.kron(np.eye(lap.shape[0]), A) - delta * np.kron(lap, B @ K)


def reference(M, x0, t, idx=None):
    """expm(M (t_i - t_0)) x0 by scipy.linalg.expm, columns at idx."""
    idx = range(len(t)) if idx is None else idx
    x = np.ravel(x0)
    return np.column_stack([scipy.linalg.expm(M * (t[i] - t[0])) @ x for i in idx])


@pytest.fixture(scope="module")
def small_net():
    return random_equitable_network(3, [4, 5, 6], seed=3)


@pytest.fixture(scope="module")
def medium_net():
    return random_equitable_network(5, 30, seed=11)


# ---------------------------------------------------------------------------
# simulate: every method against expm
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("method", METHODS + ["auto"])
def test_every_method_matches_expm(small_net, method):
    t = np.linspace(0, 20, 201)
    x0 = np.random.default_rng(1).uniform(-1, 1, (small_net.n_agents, 2))
    M = dense_M(OSC_A, OSC_B, OSC_K, small_net, 2.0)
    idx = [0, 1, 7, 40, 100, 200]
    r = simulate(OSC_A, OSC_B, OSC_K, small_net, 2.0, t, x0, method=method)
    assert isinstance(r, control.TimeResponseData)
    X = _states(r)
    assert X.shape == (30, 201)
    scale = np.abs(reference(M, x0, t, idx)).max()
    assert np.max(np.abs(X[:, idx] - reference(M, x0, t, idx))) <= 1e-9 * scale
    np.testing.assert_array_equal(np.asarray(r.outputs), X)
    assert r.state_labels[:3] == ["x_0[0]", "x_0[1]", "x_1[0]"]
    used = "initial_response" if method == "auto" else method    # 30 states
    assert r.params["method"] == used


def test_paper_network_against_expm():
    net = paper_network()
    x0 = random_initial_state(net, 2, seed=5)
    t = np.linspace(0.0, 12.0, 121)
    M = dense_M(OSC_A, OSC_B, OSC_K, net, 1.3)
    for method in METHODS:
        X = _states(simulate(OSC_A, OSC_B, OSC_K, net, 1.3, t, x0, method=method))
        np.testing.assert_allclose(X[:, [0, 40, 120]], reference(M, x0, t, [0, 40, 120]),
                                   rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("states,uniform,expected", [
    (10, True, "krylov"),             # one exact Krylov window is faster
    (20, True, "krylov"),
    (24, True, "initial_response"),   # the measured range (24, 200)
    (200, True, "initial_response"),
    (202, True, "krylov"),
    (3000, True, "krylov"),
    (100, False, "krylov"),           # non-uniform grids: Krylov only
])
def test_auto_route_is_the_measured_crossover(states, uniform, expected):
    assert _routes.simulation_route(states, uniform) == expected


@pytest.mark.parametrize("states,expected", [
    (8, "initial_response"), (20, "initial_response"),    # defective: dense below 24
    (100, "initial_response"), (202, "krylov"),           # the same range above
])
def test_auto_route_of_a_defective_laplacian(states, expected):
    assert _routes.simulation_route(states, True, defective=lambda: True) == expected
    assert _routes.simulation_route(states, False, defective=lambda: True) == "krylov"


def test_auto_route_of_the_paper_example():
    """The paper's example (20 states; L has a Jordan block at 0.2) takes
    python-control's dense route, and agrees with expm of the closed loop."""
    net = paper_network()
    t = np.linspace(0.0, 20.0, 1001)
    x0 = np.random.default_rng(3).uniform(-1, 1, (10, 2))
    r = simulate(OSC_A, OSC_B, OSC_K, net, 2.5, t, x0, progress=False)
    assert r.params["method"] == "initial_response"
    M = dense_M(OSC_A, OSC_B, OSC_K, net, 2.5)
    ts = t[[0, 500, 1000]]
    np.testing.assert_allclose(_states(r)[:, [0, 500, 1000]], reference(M, x0, ts),
                               rtol=1e-9, atol=1e-9)


def test_auto_picks_krylov_for_large_and_nonuniform(medium_net, small_net):
    L = medium_net.n_agents                                 # 150 agents, 300 states
    x0 = np.random.default_rng(7).uniform(-1, 1, (L, 2))
    t = np.linspace(0, 2, 21)
    assert simulate(OSC_A, OSC_B, OSC_K, medium_net, 2.0, t, x0).params["method"] == "krylov"
    x1 = np.ones((small_net.n_agents, 2))
    tn = np.r_[0.0, 0.3, 1.0, 4.0]
    r = simulate(OSC_A, OSC_B, OSC_K, small_net, 2.0, tn, x1)
    assert r.params["method"] == "krylov"
    M = dense_M(OSC_A, OSC_B, OSC_K, small_net, 2.0)
    np.testing.assert_allclose(_states(r), reference(M, x1, tn), atol=1e-9)
    # the dense route is never taken above dense_limit
    r = simulate(OSC_A, OSC_B, OSC_K, small_net, 2.0, t, x1, dense_limit=25)
    assert r.params["method"] == "krylov"


@pytest.mark.parametrize("krylov_dim", [8, 30])
def test_krylov_medium_and_nonuniform(medium_net, krylov_dim):
    rng = np.random.default_rng(2)
    t = np.sort(np.r_[0.0, rng.uniform(0, 15, 60)])
    x0 = rng.uniform(-1, 1, (medium_net.n_agents, 3))
    M = dense_M(A3, B3, K3, medium_net, 1.5)
    idx = [0, 5, 30, 60]
    r = simulate(A3, B3, K3, medium_net, 1.5, t, x0.ravel(), method="krylov",
                 krylov_dim=krylov_dim)
    ref = reference(M, x0, t, idx)
    assert np.max(np.abs(_states(r)[:, idx] - ref)) <= 1e-9 * np.abs(ref).max()
    assert r.params["restarts"] > 1 and r.params["krylov_dim"] == krylov_dim


def test_krylov_expm_fallback_path(small_net, monkeypatch):
    """Force the scalar-expm path of the reduced exponentials."""
    monkeypatch.setattr(_tolerances, "KRYLOV_EIG_SAFETY", 0.0)
    t = np.linspace(0, 8, 81)
    x0 = np.random.default_rng(3).uniform(-1, 1, (small_net.n_agents, 2))
    M = dense_M(OSC_A, OSC_B, OSC_K, small_net, 2.0)
    r = simulate(OSC_A, OSC_B, OSC_K, small_net, 2.0, t, x0, method="krylov",
                 krylov_dim=10)
    assert r.params["eig_windows"] == 0 and r.params["restarts"] > 1
    ref = reference(M, x0, t, [0, 9, 40, 80])
    assert np.max(np.abs(_states(r)[:, [0, 9, 40, 80]] - ref)) <= 1e-9


@pytest.mark.parametrize("method", ["krylov"])
def test_time_offset_single_point_and_zero_state(small_net, method):
    x0 = np.ones((small_net.n_agents, 2))
    t = np.linspace(5.0, 7.0, 11)
    M = dense_M(OSC_A, OSC_B, OSC_K, small_net, 1.0)
    r = simulate(OSC_A, OSC_B, OSC_K, small_net, 1.0, t, x0, method=method)
    assert np.max(np.abs(_states(r)[:, [0, 10]] - reference(M, x0, t, [0, 10]))) <= 1e-8
    r1 = simulate(OSC_A, OSC_B, OSC_K, small_net, 1.0, [3.0], x0, method=method)
    np.testing.assert_array_equal(_states(r1)[:, 0], x0.ravel())
    z = simulate(OSC_A, OSC_B, OSC_K, small_net, 1.0, t, 0 * x0, method=method)
    assert not np.any(_states(z))


# ---------------------------------------------------------------------------
# outputs
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("mode", ["cluster_means", "cluster_spread", "cluster_stats",
                                  "agents"])
@pytest.mark.parametrize("method", METHODS)
def test_output_modes_consistent_with_states(small_net, mode, method):
    net = small_net
    L, N, n = net.n_agents, net.n_clusters, 2
    t = np.linspace(0, 10, 101)
    x0 = np.random.default_rng(4).uniform(-1, 1, (L, n))
    X = reference(dense_M(OSC_A, OSC_B, OSC_K, net, 2.0), x0, t).reshape(L, n, t.size)
    means = np.stack([X[list(c)].mean(axis=0) for c in net.cluster_positions])  # (N, n, T)
    spread = np.stack([np.abs(X[list(c)] - means[i]).max(axis=0)
                       for i, c in enumerate(net.cluster_positions)])
    agents = [3, 0, L - 1, 7]
    outputs = agents if mode == "agents" else mode
    r = simulate(OSC_A, OSC_B, OSC_K, net, 2.0, t, x0, outputs=outputs, method=method)
    assert isinstance(r, control.TimeResponseData)
    assert r.nstates == 0 and r.states.shape == (0, t.size)
    Y = r.outputs
    if mode == "agents":
        assert Y.shape == (len(agents) * n, t.size)
        np.testing.assert_allclose(Y, X[agents].reshape(-1, t.size), atol=1e-9)
        assert r.output_labels[:3] == ["x_3[0]", "x_3[1]", "x_0[0]"]
        return
    exp = {"cluster_means": means, "cluster_spread": spread,
           "cluster_stats": np.concatenate([means, spread])}[mode]
    assert Y.shape == (exp.shape[0] * n, t.size)
    np.testing.assert_allclose(Y, exp.reshape(-1, t.size), atol=1e-9)
    if mode != "cluster_spread":
        assert r.output_labels[0] == "mean_0[0]"
    if mode != "cluster_means":
        assert r.output_labels[-1] == f"spread_{N - 1}[1]"


def test_rms_spread(small_net):
    net = small_net
    L, n = net.n_agents, 2
    t = np.linspace(0, 3, 31)
    x0 = np.random.default_rng(5).uniform(-1, 1, (L, n))
    X = reference(dense_M(OSC_A, OSC_B, OSC_K, net, 2.0), x0, t).reshape(L, n, -1)
    r = simulate(OSC_A, OSC_B, OSC_K, net, 2.0, t, x0, outputs="cluster_spread",
                 spread="rms", method="krylov")
    exp = np.stack([np.sqrt(((X[list(c)] - X[list(c)].mean(axis=0)) ** 2).mean(axis=0))
                    for c in net.cluster_positions])
    np.testing.assert_allclose(r.outputs, exp.reshape(-1, t.size), atol=1e-9)


def test_group_consensus_spread_vanishes(medium_net):
    delta = 2.0 * coupling_bounds(medium_net).group
    x0 = np.random.default_rng(6).uniform(-1, 1, (medium_net.n_agents, 2))
    r = simulate(OSC_A, OSC_B, OSC_K, medium_net, delta, np.linspace(0, 40, 81), x0,
                 outputs="cluster_spread")
    assert r.outputs[:, 0].max() > 0.1
    assert r.outputs[:, -1].max() < 1e-5


def test_response_names_and_params(small_net):
    L = small_net.n_agents
    t = np.linspace(0, 2, 21)
    r = simulate(OSC_A, OSC_B, OSC_K, small_net, 1.0, t, np.ones((L, 2)), name="big",
                 method="krylov")
    assert r.states.shape == r.outputs.shape == (2 * L, 21)
    assert r.output_labels == r.state_labels
    assert r.sysname == "big"
    np.testing.assert_array_equal(r.time, t)
    assert r.params["matvecs"] > 0 and r.params["rtol"] == 1e-10
    d = simulate(OSC_A, OSC_B, OSC_K, small_net, 1.0, t, np.ones((L, 2)), name="big",
                 method="initial_response")
    assert d.sysname == "big" and d.state_labels == r.state_labels


def test_dense_too_large_errors():
    net = random_equitable_network(4, 400, seed=1)        # 1600 agents, 3200 states
    L = net.n_agents
    x0 = np.zeros((L, 2))
    t = np.linspace(0, 1, 3)
    with pytest.raises(DenseTooLargeError, match=r"3200 x 3200.*method='krylov'"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, method="initial_response")
    small = random_equitable_network(3, [4, 5, 6], seed=3)      # 30 states
    with pytest.raises(DenseTooLargeError, match=r"30 x 30.*method='krylov'"):
        simulate(OSC_A, OSC_B, OSC_K, small, 1.0, t, np.zeros((15, 2)),
                 method="initial_response", dense_limit=25)


def test_output_too_large_is_refused_before_work(monkeypatch):
    net = random_equitable_network(4, 300, seed=1)
    monkeypatch.setattr(simulation, "OUTPUT_LIMIT_BYTES", 10_000)
    with pytest.raises(DenseTooLargeError, match="cluster_stats"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, np.linspace(0, 1, 101),
                 np.zeros((1200, 2)))
    r = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, np.linspace(0, 1, 101),
                 np.zeros((1200, 2)), outputs="cluster_means")
    assert r.outputs.shape == (8, 101)


@pytest.mark.parametrize("x0", [np.zeros((10, 3)), np.zeros(19), np.zeros((2, 10)),
                                np.zeros((10, 2, 1))])
def test_simulate_bad_x0(x0):
    with pytest.raises(DimensionError, match="initial_state"):
        simulate(OSC_A, OSC_B, OSC_K, paper_network(), 1.0, np.linspace(0, 1, 11), x0)


def test_simulate_bad_arguments(small_net):
    net = paper_network()
    x0 = np.zeros((10, 2))
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="equally spaced"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, [0, 0.1, 0.3], x0,
                 method="initial_response")
    with pytest.raises(ValueError, match="increasing"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, [0, 0.2, 0.1], x0)
    with pytest.raises(ValueError, match="delta"):
        simulate(OSC_A, OSC_B, OSC_K, net, -1.0, t, x0)
    with pytest.raises(DimensionError, match="K matrix"):
        simulate(OSC_A, OSC_B, [[1.0]], net, 1.0, t, x0)
    W = paper_adjacency()
    W[0, 6] = 0.3
    with pytest.raises(NotEquitableError):
        simulate(OSC_A, OSC_B, OSC_K, ClusteredNetwork(W, PAPER_CLUSTERS), 1.0, t, x0)
    with pytest.raises(ValueError, match="outputs"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, outputs="nope")
    with pytest.raises(ValueError, match="0, which is not a node"):    # agents 1..10
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, outputs=[0, 10])
    with pytest.raises(ValueError, match="method"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, method="rk45")
    with pytest.raises(ValueError, match="spread"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, outputs="cluster_spread",
                 spread="mean")
    with pytest.raises(ValueError, match="krylov_dim"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, krylov_dim=1)
    with pytest.raises(ValueError, match="rtol"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, rtol=-1e-3)


@pytest.mark.parametrize("method", ["expm_multiply", "modal"])
def test_only_the_documented_methods_are_accepted(method):
    with pytest.raises(ValueError, match=r"method.*'auto', 'initial_response', 'krylov'"):
        simulate(OSC_A, OSC_B, OSC_K, paper_network(), 1.0, np.linspace(0, 1, 5),
                 np.ones((10, 2)), method=method)


def _defective_by_ranks(lap):
    """Brute force: some eigenvalue's geometric multiplicity (the nullity of
    ``L - lambda I`` by an SVD rank) is below its algebraic one (the number
    of computed eigenvalues within ``1e-6 ||L||`` of it)."""
    lap = lap.toarray() if sp.issparse(lap) else np.asarray(lap, dtype=float)
    lam = np.linalg.eigvals(lap)
    scale = np.linalg.norm(lap, 2)
    for mu in lam:
        alg = int(np.sum(np.abs(lam - mu) <= 1e-6 * scale))
        geo = lap.shape[0] - np.linalg.matrix_rank(lap - mu * np.eye(lap.shape[0]),
                                                   tol=1e-6 * scale)
        if geo < alg:
            return True
    return False


@pytest.mark.parametrize("c", [1e-6, 1.0, 1e6])
def test_the_auto_routes_defective_test(small_net, c):
    # a directed path inside each cluster: L has a 2 x 2 Jordan block at 1
    W = np.zeros((6, 6))
    W[1, 0] = W[2, 1] = W[4, 3] = W[5, 4] = 1.0
    W[3, 0] = W[4, 1] = W[5, 2] = 0.5
    path = ClusteredNetwork(c * W, [[0, 1, 2], [3, 4, 5]], convention="in")
    scaled = ClusteredNetwork(c * small_net.adjacency, small_net.clusters, convention="in")
    for net, expected in ((path, True), (paper_network(), True), (scaled, False)):
        assert _defective_by_ranks(net.laplacian) is expected
        assert _routes.laplacian_defective(net.laplacian) is expected


def test_inputs_not_mutated(small_net):
    x0 = np.random.default_rng(0).uniform(size=(small_net.n_agents, 2))
    keep = x0.copy()
    t = np.linspace(0, 1, 5)
    keep_t = t.copy()
    for method in METHODS:
        simulate(OSC_A, OSC_B, OSC_K, small_net, 1.0, t, x0, method=method)
    np.testing.assert_array_equal(x0, keep)
    np.testing.assert_array_equal(t, keep_t)
    r = simulate(OSC_A, OSC_B, OSC_K, paper_network(), 1.0, t, x0[:10].ravel().tolist())
    np.testing.assert_array_equal(_states(r)[:, 0], x0[:10].ravel())
    r = simulate(OSC_A, OSC_B, OSC_K, paper_network(), 1.0, t, x0[:10])      # (L, n)
    np.testing.assert_array_equal(_states(r)[:, 0], x0[:10].ravel())


def test_unstable_mode_gives_growing_intra_cluster_error():
    """Below the true threshold the error system (9) has an unstable mode and
    the simulated intra-cluster error grows; above it, it decays."""
    A = np.array([[0.5, 1.0], [0.0, 1.0]])
    B = np.array([[0.0], [1.0]])
    K, _, _ = consensus_gain(A, B)
    net = paper_network()
    lo, hi = 1e-3, coupling_bounds(net).group
    assert modal_stability(A, B, K, net, hi).is_stable
    for _ in range(40):      # bisection for the true threshold delta*
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if modal_stability(A, B, K, net, mid).is_stable \
            else (mid, hi)
    x0 = random_initial_state(net, 2, seed=2)
    t = np.linspace(0, 30, 301)

    def intra_error(delta):
        X = _states(simulate(A, B, K, net, delta, t, x0)).reshape(10, 2, -1)
        return np.max([np.linalg.norm(X[c[1]] - X[c[0]], axis=0)
                       for c in PAPER_CLUSTERS], axis=0)

    ms = modal_stability(A, B, K, net, 0.8 * lo)
    assert not ms.is_stable and ms.abscissa > 0
    e_bad = intra_error(0.8 * lo)
    # the unstable mode oscillates: compare envelopes over 10 s windows
    env = [e_bad[(t >= a) & (t <= a + 10)].max() for a in (0, 10, 20)]
    assert env[2] > env[1] > env[0]
    # growth rate of the envelope ~ the unstable abscissa
    rate = np.log(env[2] / env[1]) / 10.0
    assert rate == pytest.approx(ms.abscissa, rel=0.25)
    e_good = intra_error(1.5 * hi)
    env = [e_good[(t >= a) & (t <= a + 10)].max() for a in (0, 10, 20)]
    assert env[2] < env[1] < env[0] and e_good[-1] < 0.05 * e_good[0]


# ---------------------------------------------------------------------------
# predicted_trajectory, eq. (24)
# ---------------------------------------------------------------------------

def test_prediction_agrees_with_simulation_paper_pattern_bound():
    net = paper_network()
    delta = coupling_bounds(net).pattern           # 2.5
    x0 = random_initial_state(net, 2, seed=3)
    t = np.linspace(0, 60, 1201)
    sim = _states(simulate(OSC_A, OSC_B, OSC_K, net, delta, t, x0))
    pred_resp = predicted_trajectory(OSC_A, net, t, x0)
    pred = _states(pred_resp)
    assert pred_resp.state_labels == [f"x_{a}[{j}]" for a in range(1, 11)
                                      for j in range(2)]
    mag = np.abs(sim).max()
    late = t >= 50
    assert np.abs(sim[:, late] - pred[:, late]).max() <= 1e-5 * mag
    # and not at early times (the prediction is asymptotic only)
    assert np.abs(sim[:, 0] - pred[:, 0]).max() > 1e-2 * mag
    # ... and the decay rate of the gap is the laplacian-mode abscissa
    ms = modal_stability(OSC_A, OSC_B, OSC_K, net, delta, modes="laplacian")
    gap = np.abs(sim - pred).max(axis=0)
    rate = np.log(gap[1000] / gap[600]) / (t[1000] - t[600])
    assert rate <= 0.9 * ms.abscissa / 2 and rate < 0


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_prediction_and_groups_on_random_networks(seed):
    """Theorem 3 at delta = pattern bound: simulation -> prediction and the
    simulated groups are the predicted ones (oscillator agents, complex
    eigenvalues in general)."""
    rng = np.random.default_rng(100 + seed)
    W, clusters = consensusable_lift(rng, [3, 2, 3, 2, 2], p_inter=0.35)
    net = ClusteredNetwork(W, clusters)
    delta = coupling_bounds(net).pattern
    ms = modal_stability(OSC_A, OSC_B, OSC_K, net, delta, modes="laplacian")
    assert ms.is_stable
    T = min(18.0 / -ms.abscissa, 1500.0)
    t = np.linspace(0, T, int(T / 0.1) + 1)
    x0 = random_initial_state(net, 2, seed=seed)
    resp = simulate(OSC_A, OSC_B, OSC_K, net, delta, t, x0)
    sim = _states(resp)[:, -1]
    pred = _states(predicted_trajectory(OSC_A, net, t, x0))[:, -1]
    assert np.abs(sim - pred).max() <= 1e-5 * np.abs(sim).max()
    cg = consensus_groups(resp, net)
    assert cg.intra_cluster_consensus
    assert cg.groups == net.final_state_groups()
    assert cg.matches(net.final_state_groups())


def test_prediction_initial_value_and_flow():
    net = paper_network()
    x0 = random_initial_state(net, 2, seed=9)
    Pi = net.final_state_matrix()
    t = np.array([0.0, 0.3, 1.7, 10.0])             # not equally spaced
    X = _states(predicted_trajectory(OSC_A, net, t, x0.ravel()))
    X0 = x0.reshape(10, 2)
    np.testing.assert_allclose(X[:, 0], (Pi @ X0).ravel(), atol=1e-14)
    for k in range(1, t.size):
        E = scipy.linalg.expm(OSC_A * t[k])
        np.testing.assert_allclose(X[:, k].reshape(10, 2), (Pi @ X0) @ E.T,
                                   atol=1e-13)
    # Pi (x) e^{At} is Kronecker structured
    big = np.kron(Pi, scipy.linalg.expm(OSC_A * t[2])) @ x0.ravel()
    np.testing.assert_allclose(X[:, 2], big, atol=1e-13)


def test_prediction_time_origin_is_first_time_point():
    net = paper_network()
    x0 = random_initial_state(net, 2, seed=4)
    a = _states(predicted_trajectory(OSC_A, net, [0.0, 1.0], x0))
    b = _states(predicted_trajectory(OSC_A, net, [5.0, 6.0], x0))
    np.testing.assert_allclose(a, b, atol=1e-14)


def test_prediction_long_horizon_defective_A():
    # A = Jordan block: e^{At} = [[1, t], [0, 1]] exactly; per-point expm
    # keeps the prediction exact at long times
    net = paper_network()
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    x0 = random_initial_state(net, 2, seed=8)
    t = np.array([0.0, 1e3, 1e5])
    X = _states(predicted_trajectory(A, net, t, x0))
    Y0 = net.final_state_matrix() @ x0.reshape(10, 2)
    for k, tk in enumerate(t):
        ref = Y0 @ np.array([[1.0, tk], [0.0, 1.0]]).T
        np.testing.assert_allclose(X[:, k].reshape(10, 2), ref, rtol=1e-12)


def test_prediction_errors():
    net = paper_network()
    with pytest.raises(DimensionError, match="initial_state"):
        predicted_trajectory(OSC_A, net, [0.0, 1.0], np.zeros(7))
    with pytest.raises(DimensionError, match="A matrix"):
        predicted_trajectory([[0.0, 1.0]], net, [0.0, 1.0], np.zeros(20))
    with pytest.raises(ValueError, match="increasing"):
        predicted_trajectory(OSC_A, net, [1.0, 0.0], np.zeros(20))
    with pytest.raises(NotConsensusableError):
        predicted_trajectory(OSC_A, not_consensusable_network(),
                             [0.0, 1.0], np.zeros((4, 2)))


# ---------------------------------------------------------------------------
# random_initial_state
# ---------------------------------------------------------------------------

def test_random_initial_state():
    net = paper_network()
    a = random_initial_state(net, 3, seed=42)
    assert a.shape == (30,)                      # stacked agent by agent, as control wants
    np.testing.assert_array_equal(a, random_initial_state(net, 3, seed=42))
    assert not np.array_equal(a, random_initial_state(net, 3, seed=43))
    np.testing.assert_allclose(random_initial_state(net, 3, seed=42, scale=5.0),
                               5.0 * a)
    g = np.random.default_rng(0)
    assert random_initial_state(net, 2, seed=g).shape == (20,)
    # what control.initial_response of closed_loop accepts, and simulate agrees
    x0 = random_initial_state(net, 2, seed=3)
    t = np.linspace(0, 5, 51)
    ref = control.initial_response(closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5), t, x0)
    np.testing.assert_allclose(_states(simulate(OSC_A, OSC_B, OSC_K, net, 2.5, t, x0)),
                               ref.states, atol=1e-9)
    # the same numbers as one row per agent (the seed's stream is unchanged)
    np.testing.assert_array_equal(
        x0, np.random.default_rng(3).standard_normal((10, 2)).ravel())
    big = random_initial_state(paper_network(), 1000, seed=0)
    assert abs(big.std() - 1.0) < 0.05


@pytest.mark.parametrize("n,scale,error", [(0, 1.0, ValueError), (2.5, 1.0, TypeError),
                                           (True, 1.0, TypeError), (2, 0.0, ValueError),
                                           (2, -1.0, ValueError), (2, np.inf, ValueError),
                                           (2, "1", TypeError)])
def test_random_initial_state_bad(n, scale, error):
    """A wrong type is a TypeError, a wrong value a ValueError (the one rule of each kind)."""
    with pytest.raises(error, match="n \\(state|scale"):
        random_initial_state(paper_network(), n, scale=scale)
