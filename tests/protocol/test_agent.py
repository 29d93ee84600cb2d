"""Agents as python-control systems with a network port (gcons_control.protocol.agent).

Expected values come from computations independent of the package's modal
route: the full closed loop assembled in the test with numpy.kron (or by
control.interconnect of L copies of the agent), its dense eigenvalues,
scipy.linalg.expm, and brute-force scans of delta.
"""

import numpy as np
import pytest
import scipy.linalg

import control as ct

import gcons_control as gc
from gcons_control.exceptions import DimensionError, ParameterError, ParameterTypeError
from gcons_control.protocol.agent import agent_arguments

from tests.references import PAPER_CLUSTERS, paper_adjacency, ref_laplacian, ref_reduced_laplacian


def _filtered_pd_agent(a=2.0, c=1.5, dt=0):
    """A double integrator driven through a first-order filter (state q) by
    the coupling, coupled through the PD output z = p + c v: 3 states, a
    port of 1 signal, a dynamic protocol (no static gain K)."""
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -a]])
    Bw = np.array([[0.0], [0.0], [a]])
    Cz = np.array([[1.0, c, 0.0]])
    sys = ct.ss(A, Bw, Cz, 0, inputs="w", outputs="z")
    return sys if not dt else ct.c2d(sys, dt)


def _exogenous_agent():
    """3 states, port w -> z (D_zw = 0), a disturbance d and a measurement
    y with every feedthrough the closed loop has to carry."""
    A = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    B = np.array([[0.0, 0.0], [1.0, 0.3], [0.5, 1.0]])        # columns: w, d
    C = np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 2.0]])          # rows: z, y
    D = np.array([[0.0, 0.4], [0.7, 0.2]])                    # D_zw = 0
    return ct.ss(A, B, C, D, inputs=["w[0]", "d[0]"], outputs=["z[0]", "y[0]"])


def _hurwitz(M):
    return bool(np.linalg.eigvals(M).real.max() < -1e-9)


def _schur(M):
    return bool(np.abs(np.linalg.eigvals(M)).max() < 1 - 1e-9)


# ---------------------------------------------------------------------------
# item 1: the port
# ---------------------------------------------------------------------------

def test_agent_port_selects_by_base_name_range_and_index():
    sys = ct.ss(np.eye(3), np.arange(9.0).reshape(3, 3), np.arange(6.0).reshape(2, 3),
                0, inputs=["w[0]", "d[0]", "d[1]"], outputs=["z[0]", "y[0]"])
    p = gc.agent_port(sys, inputs="w", outputs="z")
    assert p.port_inputs == ("w[0]",) and p.exogenous_inputs == ("d[0]", "d[1]")
    np.testing.assert_array_equal(p.B_w, np.arange(9.0).reshape(3, 3)[:, [0]])
    np.testing.assert_array_equal(p.B_d, np.arange(9.0).reshape(3, 3)[:, [1, 2]])
    np.testing.assert_array_equal(p.C_y, np.arange(6.0).reshape(2, 3)[[1]])
    q = gc.agent_port(sys, inputs=["d[0:2]"], outputs=[0, 1])
    assert q.port_inputs == ("d[0]", "d[1]") and q.port_outputs == ("z[0]", "y[0]")
    assert q.exogenous_inputs == ("w[0]",) and q.exogenous_outputs == ()


def test_agent_port_errors():
    sys = _exogenous_agent()
    assert gc.agent_port(sys).n_port == 2              # 2 inputs, 2 outputs
    with pytest.raises(DimensionError, match="as many inputs"):
        gc.agent_port(sys, inputs="w")
    with pytest.raises(ParameterError, match="no input 'v'"):
        gc.agent_port(sys, inputs="v", outputs="z")
    with pytest.raises(ParameterError, match="twice"):
        gc.agent_port(sys, inputs=["w", 0], outputs=["z", "y"])
    nl = ct.nlsys(lambda t, x, u, p: -x + u, lambda t, x, u, p: x, states=1, inputs=1,
                  outputs=1)
    with pytest.raises(TypeError, match="linear"):
        gc.agent_port(nl)
    with pytest.raises(TypeError, match="linear"):
        gc.modal_stability(nl, gc.paper_network(), 1.0)


