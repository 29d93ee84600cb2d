"""simulate with an exogenous input on every method, in discrete time, and
its ConsensusResponse (issues 12, 13).

References: python-control's own ``forced_response`` / ``initial_response``
of a dense system built here with numpy, the first-order-hold recursion of
``tests/references.py`` (``ref_foh_response``: block exponentials, any grid)
and matrix powers (``ref_discrete_response``).
"""

import sys
import types

import control
import numpy as np
import pytest

from gcons_control import _progress, plotting
from gcons_control.exceptions import DimensionError, HurwitzWarning, ParameterError
from gcons_control.graph.generators import random_equitable_network
from gcons_control.graph.network import ClusteredNetwork
from gcons_control.paper.example import paper_network
from gcons_control.protocol.simulation import (
    ConsensusResponse,
    predicted_trajectory,
    random_initial_state,
    simulate,
)
from tests.references import (
    REF_CASES,
    paper_adjacency,
    ref_closed_loop_matrix,
    ref_discrete_response,
    ref_foh_response,
    ref_indicator,
    riccati_oscillator,
)

OSC_A, OSC_B, OSC_K = riccati_oscillator()        # the paper's agents, eq. (33), (16)
METHODS = ["initial_response", "krylov"]


@pytest.fixture(scope="module")
def net():
    return random_equitable_network(3, [4, 5, 6], seed=3)     # 15 agents, 30 states


def _input_matrix(net, B, kind):
    """B_cl of an input kind, from the network's labels (numpy)."""
    L, n = net.n_agents, B.shape[0]
    if kind == "states":
        return np.eye(n * L)
    if kind == "agents":
        return np.kron(np.eye(L), B)
    if kind == "clusters":
        return np.kron(ref_indicator(np.asarray(net.labels), net.n_clusters), B)
    E = np.zeros((L, len(kind)))
    E[kind, np.arange(len(kind))] = 1.0
    return np.kron(E, B)


def _signal(m, t, seed):
    """A smooth input plus a step (linear between the time points)."""
    rng = np.random.default_rng(seed)
    f = rng.uniform(0.2, 2.0, (m, 1))
    U = np.sin(f * t[None, :]) + rng.standard_normal((m, 1))
    U[:, t < 0.3 * t[-1]] = 0.0
    return U


# ---------------------------------------------------------------------------
# continuous time: every method, every input kind
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["states", "agents", "clusters", [4, 0, 11]])
@pytest.mark.parametrize("method", METHODS)
def test_forced_response_on_every_method(net, kind, method):
    t = np.linspace(0, 8, 161)
    x0 = np.random.default_rng(2).uniform(-1, 1, net.n_agents * 2)
    Bcl = _input_matrix(net, OSC_B, kind)
    U = _signal(Bcl.shape[1], t, 5)
    M = ref_closed_loop_matrix(net.adjacency, OSC_A, OSC_B, OSC_K, 2.0)
    sys = control.ss(M, Bcl, np.eye(M.shape[0]), 0)
    ref = control.forced_response(sys, t, U, x0).states
    r = simulate(OSC_A, OSC_B, OSC_K, net, 2.0, t, x0, inputs=U, input_kind=kind, method=method)
    assert isinstance(r, ConsensusResponse) and r.params["method"] == method
    scale = np.abs(ref).max()
    assert np.max(np.abs(np.asarray(r.states) - ref)) <= 1e-9 * scale
    np.testing.assert_array_equal(r.inputs, U)
    assert len(r.input_labels) == Bcl.shape[1]


@pytest.mark.parametrize("method", ["krylov"])
def test_forced_nonuniform_grid_zero_state_and_reduced_outputs(net, method):
    rng = np.random.default_rng(7)
    t = np.sort(np.r_[0.0, rng.uniform(0, 6, 40), 6.0])
    Bcl = _input_matrix(net, OSC_B, "clusters")
    U = _signal(3, t, 9)
    M = ref_closed_loop_matrix(net.adjacency, OSC_A, OSC_B, OSC_K, 2.0)
    x0 = np.zeros(M.shape[0])
    ref = ref_foh_response(M, Bcl, x0, t, U)
    r = simulate(OSC_A, OSC_B, OSC_K, net, 2.0, t, x0, inputs=U, input_kind="clusters",
                 method=method)
    assert np.max(np.abs(np.asarray(r.states) - ref)) <= 1e-9 * np.abs(ref).max()
    # cluster means (the Krylov path projects the basis) and chosen agents
    X = ref.reshape(net.n_agents, 2, -1)
    means = np.stack([X[list(c)].mean(axis=0) for c in net.cluster_positions]).reshape(-1, t.size)
    rm = simulate(OSC_A, OSC_B, OSC_K, net, 2.0, t, x0, inputs=U, input_kind="clusters",
                  method=method, outputs="cluster_means")
    assert np.max(np.abs(rm.outputs - means)) <= 1e-9 * np.abs(ref).max()
    ra = simulate(OSC_A, OSC_B, OSC_K, net, 2.0, t, x0, inputs=U, input_kind="clusters",
                  method=method, outputs=[3, 8])
    assert np.max(np.abs(ra.outputs - X[[3, 8]].reshape(4, -1))) <= 1e-9 * np.abs(ref).max()


