"""Discrete-time modal stability and asymptotic pattern, and the
sparse (operator) route of modal_stability / asymptotic_pattern.

Expected values come from brute force: dense eigenvalues of the full
Kronecker matrix ``I (x) A - delta L (x) BK`` restricted (by an orthonormal
basis) to the disagreement subspace, matrix powers for discrete
trajectories, and the printed numbers of the sampled paper example.
"""

import warnings

import control
import numpy as np
import pytest
import scipy.linalg as sla

from gcons_control.exceptions import HurwitzWarning, ParameterError, ParameterTypeError
from gcons_control.graph.generators import random_equitable_network
from gcons_control.graph.network import ClusteredNetwork
from gcons_control.paper.example import harmonic_oscillator, paper_network
from gcons_control.protocol.closedloop import error_system
from gcons_control.protocol.modal import modal_stability
from gcons_control.protocol.pattern import asymptotic_pattern, pattern_vs_coupling
from tests.references import (
    as_dense,
    random_consensusable_network,
    ref_laplacian,
    ref_quotient_laplacian,
)

# the discrete-time matrices here are arbitrary ones (negative or complex
# eigenvalues at more than 1 rad per step, which no sampling of a continuous
# agent gives): the SamplingWarning they draw is right for a user and beside
# the point here (its own tests: tests/protocol/test_seams_sampling.py)
pytestmark = pytest.mark.filterwarnings("ignore::gcons_control.exceptions.SamplingWarning")

OSC_A, OSC_B = (np.asarray(M, dtype=float) for M in harmonic_oscillator())


def care_gain(A, B):
    """Continuous Riccati gain K = B^T P with Q = I, R = 1 (eq. (16))."""
    P = sla.solve_continuous_are(A, B, np.eye(A.shape[0]), np.eye(B.shape[1]))
    return B.T @ P


