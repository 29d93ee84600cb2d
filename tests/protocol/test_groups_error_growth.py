"""consensus_groups on a run whose intra-cluster errors diverge more slowly
than the states: no consensus, whatever the relative size of the errors.

Expected values from scipy.linalg.expm of the dense closed loop (4), built
here from its definition, not from the package."""

import warnings

import control as ct
import numpy as np
import pytest
import scipy.linalg

import gcons_control as gc


def _case():
    A = np.array([[0.5, 1.0], [-1.0, 0.5]])
    B = np.array([[0.0], [1.0]])
    K = ct.care(A, B, np.eye(2))[2]            # K = B^T P, eq. (16)
    W = np.zeros((4, 4))
    W[0, 1] = W[1, 0] = W[2, 3] = W[3, 2] = 0.05
    W[2, 0] = W[3, 1] = 1.0
    return A, B, K, W


def _errors(x, n=2):
    """max over clusters {0,1}, {2,3} of max_l ||x_l - mean||."""
    X = x.reshape(4, n)
    return max(np.max(np.linalg.norm(X[c] - X[c].mean(axis=0), axis=1))
               for c in ([0, 1], [2, 3]))


@pytest.mark.parametrize("outputs", ["states", "cluster_stats"])
def test_slowly_diverging_errors_are_no_consensus(outputs):
    A, B, K, W = _case()
    net = gc.ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
    x0 = np.random.default_rng(1).standard_normal(8)
    L = np.diag(W.sum(axis=1)) - W
    M = np.kron(np.eye(4), A) - np.kron(L, B @ K)
    xT = scipy.linalg.expm(100.0 * M) @ x0
    # the brute force: errors grow by ~1e15 while the states grow by ~1e21,
    # so the errors are small relative to the states yet diverge
    ratio = _errors(xT) / _errors(x0)
    assert ratio > 1e10
    t = np.linspace(0, 100, 1001)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gc.DivergenceWarning)
        r = gc.simulate(A, B, K, net, 1.0, t, x0, outputs=outputs)
    cg = gc.consensus_groups(r)
    assert cg.intra_cluster_consensus is False
    assert str(cg).startswith("NO group consensus")
    if outputs == "states":
        np.testing.assert_allclose(cg.error_growth, ratio, rtol=1e-6)
    # the same from python-control's own response, read by state labels
    r2 = ct.initial_response(gc.closed_loop(A, B, K, net, 1.0), t, x0)
    cg2 = gc.consensus_groups(r2, net)
    assert cg2.intra_cluster_consensus is False
    np.testing.assert_allclose(cg2.error_growth, ratio, rtol=1e-6)
    assert "error_growth" in cg2.to_dict()


def test_decaying_errors_still_consensus():
    net = gc.paper_network()
    A, B = gc.harmonic_oscillator()
    K = ct.care(A, B, np.eye(2))[2]
    x0 = np.random.default_rng(0).standard_normal(20)
    t = np.linspace(0, 40, 401)
    cg = gc.consensus_groups(gc.simulate(A, B, K, net, 2.5, t, x0))
    assert cg.intra_cluster_consensus is True and cg.error_growth < 1e-6
    assert cg.group_names == (("C1", "C2", "C4"), ("C3",), ("C5",))   # the paper's groups


def test_final_states_alone_have_no_error_growth():
    X = np.repeat([[1.0, 0.0], [1.0, 0.0], [0.0, 2.0], [1.0, 0.0], [-1.0, 1.0]], 2, axis=0)
    cg = gc.consensus_groups(X, gc.paper_network())
    assert cg.error_growth is None and cg.intra_cluster_consensus is True


def test_pattern_speaks_the_cluster_names():
    # the paper's three groups at delta = 2.5 (Section IV-B), in its names
    net = gc.paper_network()
    A, B = gc.harmonic_oscillator()
    K = ct.care(A, B, np.eye(2))[2]
    pat = gc.asymptotic_pattern(A, B, K, net, 2.5)
    assert pat.group_names == (("C1", "C2", "C4"), ("C3",), ("C5",))
    assert pat.group_of("C4") == pat.group_of("C1") != pat.group_of("C5")
    assert "{C1, C2, C4}" in str(pat)
    assert pat.to_dict()["group_names"] == [["C1", "C2", "C4"], ["C3"], ["C5"]]
    with pytest.raises(gc.ParameterError, match="cluster names"):
        pat.group_of(0)