@pytest.mark.parametrize("scale", [1e-9, 1.0, 1e9])
def test_forced_krylov_relative_accuracy_at_any_input_scale(net, scale):
    t = np.linspace(0, 5, 101)
    x0 = np.random.default_rng(4).uniform(-1, 1, net.n_agents * 2)
    Bcl = _input_matrix(net, OSC_B, "agents")
    U = scale * _signal(net.n_agents, t, 3)
    M = ref_closed_loop_matrix(net.adjacency, OSC_A, OSC_B, OSC_K, 2.0)
    ref = ref_foh_response(M, Bcl, x0, t, U)
    r = simulate(OSC_A, OSC_B, OSC_K, net, 2.0, t, x0, inputs=U, input_kind="agents",
                 method="krylov")
    assert np.max(np.abs(np.asarray(r.states) - ref)) <= 1e-9 * np.abs(ref).max()


def test_forced_krylov_substeps_on_a_coarse_grid():
    """Intervals far longer than one Krylov basis can span: the integrator
    takes internal sub-steps inside them, the input re-expanded at each."""
    net = random_equitable_network(5, 30, seed=11)
    t = np.array([0.0, 3.0, 10.0, 30.0])
    U = np.array([[0.0, 1.0, -2.0, 0.5]] * 5)
    x0 = np.random.default_rng(0).uniform(-1, 1, 300)
    M = ref_closed_loop_matrix(net.adjacency, OSC_A, OSC_B, OSC_K, 3.0)
    ref = ref_foh_response(M, _input_matrix(net, OSC_B, "clusters"), x0, t, U)
    r = simulate(OSC_A, OSC_B, OSC_K, net, 3.0, t, x0, inputs=U, input_kind="clusters",
                 method="krylov", krylov_dim=10)
    assert r.params["restarts"] > 3 * 10                   # sub-steps were taken
    assert np.max(np.abs(np.asarray(r.states) - ref)) <= 1e-9 * np.abs(ref).max()


def test_krylov_step_input_spans_windows_over_many_points():
    """A piecewise-constant input is one polynomial per step: the Krylov
    windows span many grid points (few restarts) and stay exact."""
    net = random_equitable_network(5, 30, seed=11)            # 150 agents
    t = np.linspace(0, 10, 1001)
    U = np.zeros((5, t.size))
    U[1, t >= 2.0] = 1.0
    U[3, t >= 6.0] = -0.5
    x0 = np.random.default_rng(8).uniform(-1, 1, 300)
    M = ref_closed_loop_matrix(net.adjacency, OSC_A, OSC_B, OSC_K, 1.0)
    dense = control.ss(M, _input_matrix(net, OSC_B, "clusters"), np.eye(300), 0)
    ref = control.forced_response(dense, t, U, x0).states
    r = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, inputs=U, input_kind="clusters",
                 method="krylov")
    assert np.max(np.abs(np.asarray(r.states) - ref)) <= 1e-9 * np.abs(ref).max()
    assert r.params["restarts"] < 100


def test_auto_route_with_an_input(net):
    t = np.linspace(0, 2, 21)
    x0 = np.ones(net.n_agents * 2)
    U = np.ones((3, t.size))
    r = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, inputs=U, input_kind="clusters")
    assert r.params["method"] == "initial_response"         # 30 states, uniform grid
    r = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, np.r_[0.0, 0.5, 2.0], x0,
                 inputs=np.ones((3, 3)), input_kind="clusters")
    assert r.params["method"] == "krylov"


