"""Tests of gcons_control.protocol.closedloop: eqs. (4), (9) and the Kronecker operator."""

import control
import networkx as nx
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp

from gcons_control.exceptions import (
    DenseTooLargeError,
    DimensionError,
    HurwitzWarning,
    NotEquitableError,
)
from gcons_control.graph.generators import random_equitable_network
from gcons_control.graph.network import ClusteredNetwork
from gcons_control.paper.example import paper_network
from gcons_control.protocol.closedloop import (
    KroneckerOperator,
    closed_loop,
    closed_loop_operator,
    error_system,
)
from gcons_control.protocol.design import consensus_gain
from gcons_control.protocol.modal import modal_stability
from tests.references import (
    PAPER_CLUSTERS,
    assert_same_spectrum,
    paper_adjacency,
    random_consensusable_network,
    ref_laplacian,
    ref_reduced_laplacian,
    union_modes,
)

OSC_A = np.array([[0.0, 1.0], [-1.0, 0.0]])
OSC_B = np.array([[0.0], [1.0]])
OSC_K = consensus_gain(OSC_A, OSC_B)[0]


# ---------------------------------------------------------------------------
# closed_loop, eq. (4)
# ---------------------------------------------------------------------------

@pytest.mark.filterwarnings("ignore::gcons_control.exceptions.HurwitzWarning")
@pytest.mark.parametrize("n,n_u,seed", [(1, 1, 0), (1, 2, 1), (2, 1, 2),
                                        (2, 2, 3), (4, 1, 4), (4, 2, 5)])
def test_kronecker_property(n, n_u, seed):
    """sigma(I (x) A - d L (x) BK) = U_{lambda in sigma(L)} sigma(A - d lambda BK)."""
    net, rng = random_consensusable_network(seed)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, n_u))
    K = rng.standard_normal((n_u, n))
    delta = rng.uniform(0.3, 3.0)
    sys = closed_loop(A, B, K, net, delta)
    assert isinstance(sys, control.StateSpace)
    L = np.asarray(net.laplacian)
    np.testing.assert_allclose(
        sys.A, np.kron(np.eye(net.n_agents), A) - delta * np.kron(L, B @ K),
        rtol=0, atol=0)
    assert_same_spectrum(np.linalg.eigvals(sys.A),
                         union_modes(A, B @ K, delta, np.linalg.eigvals(L)))


def test_closed_loop_agent_equation():
    """Row block l of the state matrix is eq. (3): x_l' = A x_l - d BK sum l_lk x_k."""
    net, rng = random_consensusable_network(11)
    A, B = rng.standard_normal((3, 3)), rng.standard_normal((3, 2))
    K = rng.standard_normal((2, 3))
    d = 0.7
    sys = closed_loop(A, B, K, net, d)
    W = np.asarray(net.adjacency)
    x = rng.standard_normal((net.n_agents, 3))
    xdot = (sys.A @ x.ravel()).reshape(net.n_agents, 3)
    for l in range(net.n_agents):
        u = d * K @ sum(W[l, k] * (x[k] - x[l]) for k in range(net.n_agents))
        np.testing.assert_allclose(xdot[l], A @ x[l] + B @ u, atol=1e-12)


def test_closed_loop_signals_and_inputs():
    net = paper_network()
    sys = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, name="paper")
    assert sys.name == "paper"
    # default: an input on every state equation (a square system, B_cl = I)
    assert (sys.nstates, sys.ninputs, sys.noutputs) == (20, 20, 20)
    # the paper's agents 1..10 (Section IV-B)
    assert sys.state_labels[:4] == ["x_1[0]", "x_1[1]", "x_2[0]", "x_2[1]"]
    assert sys.output_labels == sys.state_labels
    assert sys.input_labels[:2] == ["w_1[0]", "w_1[1]"]
    np.testing.assert_array_equal(sys.C, np.eye(20))
    np.testing.assert_array_equal(sys.B, np.eye(20))
    assert sys.find_state("x_8[1]") == 15             # agent 8 is row 7
    sys_u = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, inputs="agents")
    assert sys_u.ninputs == 10
    assert sys_u.input_labels[:2] == ["u_1[0]", "u_2[0]"]
    np.testing.assert_array_equal(sys_u.B, np.kron(np.eye(10), OSC_B))
    np.testing.assert_array_equal(sys_u.A, sys.A)
    np.testing.assert_array_equal(sys_u.D, np.zeros((20, 10)))
    auto = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, inputs=None)
    assert (auto.ninputs, auto.B.shape) == (0, (20, 0))
    np.testing.assert_array_equal(auto.A, sys.A)