def sampled(h):
    """ZOH sample of the harmonic oscillator and its DARE gain
    K = (R + B'PB)^-1 B'PA (Q = I, R = 1), computed here directly."""
    sysd = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), h)
    Ad, Bd = np.asarray(sysd.A), np.asarray(sysd.B)
    P = control.dare(Ad, Bd, np.eye(2), np.eye(1))[0]
    Kd = np.linalg.solve(np.eye(1) + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    return sysd, Ad, Bd, Kd


def disagreement_matrix(W, clusters, A, BK, delta):
    """The error system by hand: the full closed-loop matrix restricted to
    the quotient by the (invariant) group consensus manifold
    span{1_{C_i}} (x) R^n, via an orthonormal basis of its complement."""
    W = as_dense(W)
    L = ref_laplacian(W)
    n_ag = L.shape[0]
    M = np.kron(np.eye(n_ag), A) - delta * np.kron(L, BK)
    ind = np.zeros((n_ag, len(clusters)))
    for i, c in enumerate(clusters):
        ind[list(c), i] = 1.0
    Qperp = sla.null_space(ind.T)                  # orthonormal, 1_{C_i}-free
    Q = np.kron(Qperp, np.eye(A.shape[0]))
    return Q.T @ M @ Q, M


def net_arrays(net):
    return as_dense(net.adjacency), [list(c) for c in net.cluster_positions]


# ---------------------------------------------------------------------------
# discrete time: brute force on random networks
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(6))
def test_discrete_verdict_and_radius_match_brute_force(seed):
    net, rng = random_consensusable_network(seed)
    n = 2
    A = rng.standard_normal((n, n))
    A *= 1.05 / max(abs(np.linalg.eigvals(A)))          # just unstable
    B = rng.standard_normal((n, 1))
    K = rng.standard_normal((1, n)) * 0.3
    W, clusters = net_arrays(net)
    for delta in (0.05, 0.2, 0.7):
        E, _ = disagreement_matrix(W, clusters, A, B @ K, delta)
        rho = max(abs(np.linalg.eigvals(E)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HurwitzWarning)
            ms = modal_stability(A, B, K, net, delta, dt=0.1)
        assert ms.discrete and ms.dt == 0.1
        assert ms.abscissa == pytest.approx(rho, rel=1e-8)
        assert ms.is_stable == bool(rho < 1)
        # the union of the modes' poles is the spectrum of the error system
        np.testing.assert_allclose(np.sort(abs(ms.all_poles())),
                                   np.sort(abs(np.linalg.eigvals(E))), atol=1e-8)


def test_error_system_carries_dt_and_matches_hand_built():
    net, _ = random_consensusable_network(3)
    sysd, Ad, Bd, Kd = sampled(0.1)
    err = error_system(sysd, None, Kd, net, 0.4)
    assert err.dt == 0.1
    E, _ = disagreement_matrix(*net_arrays(net), Ad, Bd @ Kd, 0.4)
    np.testing.assert_allclose(np.sort(abs(np.linalg.eigvals(err.A))),
                               np.sort(abs(np.linalg.eigvals(E))), atol=1e-10)


@pytest.mark.parametrize("h", [0.05, 0.1, 0.5])
def test_sampled_paper_example(h):
    """Printed numbers: delta = 0.4587 is Schur at every h; 2.5 fails at
    h = 0.5 (radius 1.724) and works at 0.1 and 0.05; the admissible upper
    ends 14.39226, 7.387540, 1.828722."""
    net = paper_network()
    sysd, Ad, Bd, Kd = sampled(h)
    W, clusters = net_arrays(net)
    for delta, expected in ((0.4587, True), (2.5, h < 0.3346)):
        ms = modal_stability(sysd, None, Kd, net, delta)
        E, _ = disagreement_matrix(W, clusters, Ad, Bd @ Kd, delta)
        assert ms.is_stable is expected
        assert ms.abscissa == pytest.approx(max(abs(np.linalg.eigvals(E))), rel=1e-9)
        # the sampled pattern: Theorem 3's three groups at delta = 0.4587
        if expected:
            pat = asymptotic_pattern(sysd, None, Kd, net, delta)
            assert pat.group_consensus and pat.dt == h
    if h == 0.5:
        assert modal_stability(Ad, Bd, Kd, net, 2.5, dt=h).abscissa == \
            pytest.approx(1.724, abs=1e-3)
    upper = {0.05: 14.39226, 0.1: 7.387540, 0.5: 1.828722}[h]
    assert modal_stability(sysd, None, Kd, net, upper * (1 - 1e-5)).is_stable
    assert not modal_stability(sysd, None, Kd, net, upper * (1 + 1e-5)).is_stable


def test_discrete_pattern_matches_matrix_powers():
    """Groups of the sampled paper example from the cluster states
    x-bar(k) = (I (x) A - delta L_G (x) BK)^k x-bar(0) (the motion on the
    invariant manifold, L_G built by hand; A is a rotation, so the lambda
    = 0 part neither grows nor decays): same-group differences vanish,
    different groups stay apart.  At delta = 100 every mode of L_G
    persists (checked by hand), so every cluster is its own group."""
    net = paper_network()
    h = 0.1
    sysd, Ad, Bd, Kd = sampled(h)
    W, clusters = net_arrays(net)
    Lq = ref_quotient_laplacian(W, clusters)
    rng = np.random.default_rng(0)
    for delta in (2.5, 9.0):
        Mq = np.kron(np.eye(len(clusters)), Ad) - delta * np.kron(Lq, Bd @ Kd)
        xbar0 = rng.standard_normal(Mq.shape[0])
        xbar = (np.linalg.matrix_power(Mq, 3000) @ xbar0).reshape(len(clusters), 2)
        same = np.linalg.norm(xbar[:, None] - xbar[None], axis=2) < 1e-8
        expected = {tuple(int(j) for j in np.flatnonzero(row)) for row in same}
        pat = asymptotic_pattern(sysd, None, Kd, net, delta)
        assert set(pat.groups) == expected == {(0, 1, 3), (2,), (4,)}, delta
    lam_q = np.linalg.eigvals(Lq)
    assert all(max(abs(np.linalg.eigvals(Ad - 100.0 * lam * Bd @ Kd))) > 1 - 1e-12
               for lam in lam_q)
    pat = asymptotic_pattern(sysd, None, Kd, net, 100.0)
    assert pat.groups == tuple((i,) for i in range(len(clusters)))
    assert not pat.group_consensus


def test_discrete_final_states_are_pi_times_a_power():
    """Theorem 3 in discrete time: x(k) - (Pi (x) A^k) x(0) -> 0 relative
    to the state, Pi the spectral projector of L at 0 (brute force)."""
    net = paper_network()
    sysd, Ad, Bd, Kd = sampled(0.1)
    W, clusters = net_arrays(net)
    L = ref_laplacian(W)
    w, V = np.linalg.eig(L)
    Vi = np.linalg.inv(V)
    zero = np.argsort(abs(w))[:net.spanning_forest_size()]
    Pi = (V[:, zero] @ Vi[zero]).real
    _, M = disagreement_matrix(W, clusters, Ad, Bd @ Kd, 0.4587)
    x0 = np.random.default_rng(1).standard_normal(M.shape[0])
    k = 8000
    xk = np.linalg.matrix_power(M, k) @ x0
    pred = np.kron(Pi, np.linalg.matrix_power(Ad, k)) @ x0
    assert np.linalg.norm(xk - pred) < 1e-6 * np.linalg.norm(pred)
    pat = asymptotic_pattern(sysd, None, Kd, net, 0.4587)
    assert pat.groups == net.final_state_groups()


def test_dt_disagreement_and_bad_dt():
    sysd, Ad, Bd, Kd = sampled(0.1)
    net = paper_network()
    with pytest.raises(ParameterError, match="dt"):
        modal_stability(sysd, None, Kd, net, 1.0, dt=0.2)
    with pytest.raises(ParameterError, match="dt"):
        modal_stability(Ad, Bd, Kd, net, 1.0, dt=-1)
    with pytest.raises(ParameterError, match="dt"):
        asymptotic_pattern(sysd, None, Kd, net, 1.0, dt=0.5)
    with pytest.raises(ParameterError, match="B must be None"):
        pattern_vs_coupling(sysd, Bd, Kd, net, [1.0])
    # dt=True: discrete with unspecified period (rates per step)
    ms = modal_stability(Ad, Bd, Kd, net, 1.0, dt=True)
    assert ms.discrete and ms.to_dict()["dt"] is True
    assert "radius" in str(ms) and "Schur" in str(ms)


def test_discrete_pattern_sweep_and_rates():
    net = paper_network()
    sysd, Ad, Bd, Kd = sampled(0.5)
    deltas = [0.3, 1.0, 1.8, 1.9, 2.5]
    sw = pattern_vs_coupling(sysd, None, Kd, net, deltas, progress=False)
    W, clusters = net_arrays(net)
    for d, gc_flag, rate in zip(deltas, sw.group_consensus, sw.group_consensus_rate):
        E, _ = disagreement_matrix(W, clusters, Ad, Bd @ Kd, d)
        rho = max(abs(np.linalg.eigvals(E)))
        assert bool(gc_flag) == bool(rho < 1)
        assert rate == pytest.approx(-np.log(rho) / 0.5, rel=1e-8)
    with pytest.raises(ParameterTypeError, match="progress"):
        pattern_vs_coupling(sysd, None, Kd, net, deltas, progress="yes")


# ---------------------------------------------------------------------------
# the sparse (operator) route against the dense route
# ---------------------------------------------------------------------------

NETS = [(6, 8, 0), (5, 12, 1), (10, 6, 2), (4, 20, 3)]


@pytest.mark.parametrize("shape", NETS)
def test_sparse_route_matches_dense_continuous(shape):
    nc, size, seed = shape
    net = random_equitable_network(nc, size, seed=seed)
    K = care_gain(OSC_A, OSC_B)
    W, clusters = net_arrays(net)
    for delta in (0.02, 0.3, 2.5):
        E, _ = disagreement_matrix(W, clusters, OSC_A, OSC_B @ K, delta)
        brute = np.linalg.eigvals(E).real.max()
        sp_ = modal_stability(OSC_A, OSC_B, K, net, delta, method="sparse",
                              progress=False)
        de = modal_stability(OSC_A, OSC_B, K, net, delta, method="dense")
        assert sp_.method == "sparse" and not sp_.complete
        assert sp_.is_stable == de.is_stable == bool(brute < 0)
        assert sp_.abscissa == pytest.approx(brute, abs=1e-9 * (1 + abs(brute)))


@pytest.mark.parametrize("shape", NETS[:3])
def test_sparse_route_matches_dense_random_gain_and_discrete(shape):
    nc, size, seed = shape
    net = random_equitable_network(nc, size, seed=seed)
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((3, 3))
    B = rng.standard_normal((3, 2))
    K = rng.standard_normal((2, 3))
    W, clusters = net_arrays(net)
    for delta in (0.1, 0.8):
        E, _ = disagreement_matrix(W, clusters, A, B @ K, delta)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HurwitzWarning)
            sp_ = modal_stability(A, B, K, net, delta, method="sparse", progress=False)
            spd = modal_stability(A, B, K, net, delta, method="sparse", dt=1.0,
                                  progress=False)
        ev = np.linalg.eigvals(E)
        assert sp_.abscissa == pytest.approx(ev.real.max(), abs=1e-8)
        assert sp_.is_stable == bool(ev.real.max() < 0)
        assert spd.abscissa == pytest.approx(abs(ev).max(), rel=1e-8)
        assert spd.is_stable == bool(abs(ev).max() < 1)