def test_input_argument_errors(net):
    t = np.linspace(0, 1, 11)
    x0 = np.zeros(net.n_agents * 2)
    with pytest.raises(DimensionError, match=r"inputs; expected \(3, 11\)"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, inputs=np.zeros((2, 11)),
                 input_kind="clusters")
    with pytest.raises(ParameterError, match="input_kind=None"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, inputs=np.zeros((2, 11)),
                 input_kind=None)
    with pytest.raises(ValueError, match="input_kind"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, inputs=1.0, input_kind="leaders")
    # a scalar is a constant input; (T,) for one input
    r1 = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, inputs=0.5, input_kind=[2])
    r2 = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, inputs=np.full(11, 0.5),
                  input_kind=[2])
    np.testing.assert_array_equal(r1.outputs, r2.outputs)
    assert np.any(r1.outputs)


# ---------------------------------------------------------------------------
# discrete time
# ---------------------------------------------------------------------------

def _sampled(h):
    agent = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), h)
    return agent, control.dlqr(agent.A, agent.B, np.eye(2), 1.0)[0]


@pytest.mark.parametrize("kind", [None, "states", "agents", "clusters", [1, 13]])
def test_discrete_recursion_against_matrix_powers(net, kind):
    h = 0.1
    agent, Kd = _sampled(h)
    Ad, Bd = np.asarray(agent.A), np.asarray(agent.B)
    M = ref_closed_loop_matrix(net.adjacency, Ad, Bd, Kd, 1.5)
    steps = np.r_[0, 1, 2, 5, 9, 10, 30, 31, 60]             # not consecutive
    t = steps * h
    x0 = np.random.default_rng(1).uniform(-1, 1, M.shape[0])
    U, Bcl = None, None
    if kind is not None:
        Bcl = _input_matrix(net, Bd, kind)
        U = _signal(Bcl.shape[1], t, 2)
    ref = ref_discrete_response(M, Bcl, x0, steps, U)
    r = simulate(agent, None, Kd, net, 1.5, t, x0, inputs=U,
                 input_kind=kind if kind is not None else "states")
    assert r.dt == h and r.params["method"] == "recursion"
    assert r.params["steps"] == 60
    np.testing.assert_allclose(np.asarray(r.states), ref, rtol=1e-12,
                               atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("forced", [False, True])
def test_discrete_against_control_on_the_dense_system(net, forced):
    """python-control's dense discrete route, on a grid of every other step
    (dlsim interpolates the input linearly between the given points)."""
    h = 0.05
    agent, Kd = _sampled(h)
    Ad, Bd = np.asarray(agent.A), np.asarray(agent.B)
    M = ref_closed_loop_matrix(net.adjacency, Ad, Bd, Kd, 2.0)
    Bcl = _input_matrix(net, Bd, "agents")
    t = np.arange(0, 101) * 2 * h
    x0 = np.random.default_rng(3).uniform(-1, 1, M.shape[0])
    dsys = control.ss(M, Bcl, np.eye(M.shape[0]), 0, h)
    if forced:
        U = _signal(net.n_agents, t, 4)
        ref = control.forced_response(dsys, t, U, x0).states
    else:
        U = None
        ref = control.initial_response(dsys, t, x0).states
    for method in ("recursion", "initial_response", "auto"):
        r = simulate(Ad, Bd, Kd, net, 2.0, t, x0, inputs=U, input_kind="agents", dt=h,
                     method=method)
        np.testing.assert_allclose(np.asarray(r.states), ref, rtol=1e-10,
                                   atol=1e-10 * np.abs(ref).max())


def test_discrete_outputs_true_period_and_errors(net):
    agent, Kd = _sampled(0.1)
    Ad, Bd = np.asarray(agent.A), np.asarray(agent.B)
    M = ref_closed_loop_matrix(net.adjacency, Ad, Bd, Kd, 1.0)
    x0 = np.random.default_rng(5).uniform(-1, 1, M.shape[0])
    ref = ref_discrete_response(M, None, x0, np.arange(0, 21))
    # dt=True: the time points are the step numbers
    r = simulate(Ad, Bd, Kd, net, 1.0, np.arange(0, 21), x0, dt=True,
                 outputs="cluster_stats")
    X = ref.reshape(net.n_agents, 2, -1)
    means = np.stack([X[list(c)].mean(axis=0) for c in net.cluster_positions])
    spread = np.stack([np.abs(X[list(c)] - means[i]).max(axis=0)
                       for i, c in enumerate(net.cluster_positions)])
    np.testing.assert_allclose(r.outputs, np.concatenate([means, spread]).reshape(-1, 21),
                               atol=1e-12)
    assert r.dt is True and r.outputs_kind == "cluster_stats"
    with pytest.raises(ParameterError, match=r"timepts\[2\] = 0\.25 is not a multiple"):
        simulate(agent, None, Kd, net, 1.0, [0.0, 0.1, 0.25], x0)
    with pytest.raises(ParameterError, match="method"):
        simulate(agent, None, Kd, net, 1.0, [0.0, 0.1], x0, method="krylov")
    with pytest.raises(ParameterError, match="method"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, [0.0, 0.1], x0, method="recursion")
    with pytest.warns(HurwitzWarning, match="Schur"):
        simulate(0.5 * np.eye(2), Bd, Kd, net, 1.0, [0.0, 0.1], x0, dt=0.1)
    # multiples of the period, in floating point
    r = simulate(agent, None, Kd, net, 1.0, np.arange(0, 31) * 0.1, x0)
    np.testing.assert_allclose(np.asarray(r.states)[:, 20], ref[:, 20], atol=1e-12)


def test_discrete_prediction_is_pi_times_powers_of_A():
    """Theorem 3's Pi applied to A^k, on the reference cases' printed Pi."""
    Ad = np.array([[0.9, 0.2], [-0.1, 1.0]])
    for case in REF_CASES:
        if case.Pi is None:
            continue
        net = ClusteredNetwork(case.W, case.clusters, convention="in")
        L = net.n_agents
        x0 = np.random.default_rng(0).standard_normal(2 * L)
        steps = np.array([0, 1, 4, 7])
        pred = predicted_trajectory(Ad, net, steps * 0.2, x0, dt=0.2)
        Y0 = case.Pi @ x0.reshape(L, 2)
        for i, k in enumerate(steps):
            np.testing.assert_allclose(np.asarray(pred.states)[:, i].reshape(L, 2),
                                       Y0 @ np.linalg.matrix_power(Ad, int(k)).T,
                                       atol=1e-13)
        assert pred.dt == 0.2 and isinstance(pred, ConsensusResponse)


def test_discrete_simulation_approaches_the_prediction():
    """The sampled paper example (h = 0.1, K from the discrete Riccati
    equation, delta = 2.5): the states approach (Pi (x) A^k) x(0)."""
    net = paper_network()
    agent, Kd = _sampled(0.1)
    Ad = np.asarray(agent.A)
    M = ref_closed_loop_matrix(paper_adjacency(), Ad, np.asarray(agent.B), Kd, 2.5)
    x0 = random_initial_state(net, 2, seed=3)
    steps = np.arange(0, 6001, 10)
    sim = np.asarray(simulate(agent, None, Kd, net, 2.5, steps * 0.1, x0).states)
    pred = np.asarray(predicted_trajectory(agent, net, steps * 0.1, x0).states)
    # the non-zero modes decay when M restricted to them is Schur: check here
    lam = np.abs(np.linalg.eigvals(M))
    assert np.sum(lam > 1 - 1e-9) == 4                 # 2 zero eigenvalues of L x 2
    assert np.abs(sim[:, -1] - pred[:, -1]).max() <= 1e-6 * np.abs(sim).max()
    assert np.abs(sim[:, 0] - pred[:, 0]).max() > 1e-2


# ---------------------------------------------------------------------------
# the response object
# ---------------------------------------------------------------------------

def test_consensus_response_interface(net, monkeypatch):
    L, N = net.n_agents, net.n_clusters
    t = np.linspace(0, 3, 31)
    x0 = np.random.default_rng(6).uniform(-1, 1, 2 * L)
    full = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0)
    assert isinstance(full, control.TimeResponseData)
    assert full.net is net and full.outputs_kind == "states" and full.agents is None
    assert full.n_agent_states == 2 and full.dt == 0
    assert full.states is not None and full.x is full.y        # one array, not copied
    # rows: agent by agent
    np.testing.assert_array_equal(full.outputs[2 * 7 + 1], full.outputs["x_7[1]"])
    ag = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, outputs=[5, 2])
    np.testing.assert_array_equal(ag.agents, [5, 2])
    np.testing.assert_allclose(ag.outputs[[0, 1, 2, 3]],
                               np.asarray(full.states)[[10, 11, 4, 5]], atol=1e-9)
    st = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, outputs="cluster_stats")
    assert st.outputs.shape == (4 * N, t.size) and st.states.shape == (0, t.size)
    assert st.output_labels[2 * N] == "spread_0[0]"
    # python-control's own methods keep working
    cp = st(squeeze=False)
    assert isinstance(cp, ConsensusResponse) and cp.net is net
    tt, yy = st
    np.testing.assert_array_equal(yy, st.outputs)
    np.testing.assert_array_equal(st[0], t)
    fake = types.ModuleType("pandas")
    fake.DataFrame = lambda data: data
    monkeypatch.setitem(sys.modules, "pandas", fake)
    monkeypatch.setattr(control.timeresp, "pandas_check", lambda: True)
    frame = st.to_pandas()
    np.testing.assert_array_equal(frame["mean_1[0]"], st.outputs[2])
    assert list(frame)[0] == "time" and len(frame) == 1 + 4 * N
    # .plot delegates to the package's plotting
    calls = []
    monkeypatch.setattr(plotting, "plot_trajectories",
                        lambda resp, **kw: calls.append((resp, kw)) or "drawn")
    assert st.plot(components=[0]) == "drawn"
    assert calls == [(st, {"components": [0], "net": net})]
    monkeypatch.undo()
    import matplotlib.pyplot as plt

    drawn = full.plot(components=[0])                  # the real plot of the states
    assert drawn is not None
    # python-control's generic plot: one panel per output (and per input)
    assert control.time_response_plot(st).lines.shape == (4 * N, 1)
    forced = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, inputs=np.ones((N, t.size)),
                      input_kind="clusters", outputs="cluster_means")
    assert control.time_response_plot(forced).lines.shape == (2 * N + N, 1)
    plt.close("all")