def test_feedthrough_port_is_refused_with_the_reason():
    A, B = gc.harmonic_oscillator()
    sys = ct.ss(A, B, [[1.0, 1.0]], [[0.5]])
    with pytest.raises(ParameterError, match="D_zw"):
        gc.modal_stability(sys, gc.paper_network(), 1.0)
    with pytest.raises(ParameterError, match="algebraic"):
        gc.closed_loop(sys, gc.paper_network(), 1.0)


def test_argument_forms_and_their_errors():
    A, B = gc.harmonic_oscillator()
    net = gc.paper_network()
    with pytest.raises(ParameterTypeError, match="agent, net, delta"):
        gc.closed_loop(ct.ss(A, B, [[1.0, 1.0]], 0), net)
    with pytest.raises(ParameterTypeError, match="A, B, K, net, delta"):
        gc.closed_loop(A, B, net, 1.0)
    with pytest.raises(ParameterError, match="disagrees"):
        gc.modal_stability(_filtered_pd_agent(dt=0.1), net, 1.0, dt=0.2)
    port, rest = agent_arguments((A, B, [[1.0, 2.0]], net), ("net",), "f")
    assert rest == (net,) and port.port_inputs == ("u[0]",)
    np.testing.assert_array_equal(port.mode_matrix(2.0), A - 2.0 * B @ [[1.0, 2.0]])


def test_transfer_function_agent_modes_are_the_roots_of_the_loop():
    # G(s) = (s + 1) / s^2 closed by sigma: s^2 + sigma s + sigma = 0
    G = ct.tf([1.0, 1.0], [1.0, 0.0, 0.0])
    net = gc.paper_network()
    delta = 0.7
    ms = gc.modal_stability(G, net, delta)
    lhat = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    expected = np.sort_complex(np.concatenate(
        [np.roots([1.0, delta * lam, delta * lam]) for lam in lhat]))
    got = np.sort_complex(ms.all_poles())
    # conjugate pairs of lambda are folded: compare the union with conjugates
    got = np.sort_complex(np.concatenate([got, np.conj(got[np.iscomplex(got)])]))
    exp = np.sort_complex(np.concatenate([expected, np.conj(expected[np.iscomplex(expected)])]))
    assert got.size == exp.size
    np.testing.assert_allclose(np.sort(got.real), np.sort(exp.real), atol=1e-8)
    assert ms.is_stable == all(np.roots([1, delta * lam, delta * lam]).real.max() < 0
                               for lam in lhat)


# ---------------------------------------------------------------------------
# item 2: every tool takes the agent
# ---------------------------------------------------------------------------

def test_paper_arrays_and_the_paper_agent_agree():
    A, B, K = gc.harmonic_oscillator() + (np.array([[0.41421356, 1.35219345]]),)
    net = gc.paper_network()
    agent = ct.ss(A, B, K, 0)
    s1, s2 = gc.closed_loop(A, B, K, net, 2.5), gc.closed_loop(agent, net, 2.5)
    np.testing.assert_array_equal(s1.A, s2.A)
    m1, m2 = gc.modal_stability(A, B, K, net, 2.5), gc.modal_stability(agent, net, 2.5)
    np.testing.assert_array_equal(m1.abscissas, m2.abscissas)
    r1, r2 = gc.admissible_coupling(A, B, K, net), gc.admissible_coupling(agent, net)
    assert r1.group.intervals == r2.group.intervals
    p1, p2 = gc.asymptotic_pattern(A, B, K, net, 2.5), gc.asymptotic_pattern(agent, net, 2.5)
    assert p1.groups == p2.groups