def test_closed_loop_input_kinds_against_kronecker():
    """B_cl of every input kind, from the indicator built here."""
    net = paper_network()
    B = np.array([[0.0, 1.0], [1.0, 0.5]])           # n_u = 2
    K = np.array([[0.3, 0.1], [0.2, 0.4]])
    H = np.zeros((10, 5))
    H[np.arange(10), np.arange(10) // 2] = 1.0
    cl = closed_loop(OSC_A, B, K, net, 1.0, inputs="clusters")
    np.testing.assert_array_equal(cl.B, np.kron(H, B))
    assert cl.input_labels == [f"u_C{i}[{k}]" for i in range(1, 6) for k in range(2)]
    ch = closed_loop(OSC_A, B, K, net, 1.0, inputs=[7, 2])     # agents 7 and 2, by name
    E = np.zeros((10, 2))
    E[6, 0] = E[1, 1] = 1.0                          # their rows: 6 and 1
    np.testing.assert_array_equal(ch.B, np.kron(E, B))
    assert ch.input_labels == ["u_7[0]", "u_7[1]", "u_2[0]", "u_2[1]"]
    # agents by name (a networkx graph with named nodes)
    G = nx.relabel_nodes(net.to_networkx(), {l: f"a{l}" for l in net.nodes})
    named = ClusteredNetwork.from_networkx(G, "cluster")
    sn = closed_loop(OSC_A, B, K, named, 1.0, inputs=["a7", "a2"], outputs=["a3"])
    assert sn.input_labels[0] == "u_a7[0]" and sn.output_labels == ["x_a3[0]", "x_a3[1]"]
    pos = [named.nodes.index("a7"), named.nodes.index("a2")]
    E = np.zeros((10, 2))
    E[pos[0], 0] = E[pos[1], 1] = 1.0
    np.testing.assert_array_equal(sn.B, np.kron(E, B))


def test_closed_loop_output_kinds():
    net = paper_network()
    sys = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, outputs="cluster_means")
    H = np.zeros((10, 5))
    H[np.arange(10), np.arange(10) // 2] = 1.0
    np.testing.assert_allclose(sys.C, np.kron(H.T / 2.0, np.eye(2)), atol=0)
    assert sys.output_labels[-1] == "mean_C5[1]"
    ag = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, outputs=[10, 1])
    assert ag.output_labels == ["x_10[0]", "x_10[1]", "x_1[0]", "x_1[1]"]
    np.testing.assert_array_equal(ag.C, np.eye(20)[[18, 19, 0, 1]])


@pytest.mark.parametrize("seed", range(3))
def test_cluster_errors_output_obeys_eq_9(seed):
    """y = e (outputs="cluster_errors") satisfies C A_cl = A_err C with A_err
    from L-hat of eqs. (10)-(13) assembled here block by block."""
    net, rng = random_consensusable_network(seed)
    A = rng.standard_normal((2, 2))
    B = rng.standard_normal((2, 1))
    K = rng.standard_normal((1, 2))
    sys = closed_loop(A, B, K, net, 1.3, outputs="cluster_errors")
    np.testing.assert_array_equal(sys.C, _difference_map(net, 2))
    lhat = ref_reduced_laplacian(np.asarray(net.adjacency), [list(c) for c in net.cluster_positions])
    A_err = np.kron(np.eye(lhat.shape[0]), A) - 1.3 * np.kron(lhat, B @ K)
    np.testing.assert_allclose(sys.C @ sys.A, A_err @ sys.C, atol=1e-12)
    nr = [int(l) for l in net.nonrepresentatives]
    assert sys.output_labels == [f"e_{l}[{j}]" for l in nr for j in range(2)]


