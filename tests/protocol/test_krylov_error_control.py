"""The Krylov integrator's error control is relative to the propagated state.

``simulate(method="krylov")`` accepts a window when its estimated local
error is at most ``rtol * ||w|| * tau / (t_end - t_0)``, ``w`` the state
at the window's start: the accuracy is relative to the state, not to
``||M||``.  So on a stiff network (``||M||`` of order 1e3 - 1e4) and for
``x(0)`` of any size (1e-12 .. 1e12) the error against
``scipy.linalg.expm`` stays at the ``rtol`` level relative to the state.
"""

import control
import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from gcons_control import ClusteredNetwork, random_equitable_network, simulate

A = np.array([[0.05, 1.0], [-1.0, 0.05]])          # unstable agent: growing states
B = np.array([[0.0], [1.0]])
K = control.care(A, B, np.eye(2))[2]


def _stiff_network(heavy):
    net = random_equitable_network(20, 3, seed=3)
    W = net.adjacency
    W = np.asarray(W.toarray() if sp.issparse(W) else W, dtype=float).copy()
    # heavy intra-cluster edges: fast (stiff) intra-cluster modes
    for c in net.cluster_positions:
        c = list(c)
        W[c[1], c[0]] += heavy
        W[c[2], c[1]] += heavy
    return ClusteredNetwork(W, [list(c) for c in net.cluster_positions])


def _reference(net, delta, x0, t):
    W = net.adjacency
    W = np.asarray(W.toarray() if sp.issparse(W) else W, dtype=float)
    L = np.diag(W.sum(axis=1)) - W
    M = np.kron(np.eye(L.shape[0]), A) - delta * np.kron(L, B @ K)
    return np.array([sla.expm(M * s) @ x0 for s in t]), np.linalg.norm(M, 2)


@pytest.mark.parametrize("heavy", [0.0, 300.0])
@pytest.mark.parametrize("size", [1e-12, 1.0, 1e12])
def test_krylov_relative_to_the_state(heavy, size):
    net = _stiff_network(heavy)
    t = np.linspace(0.0, 4.0, 41)
    x0 = size * np.random.default_rng(5).standard_normal(2 * net.n_agents)
    ref, normM = _reference(net, 2.0, x0, t)
    if heavy:
        assert normM > 1e3
    r = simulate(A, B, K, net, 2.0, t, x0, method="krylov", krylov_dim=12, progress=False)
    X = r.states.T
    err = np.linalg.norm(X - ref, axis=1)
    assert err.max() <= 1e-8 * np.linalg.norm(ref, axis=1).max()
