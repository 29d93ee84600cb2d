"""Signal labels of the systems the package builds: python-control's
range syntax selects one agent, node and cluster names appear where they are
identifiers, and ``control.interconnect`` composes on agent, cluster-mean,
error and cluster-input signals.

Expected matrices and trajectories are built here with numpy from the
adjacency (the Laplacian, the indicator, the Kronecker products), never
from the package's own output.
"""

import control as ct
import numpy as np
import pytest
import scipy.linalg

from gcons_control import ClusteredNetwork, closed_loop, error_system, paper_network, simulate
from gcons_control.protocol._signals import Signals, label_keys
from tests.references import (
    PAPER_CLUSTERS,
    paper_adjacency,
    ref_closed_loop_matrix,
    ref_indicator,
    ref_quotient_laplacian,
    riccati_oscillator,
)

OSC_A, OSC_B, OSC_K = riccati_oscillator()        # the paper's agents, eq. (33), (16)
PAPER_LABELS = np.repeat(np.arange(5), 2)          # node l is in cluster l // 2
pytestmark = pytest.mark.filterwarnings("ignore:Unused (input|output):UserWarning")


def _expm_states(M, x0, t):
    return np.column_stack([scipy.linalg.expm(M * tk) @ x0 for tk in t])


# ---------------------------------------------------------------------------
# the scheme
# ---------------------------------------------------------------------------

def test_labels_of_the_paper_closed_loop():
    sys = closed_loop(OSC_A, OSC_B, OSC_K, paper_network(), 2.5)
    # the paper's agents 1..10 (Section IV-B); agent a is row a - 1
    assert sys.state_labels == [f"x_{a}[{j}]" for a in range(1, 11) for j in range(2)]
    assert sys.output_labels == sys.state_labels
    assert sys.input_labels == [f"w_{a}[{j}]" for a in range(1, 11) for j in range(2)]
    # one agent's states are one python-control signal range (x_1 is not x_10)
    for a in range(1, 11):
        assert sys.find_states(f"x_{a}") == [2 * a - 2, 2 * a - 1]
        assert sys.find_states(f"x_{a}[0:2]") == [2 * a - 2, 2 * a - 1]
        assert sys.find_outputs(f"x_{a}[1:]") == [2 * a - 1]


def test_node_and_cluster_names_are_used_when_they_are_identifiers():
    W = paper_adjacency()
    names = [f"n{l + 1}" for l in range(10)]
    labels = [f"C{l // 2 + 1}" for l in range(10)]
    net = ClusteredNetwork(W, labels, nodes=names, convention="in")
    sys = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, inputs="clusters",
                      outputs="cluster_means")
    assert sys.state_labels[:4] == ["x_n1[0]", "x_n1[1]", "x_n2[0]", "x_n2[1]"]
    assert sys.input_labels == [f"u_C{i + 1}[0]" for i in range(5)]
    assert sys.output_labels[:2] == ["mean_C1[0]", "mean_C1[1]"]
    assert sys.find_states("x_n10") == [18, 19]
    err = error_system(OSC_A, OSC_B, OSC_K, net, 2.5)
    assert err.state_labels[:2] == ["e_n2[0]", "e_n2[1]"]      # n2 - n1


@pytest.mark.parametrize("names", [
    ["a-b", "c", "d", "e", "f", "g", "h", "i", "j", "k"],      # not an identifier
    ["x y"] + [f"v{i}" for i in range(9)],                     # a space
    [1, "1"] + [f"v{i}" for i in range(8)],                    # equal as text
])
def test_positions_for_all_when_a_name_is_unusable(names):
    net = ClusteredNetwork(paper_adjacency(), PAPER_LABELS.tolist(), nodes=names, convention="in")
    sys = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, inputs="agents")
    assert sys.state_labels[::2] == [f"x_p{l}[0]" for l in range(10)]
    assert sys.input_labels == [f"u_p{l}[0]" for l in range(10)]