def test_closed_loop_with_exogenous_signals_matches_interconnect():
    net = gc.paper_network()
    W = paper_adjacency()
    L, delta = W.shape[0], 0.8
    agent = _exogenous_agent()
    port = gc.agent_port(agent, inputs="w", outputs="z")
    sys = gc.closed_loop(port, net, delta, inputs=None)
    # reference: L copies of the agent and one static coupling block
    # w_l = delta sum_k w_lk (z_k - z_l), wired by control.interconnect
    copies = [ct.ss(agent.A, agent.B, agent.C, agent.D, inputs=["w", "d"],
                    outputs=["z", "y"], name=f"a{l}") for l in range(L)]
    lap = ref_laplacian(W)
    coupling = ct.ss([], [], [], -delta * lap, inputs=[f"z{l}" for l in range(L)],
                     outputs=[f"w{l}" for l in range(L)], name="net")
    conns = [[f"a{l}.w", f"net.w{l}"] for l in range(L)] + \
            [[f"net.z{l}", f"a{l}.z"] for l in range(L)]
    ref = ct.interconnect(copies + [coupling], connections=conns,
                          inplist=[f"a{l}.d" for l in range(L)],
                          outlist=[f"a{l}.{s}" for s in ("y",) for l in range(L)])
    # states of the reference are agent by agent, as in closed_loop
    ny = L                                          # one y per agent
    np.testing.assert_allclose(sys.A, ref.A, atol=1e-12)
    np.testing.assert_allclose(sys.B, ref.B, atol=1e-12)
    np.testing.assert_allclose(sys.C[-ny:], ref.C, atol=1e-12)
    np.testing.assert_allclose(sys.D[-ny:], ref.D, atol=1e-12)
    assert sys.input_labels[:2] == ["d_1[0]", "d_2[0]"]         # the paper's agents 1, 2
    assert sys.output_labels[-L:][:2] == ["y_1[0]", "y_2[0]"]
    assert sys.noutputs == 3 * L + L                # states, then y


@pytest.mark.parametrize("dt", [0, 0.2])
def test_dynamic_protocol_modal_stability_matches_the_dense_closed_loop(dt):
    net = gc.paper_network()
    W = paper_adjacency()
    agent = _filtered_pd_agent(dt=dt)
    A, Bw, Cz = (np.asarray(agent.A), np.asarray(agent.B), np.asarray(agent.C))
    lhat = ref_reduced_laplacian(W, PAPER_CLUSTERS)
    stable = _schur if dt else _hurwitz
    for delta in (0.05, 0.3, 1.0, 3.0, 10.0):
        E = np.kron(np.eye(lhat.shape[0]), A) - delta * np.kron(lhat, Bw @ Cz)
        ms = gc.modal_stability(agent, net, delta)
        assert ms.is_stable == stable(E), delta
        ev = np.linalg.eigvals(E)
        edge = (np.abs(ev).max() if dt else ev.real.max())
        np.testing.assert_allclose(ms.abscissa, edge, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("dt", [0, 0.2])
def test_dynamic_protocol_admissible_set_matches_a_delta_scan(dt):
    net = gc.paper_network()
    agent = _filtered_pd_agent(dt=dt)
    A, Bw, Cz = (np.asarray(agent.A), np.asarray(agent.B), np.asarray(agent.C))
    lhat = ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS)
    res = gc.admissible_coupling(agent, net)
    stable = _schur if dt else _hurwitz
    scan = np.geomspace(1e-3, 30.0, 300)
    flags = [stable(np.kron(np.eye(lhat.shape[0]), A) - d * np.kron(lhat, Bw @ Cz))
             for d in scan]
    assert any(flags)
    if dt:
        assert not all(flags)                       # sampled: a bounded set
    for d, f in zip(scan, flags):
        if _away_from(d, res.group.intervals):        # away from the interval ends
            assert (d in res.group) == f, d


def test_dynamic_protocol_simulate_matches_expm():
    net = gc.paper_network()
    W = paper_adjacency()
    L = W.shape[0]
    agent = _filtered_pd_agent()
    A, Bw, Cz = (np.asarray(agent.A), np.asarray(agent.B), np.asarray(agent.C))
    delta = 0.6
    M = np.kron(np.eye(L), A) - delta * np.kron(ref_laplacian(W), Bw @ Cz)
    x0 = np.random.default_rng(3).standard_normal(3 * L)
    t = np.linspace(0.0, 4.0, 9)
    r = gc.simulate(agent, net, delta, t, x0)
    X = np.column_stack([scipy.linalg.expm(M * tk) @ x0 for tk in t])
    np.testing.assert_allclose(np.asarray(r.states), X, rtol=1e-7, atol=1e-9)
    op = gc.closed_loop_operator(agent, net, delta)
    np.testing.assert_allclose(op @ x0, M @ x0, atol=1e-12)


