"""Every reduction of ``simulate`` against numpy reductions of the exact solution.

The clusters are not contiguous (``shuffle=True``) and, in one network, of
unequal sizes; in the other of equal sizes with interleaved members (the
shape on which a reduction over the wrong axis of an ``(N, size, ...)``
view goes unnoticed when members are contiguous).  The reference is the
full state ``scipy.linalg.expm(M t) x0`` (continuous) or ``M^k x0``
(discrete) of the closed loop (4), ``M = I (x) A - delta L (x) BK`` built
here from the adjacency, reduced with numpy over each cluster's members.
"""

import control
import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from gcons_control import random_equitable_network, simulate

A = np.array([[0.0, 1.0], [-1.0, 0.0]])
B = np.array([[0.0], [1.0]])
K = control.care(A, B, np.eye(2))[2]
DELTA = 0.8
T = np.linspace(0.0, 3.0, 31)

NETS = {
    "unequal": lambda: random_equitable_network(3, [3, 2, 4], shuffle=True, seed=2),
    "equal": lambda: random_equitable_network(3, 3, shuffle=True, seed=2),
}


def _closed_loop(net, Ad, BKd):
    W = net.adjacency
    W = np.asarray(W.toarray() if sp.issparse(W) else W, dtype=float)
    L = np.diag(W.sum(axis=1)) - W
    return np.kron(np.eye(W.shape[0]), Ad) - DELTA * np.kron(L, BKd)


def _x0(net):
    return np.random.default_rng(7).standard_normal((net.n_agents, 2)) * [1.0, 3.0]


def _truth(net, discrete=False):
    """(T, L, n) states from the dense closed loop."""
    x0 = _x0(net).ravel()
    if discrete:
        M = _closed_loop(net, AD, BKD)
        X = [x0]
        for _ in range(T.size - 1):
            X.append(M @ X[-1])
        X = np.array(X)
    else:
        M = _closed_loop(net, A, B @ K)
        X = np.array([sla.expm(M * t) @ x0 for t in T])
    return X.reshape(T.size, net.n_agents, 2)


def _reduce(net, X, kind):
    """(N, n, T) per-cluster reductions of the (T, L, n) states."""
    out = []
    for c in net.cluster_positions:
        Xc = X[:, list(c), :]                      # (T, |C|, n)
        mean = Xc.mean(axis=1)
        if kind == "mean":
            r = mean
        elif kind == "max":
            r = np.abs(Xc - mean[:, None, :]).max(axis=1)
        else:
            r = np.sqrt(((Xc - mean[:, None, :]) ** 2).mean(axis=1))
        out.append(r.T)
    return np.array(out)


def _check_nets(net):
    sizes = [len(c) for c in net.cluster_positions]
    # not contiguous: some cluster's members are not consecutive positions
    assert any(max(c) - min(c) + 1 != len(c) for c in net.cluster_positions)
    return sizes


def _compare(resp, expected, X):
    got = resp.outputs.reshape(expected.shape)
    scale = np.abs(X).max()
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8 * scale)


CONTINUOUS = ["krylov", "initial_response"]


@pytest.mark.parametrize("shape", sorted(NETS))
@pytest.mark.parametrize("method", CONTINUOUS)
def test_cluster_means(shape, method):
    net = NETS[shape]()
    _check_nets(net)
    X = _truth(net)
    r = simulate(A, B, K, net, DELTA, T, _x0(net), method=method, outputs="cluster_means",
                 progress=False)
    assert r.outputs.shape == (2 * net.n_clusters, T.size)
    _compare(r, _reduce(net, X, "mean"), X)


@pytest.mark.parametrize("shape", sorted(NETS))
@pytest.mark.parametrize("spread", ["max", "rms"])
@pytest.mark.parametrize("method", CONTINUOUS)
def test_cluster_spread(shape, spread, method):
    net = NETS[shape]()
    _check_nets(net)
    X = _truth(net)
    r = simulate(A, B, K, net, DELTA, T, _x0(net), method=method, outputs="cluster_spread",
                 spread=spread, progress=False)
    assert r.outputs.shape == (2 * net.n_clusters, T.size)
    _compare(r, _reduce(net, X, spread), X)


@pytest.mark.parametrize("shape", sorted(NETS))
@pytest.mark.parametrize("method", CONTINUOUS)
def test_cluster_stats(shape, method):
    net = NETS[shape]()
    X = _truth(net)
    r = simulate(A, B, K, net, DELTA, T, _x0(net), method=method, outputs="cluster_stats",
                 spread="rms", progress=False)
    N = net.n_clusters
    assert r.outputs.shape == (4 * N, T.size)
    expected = np.concatenate([_reduce(net, X, "mean"), _reduce(net, X, "rms")])
    _compare(r, expected, X)
    assert r.output_labels[0].startswith("mean_") and r.output_labels[2 * N].startswith(
        "spread_")


@pytest.mark.parametrize("shape", sorted(NETS))
@pytest.mark.parametrize("method", CONTINUOUS)
def test_chosen_agents(shape, method):
    net = NETS[shape]()
    X = _truth(net)
    agents = [7, 0, 4, 5]                       # unsorted, across clusters
    r = simulate(A, B, K, net, DELTA, T, _x0(net), method=method, outputs=agents,
                 progress=False)
    expected = X[:, agents, :].transpose(1, 2, 0)        # (k, n, T)
    _compare(r, expected, X)


# ---------------------------------------------------------------------------
# discrete time: the sparse recursion and python-control's dense route
# ---------------------------------------------------------------------------

AD = sla.expm(A * 0.3)
BD = np.array([[0.3 ** 2 / 2], [0.3]])          # not the exact ZOH: any B works
KD = np.array([[0.4, 0.9]])
BKD = BD @ KD


@pytest.mark.parametrize("shape", sorted(NETS))
@pytest.mark.parametrize("method", ["recursion", "initial_response"])
@pytest.mark.parametrize("outputs", ["cluster_means", "cluster_spread", "cluster_stats",
                                     "agents"])
def test_discrete_reductions(shape, method, outputs):
    net = NETS[shape]()
    X = _truth(net, discrete=True)
    agents = [8, 3, 1]
    r = simulate(AD, BD, KD, net, DELTA, np.arange(T.size), _x0(net), method=method,
                 outputs=agents if outputs == "agents" else outputs, dt=1, progress=False)
    if outputs == "agents":
        expected = X[:, agents, :].transpose(1, 2, 0)
    elif outputs == "cluster_means":
        expected = _reduce(net, X, "mean")
    elif outputs == "cluster_spread":
        expected = _reduce(net, X, "max")
    else:
        expected = np.concatenate([_reduce(net, X, "mean"), _reduce(net, X, "max")])
    _compare(r, expected, X)