def test_position_keys_never_read_as_names():
    # integer names with a negative one: "-1" is no identifier, so every key is a
    # position; "x_1" must then not be a label at all (node 1 is at position 2)
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    net = ClusteredNetwork(W, [[-1, 0], [1, 2]], nodes=[-1, 0, 1, 2], convention="in")
    sys = closed_loop(OSC_A, OSC_B, OSC_K, net, 1.0)
    assert sys.state_labels[::2] == ["x_p0[0]", "x_p1[0]", "x_p2[0]", "x_p3[0]"]
    t = np.linspace(0, 1, 3)
    r = simulate(OSC_A, OSC_B, OSC_K, net, 1.0, t, np.arange(8.0), outputs=[1])
    assert r.output_labels == ["x_p2[0]", "x_p2[1]"]          # node named 1, position 2
    np.testing.assert_array_equal(r.outputs[:, 0], [4.0, 5.0])
    assert label_keys(["p0", "a b"]) == ["pp0", "pp1"]        # a name "p0" is never a key


def test_label_keys():
    assert label_keys(["a", "b_2", 7]) == ["a", "b_2", "7"]
    assert label_keys(["a", "a.b"]) == ["p0", "p1"]
    assert label_keys([2, "2"]) == ["p0", "p1"]
    assert label_keys(["é", "ß"]) == ["é", "ß"]         # \w is unicode in python-control too
    net = paper_network()
    assert Signals(net).agents("x", [3], 2) == ["x_4[0]", "x_4[1]"]     # row 3: agent 4
    assert Signals(net).clusters("mean", [4], 1) == ["mean_C5[0]"]


# ---------------------------------------------------------------------------
# control.interconnect on agent, cluster, error and input signals
# ---------------------------------------------------------------------------

def test_interconnect_selects_one_agent_by_a_range():
    net = paper_network()
    W = paper_adjacency()
    plant = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, name="plant")
    # the paper's agent 4 (row 3)
    ic = ct.interconnect([plant], inplist=["plant.w_4[0:2]"], inputs=["w[0]", "w[1]"],
                         outlist=["plant.x_4[0:2]"], outputs=["y[0]", "y[1]"])
    M = ref_closed_loop_matrix(W, OSC_A, OSC_B, OSC_K, 2.5)
    np.testing.assert_allclose(ic.A, M, atol=1e-14)
    E = np.zeros((2, 20))
    E[0, 6] = E[1, 7] = 1.0
    np.testing.assert_array_equal(ic.C, E)
    np.testing.assert_array_equal(ic.B, E.T)
    x0 = np.random.default_rng(0).standard_normal(20)
    t = np.linspace(0, 5, 51)
    y = ct.initial_response(ic, t, x0).outputs
    np.testing.assert_allclose(y, _expm_states(M, x0, t)[6:8], atol=1e-9)


def test_interconnect_cluster_mean_and_error_signals():
    net = paper_network()
    W = paper_adjacency()
    means = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, outputs="cluster_means",
                        name="means")
    errs = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, outputs="cluster_errors",
                       name="errs")
    # e_l = x_l - x_rep for the paper's agents 2, 4, 6, 8, 10 (rows 1, 3, 5, 7, 9)
    assert errs.output_labels == [f"e_{a}[{j}]" for a in (2, 4, 6, 8, 10) for j in range(2)]
    M = ref_closed_loop_matrix(W, OSC_A, OSC_B, OSC_K, 2.5)
    x0 = np.random.default_rng(1).standard_normal(20)
    t = np.linspace(0, 4, 41)
    X = _expm_states(M, x0, t).reshape(10, 2, -1)
    ic_m = ct.interconnect([means], inplist=[], outlist=["means.mean_C3[0:2]"],
                           outputs=2)
    np.testing.assert_allclose(ct.initial_response(ic_m, t, x0).outputs,
                               0.5 * (X[4] + X[5]), atol=1e-9)
    ic_e = ct.interconnect([errs], inplist=[], outlist=["errs.e_4"], outputs=2)
    np.testing.assert_allclose(ct.initial_response(ic_e, t, x0).outputs,
                               X[3] - X[2], atol=1e-9)
    # the error system's own states, by range
    es = error_system(OSC_A, OSC_B, OSC_K, net, 2.5, name="es")
    assert es.find_states("e_8") == [6, 7]