@pytest.mark.parametrize("method", METHODS[1:])
def test_progress_bar_counts_time_points(net, method, monkeypatch, capsys):
    import contextlib

    from gcons_control.protocol import simulation

    seen = []

    class Recorder:
        n = 0

        def update(self, k=1):
            self.n += k

    @contextlib.contextmanager
    def recording_bar(total=None, *, desc, unit="it", enabled=True):
        bar = Recorder()
        yield bar
        seen.append((total, bar.n, desc, unit, enabled))

    t = np.linspace(0, 3, 31)
    x0 = np.ones(2 * net.n_agents)
    monkeypatch.setattr(simulation, "progress_bar", recording_bar)
    simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, method=method)
    simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, method=method, progress=False,
             inputs=np.ones((3, 31)), input_kind="clusters")
    agent, Kd = _sampled(0.1)
    simulate(agent, None, Kd, net, 1.0, np.r_[0.0, 0.5, 3.0], x0)
    assert seen == [(31, 31, "simulate", "points", True),
                    (31, 31, "simulate", "points", False),
                    (30, 30, "simulate", "steps", True)]


def test_progress_bar_is_shown_and_silenced(net, monkeypatch, capsys):
    monkeypatch.setattr(_progress, "DELAY", 0.0)
    monkeypatch.setattr(_progress, "_setting", "always")     # capsys is no terminal
    t = np.linspace(0, 3, 31)
    x0 = np.ones(2 * net.n_agents)
    simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, method="krylov")
    assert "simulate" in capsys.readouterr().err
    simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, method="krylov", progress=False)
    assert capsys.readouterr().err == ""
    with pytest.raises(TypeError, match="progress"):
        simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, x0, progress="yes")