def test_closed_loop_bad_inputs_and_outputs():
    net = paper_network()
    with pytest.raises(ValueError, match="inputs"):
        closed_loop(OSC_A, OSC_B, OSC_K, net, 1.0, inputs="all")
    with pytest.raises(ValueError, match="outputs"):
        closed_loop(OSC_A, OSC_B, OSC_K, net, 1.0, outputs="cluster_spread")
    with pytest.raises(ValueError, match="0, which is not a node"):   # names 1..10
        closed_loop(OSC_A, OSC_B, OSC_K, net, 1.0, inputs=[3, 0])
    with pytest.raises(ValueError, match="twice"):
        closed_loop(OSC_A, OSC_B, OSC_K, net, 1.0, outputs=[3, 3])
    with pytest.raises(ValueError, match="not a node"):
        closed_loop(OSC_A, OSC_B, OSC_K, net, 1.0, outputs=["z"])
    with pytest.raises(ValueError, match="no agent"):
        closed_loop(OSC_A, OSC_B, OSC_K, net, 1.0, inputs=[])
    W = np.array([[0, 1.0], [1.0, 0]])
    single = ClusteredNetwork(W, [(0,), (1,)], allow_trivial=True)
    with pytest.raises(ValueError, match="singleton"):
        closed_loop(OSC_A, OSC_B, OSC_K, single, 1.0, outputs="cluster_errors")


# ---------------------------------------------------------------------------
# discrete time
# ---------------------------------------------------------------------------

def _sampled_oscillator(h):
    agent = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), h)
    Kd = control.dlqr(agent.A, agent.B, np.eye(2), 1.0)[0]
    return agent, Kd


def test_discrete_closed_loop_and_error_system():
    net = paper_network()
    h = 0.1
    agent, Kd = _sampled_oscillator(h)
    Ad, Bd = np.asarray(agent.A), np.asarray(agent.B)
    # the sampled agent: A_d = expm(A h) (zero-order hold)
    np.testing.assert_allclose(Ad, scipy.linalg.expm(OSC_A * h), atol=1e-14)
    for sys in (closed_loop(agent, None, Kd, net, 2.5),
                closed_loop(Ad, Bd, Kd, net, 2.5, dt=h)):
        assert sys.dt == h and sys.isdtime(strict=True)
        np.testing.assert_allclose(
            sys.A, np.kron(np.eye(10), Ad) - 2.5 * np.kron(ref_laplacian(paper_adjacency()),
                                                           Bd @ Kd), atol=1e-15)
    err = error_system(agent, None, Kd, net, 2.5, inputs=None)
    assert err.dt == h
    lhat = ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS)
    np.testing.assert_allclose(err.A, np.kron(np.eye(5), Ad) - 2.5 * np.kron(lhat, Bd @ Kd),
                               atol=1e-15)
    # x(k + 1) = A_cl x(k): one step of the agents' equation with the protocol
    x = np.random.default_rng(0).standard_normal((10, 2))
    W = paper_adjacency()
    step = closed_loop(agent, None, Kd, net, 2.5, inputs=None).A @ x.ravel()
    for l in range(10):
        u = 2.5 * Kd @ sum(W[l, k] * (x[k] - x[l]) for k in range(10))
        np.testing.assert_allclose(step[2 * l:2 * l + 2], Ad @ x[l] + Bd @ u, atol=1e-14)
    assert closed_loop(Ad, Bd, Kd, net, 2.5, dt=True).dt is True


def test_discrete_dt_errors_and_schur_warning():
    net = paper_network()
    agent, Kd = _sampled_oscillator(0.1)
    with pytest.raises(ValueError, match="disagrees"):
        closed_loop(agent, None, Kd, net, 2.5, dt=0.2)
    with pytest.raises(ValueError, match="B must be None"):
        closed_loop(agent, np.asarray(agent.B), Kd, net, 2.5)
    with pytest.raises(ValueError, match="dt"):
        closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, dt=-1.0)
    with pytest.warns(HurwitzWarning, match="Schur"):
        closed_loop(0.5 * np.eye(2), OSC_B, OSC_K, net, 1.0, dt=0.1)