def test_sparse_laplacian_modes_match_dense():
    net = random_equitable_network(6, 10, seed=5)
    K = care_gain(OSC_A, OSC_B)
    for delta in (0.05, 1.0):
        a = modal_stability(OSC_A, OSC_B, K, net, delta, modes="laplacian",
                            method="sparse", progress=False)
        b = modal_stability(OSC_A, OSC_B, K, net, delta, modes="laplacian",
                            method="dense")
        assert a.is_stable == b.is_stable
        assert a.abscissa == pytest.approx(b.abscissa, abs=1e-9)
        assert a.n_zero == b.n_zero == net.spanning_forest_size()


def test_sparse_route_not_group_consensusable_keeps_mode_a():
    """f > f_G (a cluster without spanning tree): L-hat has a zero
    eigenvalue, its mode is A itself (not Hurwitz)."""
    net = random_equitable_network(4, 6, seed=2, ensure_cluster_spanning_trees=False,
                                   intra_degree=0)
    assert net.zero_eigenvalue_count(which="reduced") > 0
    K = care_gain(OSC_A, OSC_B)
    a = modal_stability(OSC_A, OSC_B, K, net, 1.0, method="sparse", progress=False)
    b = modal_stability(OSC_A, OSC_B, K, net, 1.0, method="dense")
    assert not a.is_stable and not b.is_stable
    assert a.abscissa == pytest.approx(b.abscissa, abs=1e-9)
    assert 0 in a.eigenvalues