# ---------------------------------------------------------------------------
# the measured routes and the sampled-grid rule (gcons_control._routes)
# ---------------------------------------------------------------------------

def test_routes_are_the_measured_crossovers():
    from gcons_control import _routes, _tolerances

    lo, hi = _tolerances.AUTO_DISCRETE_STATES
    assert _routes.discrete_route(hi, True) == "initial_response"
    assert _routes.discrete_route(hi + 1, True) == "recursion"
    assert _routes.discrete_route(lo, False) == "recursion"              # non-uniform grid
    assert _routes.discrete_route(hi, True, dense_limit=hi - 1) == "recursion"
    lo, hi = _tolerances.AUTO_FORCED_STATES
    assert _routes.forced_route(hi, True) == "initial_response"
    assert _routes.forced_route(hi + 1, True) == "krylov"
    assert _routes.forced_route(lo, False) == "krylov"


@pytest.mark.parametrize("c", [1e-6, 1.0, 1e6])
def test_sample_steps_rule_is_relative(c):
    from gcons_control import _routes

    h = 0.1 * c
    t = np.arange(0, 10001) * h                       # products k h, round-off ~ k eps
    steps, bad = _routes.sample_steps(t, h)
    assert bad is None and np.array_equal(steps, np.arange(10001))
    steps, bad = _routes.sample_steps(np.r_[0.0, 1.0, 2.5] * h, h)
    assert steps is None and bad == 2
    steps, bad = _routes.sample_steps(np.r_[0.0, 1e-9] * h, h)     # far above round-off
    assert bad == 1