def test_closed_loop_agents_input_enters_through_B():
    net = paper_network()
    sys = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, inputs="agents")
    # a unit input on agent 3 only adds B to agent 3's derivative
    u = np.zeros(10)
    u[3] = 1.0
    x = np.linspace(-1.0, 1.0, 20)
    xdot = sys.A @ x + sys.B @ u
    xdot_expected = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5).A @ x
    xdot_expected[6:8] += OSC_B.ravel()
    np.testing.assert_allclose(xdot, xdot_expected, atol=1e-14)


@pytest.mark.parametrize("fn", [closed_loop, error_system, modal_stability])
@pytest.mark.parametrize("delta", [0.0, -1.0, np.nan, np.inf])
def test_bad_delta(fn, delta):
    with pytest.raises(ValueError, match="delta"):
        fn(OSC_A, OSC_B, OSC_K, paper_network(), delta)


@pytest.mark.parametrize("fn", [closed_loop, error_system, modal_stability])
def test_delta_type(fn):
    with pytest.raises(TypeError, match="delta"):
        fn(OSC_A, OSC_B, OSC_K, paper_network(), "1.0")
    # numpy scalars are fine
    fn(OSC_A, OSC_B, OSC_K, paper_network(), np.float32(1.0))


@pytest.mark.parametrize("fn", [closed_loop, error_system, modal_stability])
@pytest.mark.parametrize("A,B,K,name", [
    (OSC_A, OSC_B, [[1.0, 2.0, 3.0]], "K"),
    (OSC_A, OSC_B, [[1.0], [2.0]], "K"),
    (OSC_A, [[0.0], [1.0], [0.0]], OSC_K, "B"),
    ([[0.0, 1.0]], OSC_B, OSC_K, "A"),
])
def test_shape_errors(fn, A, B, K, name):
    with pytest.raises(DimensionError, match=rf"{name} matrix.*expected.*found"):
        fn(A, B, K, paper_network(), 1.0)


@pytest.mark.parametrize("fn", [closed_loop, error_system, modal_stability])
def test_not_equitable_raised_first(fn):
    W = paper_adjacency()
    W[0, 6] = 0.3
    net = ClusteredNetwork(W, PAPER_CLUSTERS)
    with pytest.raises(NotEquitableError):
        fn(OSC_A, OSC_B, OSC_K, net, 1.0)


@pytest.mark.parametrize("fn", [closed_loop, error_system, modal_stability])
def test_hurwitz_warning(fn):
    with pytest.warns(HurwitzWarning):
        fn([[-1.0, 0.0], [0.0, -2.0]], OSC_B, OSC_K, paper_network(), 1.0)


def test_not_a_network():
    with pytest.raises(TypeError, match=r"ClusteredNetwork\(adjacency, clusters\) first"):
        closed_loop(OSC_A, OSC_B, OSC_K, paper_adjacency(), 1.0)
    with pytest.raises(TypeError, match=r"ClusteredNetwork.from_networkx"):
        closed_loop(OSC_A, OSC_B, OSC_K, nx.DiGraph([(0, 1)]), 1.0)


def test_dense_limit():
    net = paper_network()
    with pytest.raises(DenseTooLargeError, match="closed_loop_operator"):
        closed_loop(OSC_A, OSC_B, OSC_K, net, 1.0, dense_limit=19)
    with pytest.raises(DenseTooLargeError, match="modal_stability"):
        error_system(OSC_A, OSC_B, OSC_K, net, 1.0, dense_limit=9)
    assert closed_loop(OSC_A, OSC_B, OSC_K, net, 1.0,
                       dense_limit=20).nstates == 20


def test_inputs_not_mutated():
    A, B, K = OSC_A.copy(), OSC_B.copy(), OSC_K.copy()
    W = paper_adjacency()
    net = ClusteredNetwork(W, PAPER_CLUSTERS, convention="in")
    for fn in (closed_loop, error_system, modal_stability):
        fn(A, B, K, net, 1.0)
    np.testing.assert_array_equal(A, OSC_A)
    np.testing.assert_array_equal(B, OSC_B)
    np.testing.assert_array_equal(K, OSC_K)
    np.testing.assert_array_equal(W, paper_adjacency())