def test_dynamic_protocol_region_and_mode_set_match_the_mode_matrix():
    agent = _filtered_pd_agent()
    A, Bw, Cz = (np.asarray(agent.A), np.asarray(agent.B), np.asarray(agent.C))
    region = gc.consensus_region(agent, n=(31, 21))
    for sigma in (0.2, 1.0 + 0.5j, 3.0, 0.5 + 2.0j):
        assert region.contains(sigma) == _hurwitz(A - sigma * Bw @ Cz), sigma
    lam = 1.3
    s = gc.mode_coupling_set(agent, lam)
    for d in np.geomspace(1e-2, 20.0, 60):
        ok = _hurwitz(A - d * lam * Bw @ Cz)
        if _away_from(d, s.intervals):
            assert (d in s) == ok, d


# ---------------------------------------------------------------------------
# item 3: modes through python-control
# ---------------------------------------------------------------------------

def _assert_same_points(a, b, atol):
    """The multisets a and b agree to atol (matched by assignment)."""
    from scipy.optimize import linear_sum_assignment

    a, b = np.ravel(a).astype(complex), np.ravel(b).astype(complex)
    assert a.size == b.size
    r, c = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    assert np.abs(a[r] - b[c]).max(initial=0.0) <= atol, (a, b)


def _away_from(x, intervals, rel=1e-3):
    ends = [e for iv in intervals for e in iv if np.isfinite(e) and e > 0]
    return all(abs(x - e) > rel * x for e in ends)


@pytest.mark.parametrize("dt", [0, 0.2])
def test_mode_of_any_lambda_is_the_closed_port(dt):
    agent = _filtered_pd_agent(dt=dt)
    A, Bw, Cz = (np.asarray(agent.A), np.asarray(agent.B), np.asarray(agent.C))
    ms = gc.modal_stability(agent, gc.paper_network(), 0.9)
    for lam in list(ms.eigenvalues) + [0.3, 1.1 + 0.4j]:
        sys = ms.mode(lam)
        assert isinstance(sys, ct.StateSpace) and sys.dt == agent.dt
        expected = np.linalg.eigvals(A - 0.9 * lam * Bw @ Cz)
        if complex(lam).imag:
            expected = np.concatenate([expected, np.conj(expected)])
        _assert_same_points(sys.poles(), expected, 1e-9)