def test_feedback_through_a_cluster_input():
    """A controller closes a loop from cluster C1's mean to C1's leader
    input: the composed state matrix is A_cl - k (h_1 (x) B) (h_1^T/2 (x) e_1^T)."""
    net = paper_network()
    W = paper_adjacency()
    k = 0.7
    plant = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, inputs="clusters",
                        outputs="cluster_means", name="plant")
    ctrl = ct.ss([], [], [], [[-k, 0.0]], inputs=["m[0]", "m[1]"], outputs=["v[0]"],
                 name="ctrl")
    ic = ct.interconnect([plant, ctrl],
                         connections=[["plant.u_C1", "ctrl.v"], ["ctrl.m", "plant.mean_C1"]],
                         inplist=["plant.u_C5"], inputs=["r"],
                         outlist=["plant.mean_C1", "plant.mean_C5"], outputs=4)
    H = ref_indicator(PAPER_LABELS, 5)
    M = ref_closed_loop_matrix(W, OSC_A, OSC_B, OSC_K, 2.5)
    B0 = np.kron(H[:, [0]], OSC_B)
    C0 = np.kron(H[:, [0]].T / 2.0, np.eye(2))
    expected = M + B0 @ np.array([[-k, 0.0]]) @ C0
    np.testing.assert_allclose(ic.A, expected, atol=1e-14)
    np.testing.assert_allclose(ic.B, np.kron(H[:, [4]], OSC_B), atol=0)
    # the loop moves exactly the modes C1's leader input reaches
    assert not np.allclose(np.sort_complex(np.linalg.eigvals(ic.A)),
                           np.sort_complex(np.linalg.eigvals(M)))


def test_cluster_mean_response_is_the_quotient_system():
    """Leader inputs keep the group consensus manifold invariant (Assumption
    1): from cluster inputs to cluster means the closed loop is the quotient
    system (I_N (x) A - delta L_G (x) BK, I_N (x) B, I)."""
    net = paper_network()
    W = paper_adjacency()
    sys = closed_loop(OSC_A, OSC_B, OSC_K, net, 2.5, inputs="clusters",
                      outputs="cluster_means")
    LG = ref_quotient_laplacian(W, PAPER_CLUSTERS)
    Aq = np.kron(np.eye(5), OSC_A) - 2.5 * np.kron(LG, OSC_B @ OSC_K)
    Bq = np.kron(np.eye(5), OSC_B)
    for w in (0.05, 0.3, 1.7, 4.0):      # (the oscillator's poles +-1j stay)
        s = 1j * w
        G_ref = np.linalg.solve(s * np.eye(10) - Aq, Bq)
        np.testing.assert_allclose(sys(s), G_ref, atol=1e-10)
    # the README one-liner's SISO piece: C5's mean position from C1's leader
    siso = sys["mean_C5[0]", "u_C1[0]"]
    w = np.logspace(-2, 1, 8)
    mag = ct.frequency_response(siso, w).magnitude.ravel()
    ref = [abs(np.linalg.solve(1j * wk * np.eye(10) - Aq, Bq)[8, 0]) for wk in w]
    np.testing.assert_allclose(mag, ref, rtol=1e-9)


# ---------------------------------------------------------------------------
# python-control's tools with default arguments
# ---------------------------------------------------------------------------

def test_python_control_tools_with_default_arguments():
    import matplotlib.pyplot as plt

    W = np.array([[0, 1, 0], [1, 0, 0], [0.5, 0.5, 0.0]])
    net = ClusteredNetwork(W, [[0, 1], [2]], convention="in")
    A, B, K = np.array([[0.2]]), np.array([[1.0]]), np.array([[1.0]])
    sys = closed_loop(A, B, K, net, 1.5)
    M = ref_closed_loop_matrix(W, A, B, K, 1.5)
    try:
        pz = ct.pole_zero_plot(sys)               # python-control's zeros need a square system
        assert pz is not None
        pzm = ct.pole_zero_map(sys)
        np.testing.assert_allclose(np.sort_complex(pzm.poles),
                                   np.sort_complex(np.linalg.eigvals(M)), atol=1e-12)
        assert pzm.zeros.size == 0
        wn, zeta, poles = ct.damp(sys, doprint=False)
        np.testing.assert_allclose(np.sort(wn), np.sort(np.abs(np.linalg.eigvals(M))),
                                   atol=1e-12)
        step = ct.step_response(sys)
        assert step.outputs.shape[:2] == (3, 3)
        ct.bode_plot(sys)
        # the README one-liner
        leader = closed_loop(A, B, K, net, 1.5, inputs="clusters", outputs="cluster_means")
        ct.bode_plot(leader["mean_1[0]", "u_0[0]"])
    finally:
        plt.close("all")