def test_sparse_network():
    net_s = ClusteredNetwork(sp.csr_array(paper_adjacency()), PAPER_CLUSTERS)
    sys_s = closed_loop(OSC_A, OSC_B, OSC_K, net_s, 1.3)
    sys_d = closed_loop(OSC_A, OSC_B, OSC_K, paper_network(), 1.3)
    np.testing.assert_array_equal(sys_s.A, sys_d.A)


# ---------------------------------------------------------------------------
# error_system, eq. (9)
# ---------------------------------------------------------------------------

def _difference_map(net, n):
    """E with e = E x: e_l = x_l - x_rep(l), rows ordered as L-hat."""
    L = net.n_agents
    rep = {l: c[0] for c in net.cluster_positions for l in c}
    nr = np.asarray(net.nonrepresentatives)
    E = np.zeros((nr.size * n, L * n))
    for r, l in enumerate(nr):
        E[r * n:(r + 1) * n, l * n:(l + 1) * n] = np.eye(n)
        E[r * n:(r + 1) * n, rep[l] * n:(rep[l] + 1) * n] -= np.eye(n)
    return E


@pytest.mark.parametrize("seed", range(4))
def test_error_system_is_the_difference_dynamics(seed):
    """E A_cl = A_err E: eq. (9) is exactly what the differences obey
    (this holds only under Assumption 1)."""
    net, rng = random_consensusable_network(seed)
    n = 2
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, 1))
    K = rng.standard_normal((1, n))
    d = 1.7
    E = _difference_map(net, n)
    A_cl = closed_loop(A, B, K, net, d).A
    err = error_system(A, B, K, net, d)
    np.testing.assert_allclose(E @ A_cl, err.A @ E, atol=1e-12)
    np.testing.assert_allclose(
        err.A, np.kron(np.eye(E.shape[0] // n), A)
        - d * np.kron(np.asarray(net.reduced_laplacian), B @ K), atol=0)


def test_error_system_names():
    net, _ = random_consensusable_network(3)
    err = error_system(OSC_A, OSC_B, OSC_K, net, 1.0)
    nr = [int(l) for l in net.nonrepresentatives]
    assert err.state_labels == [f"e_{l}[{j}]" for l in nr for j in range(2)]
    assert err.output_labels == err.state_labels
    assert err.input_labels == [f"w_{l}[{j}]" for l in nr for j in range(2)]
    np.testing.assert_array_equal(err.B, np.eye(len(nr) * 2))
    assert error_system(OSC_A, OSC_B, OSC_K, net, 1.0, inputs=None).ninputs == 0
    with pytest.raises(ValueError, match="inputs"):
        error_system(OSC_A, OSC_B, OSC_K, net, 1.0, inputs="agents")


def test_error_system_single_state():
    # n = 1 and a single non-representative: a one-state system
    W = np.array([[0, 1.0, 0], [1.0, 0, 0], [0.5, 0.5, 0]])
    net = ClusteredNetwork(W, [(0, 1), (2,)], convention="in")
    err = error_system([[1.0]], [[1.0]], [[2.0]], net, 1.0, inputs=None)
    assert (err.nstates, err.ninputs, err.noutputs) == (1, 0, 1)
    np.testing.assert_allclose(err.A, [[1.0 - 2.0 * 2.0]])
    resp = control.initial_response(err, np.linspace(0, 1, 3), [1.0])
    np.testing.assert_allclose(resp.states[0, -1], np.exp(-3.0), rtol=1e-10)


def test_error_system_all_singletons():
    W = np.array([[0, 1.0], [1.0, 0]])
    net = ClusteredNetwork(W, [(0,), (1,)], allow_trivial=True)
    with pytest.raises(ValueError, match="singleton"):
        error_system(OSC_A, OSC_B, OSC_K, net, 1.0)
    ms = modal_stability(OSC_A, OSC_B, OSC_K, net, 1.0)
    assert ms.n_modes == 0 and ms.is_stable


# ---------------------------------------------------------------------------
# closed_loop_operator: the matrix of eq. (4) without a dense array
# ---------------------------------------------------------------------------

# a 3-state agent with 2 inputs (n_u < n: the low-rank matvec), and with
# B = I (n_u = n: the full-rank matvec)
A3 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-0.5, -1.0, 0.2]])
B3 = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
K3 = consensus_gain(A3, B3)[0]
B3F = np.eye(3)
K3F = consensus_gain(A3, B3F)[0]