@pytest.mark.parametrize("c", [1e-3, 1e3])
def test_sparse_route_scale_invariance(c):
    """(c W, delta / c): the same modes delta*lambda, the same verdicts."""
    net = random_equitable_network(6, 10, seed=7)
    K = care_gain(OSC_A, OSC_B)
    W, clusters = net_arrays(net)
    net_c = ClusteredNetwork(c * W, clusters, convention="in")
    for delta in (0.05, 0.5, 3.0):
        a = modal_stability(OSC_A, OSC_B, K, net, delta, method="sparse", progress=False)
        b = modal_stability(OSC_A, OSC_B, K, net_c, delta / c, method="sparse",
                            progress=False)
        assert a.is_stable == b.is_stable
        assert b.abscissa == pytest.approx(a.abscissa, rel=1e-8)
        sysd, Ad, Bd, Kd = sampled(0.5)
        a = modal_stability(sysd, None, Kd, net, delta, method="sparse", progress=False)
        b = modal_stability(sysd, None, Kd, net_c, delta / c, method="sparse",
                            progress=False)
        assert a.is_stable == b.is_stable
        assert b.abscissa == pytest.approx(a.abscissa, rel=1e-8)


@pytest.mark.parametrize("dt", [0, 0.5])
def test_pattern_sparse_route_same_groups(dt):
    net = random_equitable_network(8, 10, seed=4, n_roots=2)
    if dt:
        sysd, A, B, K = sampled(dt)
    else:
        A, B, K = OSC_A, OSC_B, care_gain(OSC_A, OSC_B)
    deltas = [0.05, 0.4, 1.5, 4.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s1 = pattern_vs_coupling(A, B, K, net, deltas, dt=dt, method="sparse",
                                 progress=False)
        s2 = pattern_vs_coupling(A, B, K, net, deltas, dt=dt, method="dense",
                                 progress=False)
    assert s1.groups == s2.groups
    np.testing.assert_array_equal(s1.group_consensus, s2.group_consensus)
    np.testing.assert_allclose(s1.group_consensus_rate, s2.group_consensus_rate,
                               rtol=1e-7)
    W, clusters = net_arrays(net)
    for d, flag in zip(deltas, s1.group_consensus):
        E, _ = disagreement_matrix(W, clusters, A, B @ K, d)
        ev = np.linalg.eigvals(E)
        assert bool(flag) == (bool(abs(ev).max() < 1) if dt else bool(ev.real.max() < 0))
    p = asymptotic_pattern(A, B, K, net, 0.4, dt=dt, method="sparse")
    assert p.groups == s2.groups[1]


@pytest.mark.parametrize("dt", [0, 0.1])
def test_pattern_sparse_route_scale_invariance(dt):
    net = random_equitable_network(6, 10, seed=9, n_roots=2)
    W, clusters = net_arrays(net)
    if dt:
        _, A, B, K = sampled(dt)
    else:
        A, B, K = OSC_A, OSC_B, care_gain(OSC_A, OSC_B)
    deltas = np.array([0.03, 0.3, 3.0, 30.0])
    ref = pattern_vs_coupling(A, B, K, net, deltas, dt=dt, method="sparse",
                              progress=False)
    for c in (1e-4, 1e4):
        sc = pattern_vs_coupling(A, B, K, ClusteredNetwork(c * W, clusters, convention="in"), deltas / c,
                                 dt=dt, method="sparse", progress=False)
        assert sc.groups == ref.groups
        np.testing.assert_array_equal(sc.group_consensus, ref.group_consensus)
        np.testing.assert_allclose(sc.group_consensus_rate, ref.group_consensus_rate,
                                   rtol=1e-7)


def test_sparse_laplacian_modes_without_cluster_spanning_trees():
    """f - f_G = 5 zero eigenvalues of L-hat are left out of the laplacian
    modes by their count (f = 6), on the sparse route too."""
    net = random_equitable_network(5, 6, seed=0, ensure_cluster_spanning_trees=False,
                                   intra_degree=0, inter_degree=1)
    assert net.zero_eigenvalue_count(which="reduced") == 5
    K = care_gain(OSC_A, OSC_B)
    L = ref_laplacian(as_dense(net.adjacency))
    M = np.kron(np.eye(L.shape[0]), OSC_A) - 0.3 * np.kron(L, OSC_B @ K)
    ev = np.linalg.eigvals(M)
    # brute force: drop the f copies of sigma(A) = {+-i} (the 2f poles nearest +-i)
    rest = ev[np.argsort(np.minimum(abs(ev - 1j), abs(ev + 1j)))[2 * 6:]]
    a = modal_stability(OSC_A, OSC_B, K, net, 0.3, modes="laplacian", method="sparse",
                        progress=False)
    assert a.n_zero == 6
    assert a.abscissa == pytest.approx(rest.real.max(), abs=1e-8)


def test_predicted_trajectory_discrete_matches_matrix_powers():
    """predicted_trajectory(dt=h): (Pi (x) A^k) x(0), Pi the spectral
    projector of L at 0 by brute force; and the closed loop M^k x(0)
    approaches it at delta = 0.4587 (Schur at h = 0.1)."""
    from gcons_control.protocol.simulation import predicted_trajectory

    net = paper_network()
    h = 0.1
    sysd, Ad, Bd, Kd = sampled(h)
    W, clusters = net_arrays(net)
    L = ref_laplacian(W)
    w, V = np.linalg.eig(L)
    zero = np.argsort(abs(w))[:net.spanning_forest_size()]
    Pi = (V[:, zero] @ np.linalg.inv(V)[zero]).real
    x0 = np.random.default_rng(3).standard_normal(2 * L.shape[0])
    steps = np.array([0, 1, 7, 500, 8000])
    pred = predicted_trajectory(sysd, net, steps * h, x0)
    for col, k in enumerate(steps):
        ref = np.kron(Pi, np.linalg.matrix_power(Ad, int(k))) @ x0
        np.testing.assert_allclose(pred.states[:, col], ref, atol=1e-9)
    _, M = disagreement_matrix(W, clusters, Ad, Bd @ Kd, 0.4587)
    xk = np.linalg.matrix_power(M, 8000) @ x0
    assert np.linalg.norm(xk - pred.states[:, -1]) < 1e-6 * np.linalg.norm(xk)