@pytest.mark.parametrize("dt", [0, 0.2])
def test_damp_follows_control_damp_definitions(dt):
    agent = _filtered_pd_agent(dt=dt)
    A, Bw, Cz = (np.asarray(agent.A), np.asarray(agent.B), np.asarray(agent.C))
    ms = gc.modal_stability(agent, gc.paper_network(), 0.9)
    for lam, (wn, zeta, p) in zip(ms.eigenvalues, ms.damp()):
        ev = np.linalg.eigvals(A - 0.9 * lam * Bw @ Cz)
        if complex(lam).imag:
            ev = np.concatenate([ev, np.conj(ev)])
        s = np.log(ev.astype(complex)) / dt if dt else ev
        # pair each computed pole with its natural frequency and damping
        for pk, wk, zk in zip(p, wn, zeta):
            j = int(np.argmin(np.abs(ev - pk)))
            assert abs(ev[j] - pk) < 1e-8
            np.testing.assert_allclose(wk, abs(s[j]), rtol=1e-8)
            np.testing.assert_allclose(zk, -s[j].real / abs(s[j]), rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize("dt", [0, 0.5])
def test_batched_route_agrees_with_python_control_poles(dt):
    from gcons_control.protocol import modal

    A, B = gc.harmonic_oscillator()
    for agent in (_filtered_pd_agent(dt=dt), ct.ss(A, B, [[0.41421356, 1.35219345]], 0)):
        if dt and agent.dt == 0:
            agent = ct.c2d(agent, dt)
        port = gc.agent_port(agent)
        BK = port.B_w @ port.C_z
        lam = np.array([0.0, 0.4, 1.0 + 0.7j, 2.1, 3.0 + 1.0j])
        pair = lam.imag != 0
        for delta in (0.05, 0.5, 2.5, 20.0):
            h1, a1, p1 = modal._poles_verdict(port, delta, lam, pair, None, bool(dt))
            h2, a2, p2 = modal._batched_verdict(port.A, BK, delta, lam, pair, None, bool(dt))
            np.testing.assert_array_equal(h1, h2)
            np.testing.assert_allclose(a1, a2, rtol=1e-9, atol=1e-12)
            for x, y in zip(p1, p2):
                _assert_same_points(x, y, 1e-9)


def test_many_modes_take_the_batched_route_and_match_the_dense_error_system():
    from tests.references import consensusable_lift
    from gcons_control.protocol.modal import POLES_MODES

    W, clusters = consensusable_lift(np.random.default_rng(5), (10, 9, 11, 8))
    net = gc.ClusteredNetwork(W, clusters)
    assert net.n_agents - net.n_clusters > POLES_MODES
    agent = _filtered_pd_agent()
    A, Bw, Cz = (np.asarray(agent.A), np.asarray(agent.B), np.asarray(agent.C))
    lhat = ref_reduced_laplacian(W, clusters)
    for delta in (0.02, 0.3, 3.0):
        E = np.kron(np.eye(lhat.shape[0]), A) - delta * np.kron(lhat, Bw @ Cz)
        ms = gc.modal_stability(agent, net, delta, method="dense")
        assert ms.is_stable == _hurwitz(E)
        np.testing.assert_allclose(ms.abscissa, np.linalg.eigvals(E).real.max(),
                                   rtol=1e-7, atol=1e-9)


def test_port_root_locus_sets_match_scans():
    net = gc.paper_network()
    A, B = gc.harmonic_oscillator()
    Cz = np.array([[-0.5, 1.0]])                      # stable gains: a bounded set
    agent = ct.ss(A, B, Cz, 0)
    rl = gc.port_root_locus(agent, net=net, delta=0.4, gains=np.geomspace(1e-2, 1e2, 50))
    assert rl.stable_gains.is_bounded and not rl.stable_gains.is_empty
    for k in np.geomspace(1e-3, 1e2, 200):
        if _away_from(k, rl.stable_gains.intervals):
            assert (k in rl.stable_gains) == _hurwitz(A - k * B @ Cz), k
    lhat = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    real = np.sort(lhat[np.abs(lhat.imag) < 1e-12].real)
    np.testing.assert_allclose(rl.eigenvalues, real, rtol=1e-9)
    assert rl.n_complex == lhat.size - real.size
    for d in np.geomspace(1e-3, 1e2, 200):
        ok = all(_hurwitz(A - d * x * B @ Cz) for x in real)
        if _away_from(d, rl.real_set.intervals):
            assert (d in rl.real_set) == ok, d
    # the locus is the closed port's poles at each gain
    for g, row in zip(rl.locus.gains, rl.locus.loci):
        _assert_same_points(row, np.linalg.eigvals(A - g * B @ Cz), 1e-6 * max(1.0, g))
    for x, p in zip(real, rl.marked_poles):
        _assert_same_points(p, np.linalg.eigvals(A - 0.4 * x * B @ Cz), 1e-9)
    with pytest.raises(DimensionError, match="single-signal"):
        gc.port_root_locus(ct.ss(A, np.eye(2), np.eye(2), 0), net=net)


def test_port_root_locus_plot_draws_every_marked_mode():
    import matplotlib.pyplot as plt

    rl = gc.port_root_locus(_filtered_pd_agent(), net=gc.paper_network(), delta=0.4)
    out = rl.plot()
    assert len(out.artists["modes"]) == rl.eigenvalues.size
    for ln, p in zip(out.artists["modes"], rl.marked_poles):
        np.testing.assert_allclose(ln.get_xdata(), np.asarray(p).real)
    plt.close(out.figure)


# ---------------------------------------------------------------------------
# item 5: python-control's calling conventions
# ---------------------------------------------------------------------------

def test_simulate_takes_timepts_then_initial_state_with_python_control_names():
    net = gc.paper_network()
    A, B = gc.harmonic_oscillator()
    K = np.array([[0.41421356, 1.35219345]])
    x0 = np.random.default_rng(1).standard_normal(20)
    t = np.linspace(0.0, 2.0, 5)
    M = np.kron(np.eye(10), A) - 1.5 * np.kron(ref_laplacian(paper_adjacency()), B @ K)
    X = np.column_stack([scipy.linalg.expm(M * tk) @ x0 for tk in t])
    for r in (gc.simulate(A, B, K, net, 1.5, t, x0),
              gc.simulate(A, B, K, net, 1.5, timepts=t, initial_state=x0),
              gc.simulate(A, B, K, net, 1.5, t, X0=x0),
              gc.simulate(ct.ss(A, B, K, 0), net, 1.5, t, x0)):
        np.testing.assert_allclose(np.asarray(r.states), X, rtol=1e-8, atol=1e-10)
    tt, yy = gc.simulate(A, B, K, net, 1.5, t, x0)      # unpacks like TimeResponseData
    np.testing.assert_array_equal(tt, t)
    with pytest.raises(DimensionError, match="exchanged"):
        gc.simulate(A, B, K, net, 1.5, x0, t)
    with pytest.raises(ParameterTypeError, match="twice"):
        gc.simulate(A, B, K, net, 1.5, t, x0, initial_state=x0)
    with pytest.raises(ParameterTypeError, match="initial_state is required"):
        gc.simulate(A, B, K, net, 1.5, t)


@pytest.mark.parametrize("method", ["initial_response", "krylov"])
def test_cluster_errors_mean_the_same_in_closed_loop_and_simulate(method):
    net = gc.paper_network()
    W = paper_adjacency()
    agent = _filtered_pd_agent()
    A, Bw, Cz = (np.asarray(agent.A), np.asarray(agent.B), np.asarray(agent.C))
    M = np.kron(np.eye(10), A) - 0.7 * np.kron(ref_laplacian(W), Bw @ Cz)
    x0 = np.random.default_rng(2).standard_normal(30)
    t = np.linspace(0.0, 3.0, 7)
    X = np.stack([(scipy.linalg.expm(M * tk) @ x0).reshape(10, 3) for tk in t], axis=2)
    # e_l = x_l - x_{first node of l's cluster}, from the clusters themselves
    E = np.concatenate([X[c[1:]] - X[c[0]] for c in PAPER_CLUSTERS]).reshape(-1, t.size)
    r = gc.simulate(agent, net, 0.7, t, x0, outputs="cluster_errors", method=method)
    np.testing.assert_allclose(np.asarray(r.outputs), E, rtol=1e-8, atol=1e-9)
    sys = gc.closed_loop(agent, net, 0.7, inputs=None, outputs="cluster_errors")
    assert r.output_labels == sys.output_labels
    np.testing.assert_allclose(sys.C @ x0, E[:, 0], atol=1e-12)
    with pytest.raises(ParameterError, match="not a linear"):
        gc.closed_loop(agent, net, 0.7, outputs="cluster_spread")


def test_cluster_errors_on_interleaved_clusters():
    perm = np.random.default_rng(7).permutation(10)
    W = paper_adjacency()[np.ix_(perm, perm)]
    inv = np.argsort(perm)
    clusters = [sorted(int(inv[i]) for i in c) for c in PAPER_CLUSTERS]
    net = gc.ClusteredNetwork(W, clusters, convention="in")
    assert list(net.cluster_order) != list(range(10))          # clusters interleave
    agent = _filtered_pd_agent()
    A, Bw, Cz = (np.asarray(agent.A), np.asarray(agent.B), np.asarray(agent.C))
    M = np.kron(np.eye(10), A) - 0.7 * np.kron(ref_laplacian(W), Bw @ Cz)
    x0 = np.random.default_rng(2).standard_normal(30)
    t = np.linspace(0.0, 2.0, 5)
    X = np.stack([(scipy.linalg.expm(M * tk) @ x0).reshape(10, 3) for tk in t], axis=2)
    rows = {i: X[i] - X[c[0]] for c in clusters for i in c[1:]}
    E = np.concatenate([rows[int(i)] for i in net.nonrepresentatives]).reshape(-1, t.size)
    for method in ("initial_response", "krylov"):
        r = gc.simulate(agent, net, 0.7, t, x0, outputs="cluster_errors", method=method)
        np.testing.assert_allclose(np.asarray(r.outputs), E, rtol=1e-8, atol=1e-9)
    sys = gc.closed_loop(agent, net, 0.7, inputs=None, outputs="cluster_errors")
    np.testing.assert_allclose(sys.C @ x0, E[:, 0], atol=1e-12)


def test_few_modes_take_their_poles_from_python_control(monkeypatch):
    from gcons_control.protocol import modal

    built = []

    def counting(port, sigma):
        built.append(sigma)
        return mode_system(port, sigma)

    from gcons_control.protocol.agent import mode_system

    monkeypatch.setattr(modal, "mode_system", counting)
    ms = gc.modal_stability(_filtered_pd_agent(), gc.paper_network(), 0.9)
    assert ms.n_modes <= modal.POLES_MODES and len(built) == ms.n_modes
    for lam, p in zip(ms.eigenvalues, ms.poles):
        np.testing.assert_array_equal(p, ms.mode(lam).poles())


def test_predicted_trajectory_takes_the_agent():
    net = gc.paper_network()
    agent = _filtered_pd_agent()
    x0 = np.random.default_rng(4).standard_normal(30)
    t = np.array([0.0, 0.5, 2.0])
    U, V = net.final_state_factors()
    Pi = np.asarray(U.toarray() if hasattr(U, "toarray") else U) @ \
        np.asarray(V.toarray() if hasattr(V, "toarray") else V).T
    expected = np.column_stack([np.kron(Pi, scipy.linalg.expm(np.asarray(agent.A) * tk)) @ x0
                                for tk in t])
    for a in (agent, gc.agent_port(agent), np.asarray(agent.A)):
        pred = gc.predicted_trajectory(a, net, t, x0)
        np.testing.assert_allclose(np.asarray(pred.states), expected, atol=1e-12)


def test_plant_with_outputs_in_the_paper_form_says_c_and_d_are_unused():
    """simulate(ct.ss(A, B, C, D), None, K, ...) couples the full state: a plant
    whose outputs are not its state gets a warning naming the port form; a
    plant with C = I, D = 0 (the state is its output) does not."""
    import warnings as _w

    from gcons_control.exceptions import GconsWarning

    A, B = gc.harmonic_oscillator()
    K = gc.consensus_gain(A, B)[0]
    net = gc.paper_network()
    t = np.linspace(0, 1, 11)
    x0 = gc.random_initial_state(net, 2, seed=0)
    with pytest.warns(GconsWarning, match="C and D are not used"):
        r = gc.simulate(ct.ss(A, B, [[1.0, 0.0]], 0), None, K, net, 2.5, t, x0)
    ref = gc.simulate(A, B, K, net, 2.5, t, x0)
    np.testing.assert_allclose(r.states, ref.states)       # the full-state protocol
    with _w.catch_warnings():
        _w.simplefilter("error", GconsWarning)
        gc.simulate(ct.ss(A, B, np.eye(2), 0), None, K, net, 2.5, t, x0)


def test_a_plant_with_its_gain_is_pointed_to_the_plant_form():
    """``f(plant, K, net)`` (a python-control habit) is refused by name, and the
    message gives the form that means it: ``f(plant, None, K, net)``."""
    import control as ct

    import gcons_control as gc
    from gcons_control.exceptions import ParameterTypeError

    A, B = gc.harmonic_oscillator()
    plant, net = ct.ss(A, B, np.eye(2), 0), gc.paper_network()
    K = gc.consensus_gain(A, B)[0]
    with pytest.raises(ParameterTypeError, match=r"admissible_coupling\(plant, None, K, net\)"):
        gc.admissible_coupling(plant, K, net)
    assert (gc.admissible_coupling(plant, None, K, net).group.intervals
            == gc.admissible_coupling(A, B, K, net).group.intervals)