def dense_M(A, B, K, net, delta):
    """I (x) A - delta L (x) BK with numpy.kron."""
    lap = net.laplacian
    lap = lap.toarray() if sp.issparse(lap) else np.asarray(lap)
    return np.kron(np.eye(lap.shape[0]), A) - delta * np.kron(lap, B @ K)


@pytest.fixture(scope="module")
def small_net():
    return random_equitable_network(3, [4, 5, 6], seed=3)


@pytest.mark.parametrize("system", [(OSC_A, OSC_B, OSC_K), (A3, B3, K3), (A3, B3F, K3F)])
def test_operator_matches_dense_kronecker(small_net, system):
    A, B, K = system
    n, L = A.shape[0], small_net.n_agents
    M = dense_M(A, B, K, small_net, 1.7)
    op = closed_loop_operator(A, B, K, small_net, 1.7)
    csr = closed_loop_operator(A, B, K, small_net, 1.7, kind="csr")
    assert isinstance(op, KroneckerOperator) and sp.issparse(csr)
    assert op.shape == csr.shape == (n * L, n * L)
    rng = np.random.default_rng(0)
    x = rng.standard_normal(n * L)
    X = rng.standard_normal((n * L, 3))
    np.testing.assert_allclose(op @ x, M @ x, atol=1e-12)
    np.testing.assert_allclose(op.matmat(X), M @ X, atol=1e-12)
    np.testing.assert_allclose(op.rmatvec(x), M.T @ x, atol=1e-12)
    np.testing.assert_allclose(op.H @ x, M.T @ x, atol=1e-12)
    np.testing.assert_allclose(csr.toarray(), M, atol=1e-14)
    np.testing.assert_allclose(op.apply(x.reshape(L, n)).ravel(), M @ x, atol=1e-12)
    X3 = X.reshape(L, n, 3)
    np.testing.assert_allclose(op.apply(X3).reshape(n * L, 3), M @ X, atol=1e-12)
    np.testing.assert_allclose(op.todense(), M, atol=1e-14)
    assert op.onenorm() == pytest.approx(np.abs(M).sum(axis=0).max())
    assert op.onenorm_bound() >= op.onenorm() * (1 - 1e-12)


def test_operator_dense_network_and_no_mutation():
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]], float)
    net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
    A, B, K = OSC_A.copy(), OSC_B.copy(), OSC_K.copy()
    op = closed_loop_operator(A, B, K, net, 2.0)
    x = np.arange(8.0)
    np.testing.assert_allclose(op @ x, dense_M(OSC_A, OSC_B, OSC_K, net, 2.0) @ x)
    assert np.array_equal(A, OSC_A) and np.array_equal(K, OSC_K)


def test_operator_todense_too_large():
    net = random_equitable_network(4, 300, seed=0)
    op = closed_loop_operator(OSC_A, OSC_B, OSC_K, net, 1.0)
    with pytest.raises(DenseTooLargeError, match=r"2400 x 2400.*tocsr"):
        op.todense(dense_limit=2000)


def test_operator_bad_inputs(small_net):
    with pytest.raises(ValueError, match="kind"):
        closed_loop_operator(OSC_A, OSC_B, OSC_K, small_net, 1.0, kind="dense")
    with pytest.raises(DimensionError):
        closed_loop_operator(OSC_A, OSC_B, [[1.0, 2.0, 3.0]], small_net, 1.0)
    with pytest.raises(ValueError, match="delta"):
        closed_loop_operator(OSC_A, OSC_B, OSC_K, small_net, -1.0)
    W = np.array([[0, 1, 0], [1, 0, 0], [.5, 0, 0]], float)
    with pytest.raises(NotEquitableError):
        closed_loop_operator(OSC_A, OSC_B, OSC_K, ClusteredNetwork(W, [[0], [1, 2]]), 1.0)
