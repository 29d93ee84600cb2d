"""Tests of gcons_control.protocol.pattern: asymptotic group patterns for any delta.

Oracles: long simulations of the full closed loop (4) with
``scipy.linalg.expm`` of ``I (x) A - delta L (x) BK`` (final cluster states
normalised by the state norm, so growing modes do not matter), and
eigenvalues computed here with numpy.
"""

import json
import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import scipy.linalg as sla  # noqa: E402

from gcons_control import ClusteredNetwork, paper_network  # noqa: E402
from gcons_control.exceptions import (  # noqa: E402
    DimensionError,
    HurwitzWarning,
    NotEquitableError,
)
from gcons_control.graph.spectral import lambda_underline, min_re_reduced_eigenvalue  # noqa: E402
from gcons_control.protocol.pattern import (  # noqa: E402
    AsymptoticPattern,
    PatternSweep,
    asymptotic_pattern,
    pattern_vs_coupling,
    quotient_spectral_projector,
)

try:
    from gcons_control.graph.generators import random_equitable_network
except ImportError:  # pragma: no cover
    random_equitable_network = None

from tests.references import quotient_lift, riccati_oscillator  # noqa: E402

A_OSC, B_OSC, K_RIC = riccati_oscillator()


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------

def _lift(alpha, sizes, intra=1.5, rng=None):
    """tests.references.quotient_lift as a network: alpha_ij split over random
    weights of cluster j's nodes (``rng`` default seed 0), intra-cluster path."""
    rng = np.random.default_rng(0) if rng is None else rng
    return ClusteredNetwork(*quotient_lift(alpha, sizes, intra=intra, rng=rng), convention="in")


def _lifted_random(alpha, sizes, seed):
    if random_equitable_network is not None:
        return random_equitable_network(None, list(sizes), quotient=alpha,
                                        weight_range=(1.0, 2.0), seed=seed)
    return _lift(alpha, sizes, rng=np.random.default_rng(seed))


def _dense(M):
    return M.toarray() if hasattr(M, "toarray") else np.asarray(M)


def _closed_loop(A, B, K, net, delta):
    L = _dense(net.laplacian)
    return np.kron(np.eye(L.shape[0]), A) - delta * np.kron(L, B @ K)


def _propagate(M, X0, T):
    """x(T) = expm(M T) x(0) by steps x <- expm(M h) x with ||M h|| <= 1/2.

    (One expm of M T is inaccurate for these stiff non-normal matrices at
    long horizons; stepping a vector keeps errors in decaying directions
    decaying.)"""
    steps = max(1, int(math.ceil(2 * T * np.linalg.norm(M, 1))))
    E = sla.expm(M * (T / steps))
    X = np.array(X0, dtype=float)
    for _ in range(steps):
        X = E @ X
    return X


def _final_distances(A, B, K, net, delta, T, n_x0=3, seed=0):
    """Max over random x(0) of ||xbar_i(T) - xbar_j(T)|| / ||x(T)||, with
    xbar_i the mean state of cluster i (the long-horizon oracle)."""
    rng = np.random.default_rng(seed)
    M = _closed_loop(A, B, K, net, delta)
    XT = _propagate(M, rng.normal(size=(M.shape[0], n_x0)), T)
    n = A.shape[0]
    out = np.zeros((net.n_clusters, net.n_clusters))
    for x in XT.T:
        X = x.reshape(net.n_agents, n)
        cs = np.array([X[list(c)].mean(axis=0) for c in net.cluster_positions])
        D = np.linalg.norm(cs[:, None] - cs[None], axis=2) / np.linalg.norm(x)
        out = np.maximum(out, D)
    return out


def _assert_groups_match_simulation(groups, D, merged_tol=1e-9, distinct_tol=1e-7):
    N = D.shape[0]
    same = np.zeros((N, N), bool)
    for g in groups:
        same[np.ix_(g, g)] = True
    off = ~np.eye(N, dtype=bool)
    merged = D[same & off]
    distinct = D[~same]
    assert merged.size == 0 or merged.max() < merged_tol, (groups, merged.max())
    assert distinct.size == 0 or distinct.min() > distinct_tol, (groups, distinct.min())


def _horizon(M, cap=4000.0):
    """40 time constants of the slowest decaying eigenvalue of M."""
    ev = np.linalg.eigvals(M).real
    dec = ev[ev < -1e-7]
    return min(40.0 / -dec.max(), cap) if dec.size else cap


def _refines(fine, coarse):
    """Every group of `fine` lies inside one group of `coarse`."""
    return all(any(set(g) <= set(c) for c in coarse) for g in fine)


# ---------------------------------------------------------------------------
# the paper's example (Section IV-B)
# ---------------------------------------------------------------------------

def test_paper_example_three_groups_for_every_delta():
    net = paper_network()
    deltas = np.geomspace(1e-3, 1e3, 41)
    sw = pattern_vs_coupling(A_OSC, B_OSC, K_RIC, net, deltas)
    assert isinstance(sw, PatternSweep)
    assert sw.n_groups.tolist() == [3] * 41
    assert all(g == ((0, 1, 3), (2,), (4,)) for g in sw.groups)
    assert sw.group_consensus.all() and sw.theorem3_n_groups == 3
    assert sw.paper_group_bound == pytest.approx(0.4587, abs=5e-5)
    assert sw.paper_pattern_bound == pytest.approx(2.5)
    # independent reason: the only nonzero eigenvalue of L_G is 0.2 (real
    # positive) and A - s BK is Hurwitz for every s > 0
    ev = np.linalg.eigvals(_dense(net.quotient_laplacian))
    assert np.allclose(np.sort(ev.real), [0, 0, 0.2, 0.2, 0.2]) and np.allclose(ev.imag, 0)
    absc = np.linalg.eigvals(A_OSC[None] - (0.2 * deltas)[:, None, None]
                             * (B_OSC @ K_RIC)[None]).real.max(axis=1)
    assert np.all(absc < 0)
    assert np.allclose(sw.slowest_merge_rate, -absc, rtol=1e-9)
    json.dumps(sw.to_dict())
    assert "[0.001, 1000]" in str(sw)


def test_paper_example_merge_rate_at_group_bound():
    net = paper_network()
    delta = 1 / (2 * float(min_re_reduced_eigenvalue(net)))
    assert delta == pytest.approx(0.4587, abs=5e-5)
    pat = asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, delta)
    assert isinstance(pat, AsymptoticPattern)
    assert pat.groups == ((0, 1, 3), (2,), (4,)) and pat.n_groups == 3
    assert pat.matches_theorem3 and pat.group_consensus
    # independent: -max Re eig(A - delta * 0.2 * BK)
    rate = -np.linalg.eigvals(A_OSC - delta * 0.2 * B_OSC @ K_RIC).real.max()
    assert pat.slowest_merge_rate == pytest.approx(rate, rel=1e-10)
    assert pat.slowest_merge_rate == pytest.approx(0.062, abs=5e-4)
    assert pat.merge_rates[0] == pat.slowest_merge_rate
    assert math.isnan(pat.merge_rates[1]) and math.isnan(pat.merge_rates[2])
    assert pat.slowest_merge_eigenvalue == pytest.approx(0.2)
    assert pat.merge_time_constant == pytest.approx(1 / rate)
    # Jordan index 3 of lambda = 0.2: rank (L_G - 0.2 I)^k = 4, 3, 2
    Lq = _dense(net.quotient_laplacian)
    ranks = [np.linalg.matrix_rank(np.linalg.matrix_power(Lq - 0.2 * np.eye(5), k))
             for k in (1, 2, 3)]
    assert ranks == [4, 3, 2] and pat.merge_jordan_index[0] == 3
    # group-consensus rate from the L-hat eigenvalues
    red = np.linalg.eigvals(net.reduced_laplacian)
    gc = min(-np.linalg.eigvals(A_OSC - delta * lam * B_OSC @ K_RIC).real.max()
             for lam in red)
    assert pat.group_consensus_rate == pytest.approx(gc, rel=1e-9)
    json.dumps(pat.to_dict())
    assert "0.062" in str(pat)


def test_paper_example_simulation_slow_merge():
    """Long simulation at delta = 0.4587: C1, C2, C4 merge, on the time scale
    t^2 exp(-0.062 t) of the 3 x 3 Jordan block."""
    net = paper_network()
    delta = 0.4587
    pat = asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, delta)
    M = _closed_loop(A_OSC, B_OSC, K_RIC, net, delta)
    x0 = np.random.default_rng(1).normal(size=M.shape[0])
    E1 = sla.expm(M * 0.05)
    ts = np.arange(0, 700.0001, 0.05)
    X = np.empty((ts.size, M.shape[0]))
    x = x0.copy()
    for k in range(ts.size):
        X[k] = x
        x = E1 @ x
    cs = X.reshape(ts.size, net.n_agents, 2)
    cs = np.stack([cs[:, list(c)].mean(axis=1) for c in net.cluster_positions], axis=1)
    spread = np.linalg.norm(cs[:, [1, 3]] - cs[:, [0]], axis=2).max(axis=1)
    apart = min(np.linalg.norm(cs[-1, i] - cs[-1, j])
                for i, j in ((0, 2), (0, 4), (2, 4)))
    assert spread[-1] < 1e-7 * apart
    # envelope fit log E(t) = c + k log t - r t on [100, 360] (later the
    # spread reaches the round-off floor): r is the merge rate, k <= q - 1
    t0s = np.arange(100.0, 351.0, 10.0)
    env = np.array([spread[(ts >= t0) & (ts < t0 + 10)].max() for t0 in t0s])
    design = np.column_stack([np.ones_like(t0s), np.log(t0s), -t0s])
    c, k, r_est = np.linalg.lstsq(design, np.log(env), rcond=None)[0]
    assert r_est == pytest.approx(pat.slowest_merge_rate, rel=0.03)
    assert -0.5 < k < pat.merge_jordan_index[0] - 1 + 0.5
    # the transient that makes Fig. 4 look like five groups
    assert spread[ts.searchsorted(30.0)] > 0.1 * spread[0]


# ---------------------------------------------------------------------------
# groups kept apart by unstable quotient modes
# ---------------------------------------------------------------------------

def test_deterministic_weak_links_keep_groups_apart():
    # cluster 0 (root) -> 1 weakly, 0 -> 2 strongly, 2 -> 3 weakly
    w, s = 0.05, 1.0
    alpha = np.zeros((4, 4))
    alpha[1, 0] = w
    alpha[2, 0] = s
    alpha[3, 2] = w
    net = _lift(alpha, [2, 3, 2, 2], intra=2.0)
    A, B, K = np.array([[0.2]]), np.array([[1.0]]), np.array([[1.0]])
    assert net.final_state_groups() == ((0, 1, 2, 3),)
    pat = asymptotic_pattern(A, B, K, net, 1.0)
    assert pat.groups == ((0, 2), (1,), (3,))
    assert pat.group_consensus
    assert pat.merge_rates[0] == pytest.approx(s - 0.2)            # a - delta*s
    assert pat.persisting.tolist() == [True, True, False]           # 0, w, s
    assert not pat.matches_theorem3
    T = 60.0
    _assert_groups_match_simulation(pat.groups,
                                    _final_distances(A, B, K, net, 1.0, T))
    # strong coupling: delta * w > a, Theorem 3's single group
    pat10 = asymptotic_pattern(A, B, K, net, 10.0)
    assert pat10.groups == ((0, 1, 2, 3),) and pat10.matches_theorem3
    assert pat10.slowest_merge_rate == pytest.approx(10 * w - 0.2)
    _assert_groups_match_simulation(pat10.groups,
                                    _final_distances(A, B, K, net, 10.0, 150.0))
    sw = pattern_vs_coupling(A, B, K, net, [0.5, 1.0, 3.0, 10.0])
    assert sw.n_groups.tolist() == [3, 3, 3, 1]


def test_random_networks_unstable_agent_against_simulation():
    """Scalar unstable agent a = 0.3, delta = 1: quotient modes with
    Re lambda < a persist.  Random weak/strong quotients, lifted to
    equitable networks; predicted groups vs long simulations."""
    a = 0.3
    A, B, K = np.array([[a]]), np.array([[1.0]]), np.array([[1.0]])
    rng = np.random.default_rng(12345)
    checked = finer = 0
    for _ in range(400):
        if checked == 10:
            break
        N = int(rng.integers(3, 6))
        alpha = np.zeros((N, N))
        mask = (rng.random((N, N)) < 0.45) & ~np.eye(N, dtype=bool)
        weak = rng.random((N, N)) < 0.5
        alpha[mask & weak] = rng.uniform(0.01, 0.04, (mask & weak).sum())
        alpha[mask & ~weak] = rng.uniform(1.0, 2.0, (mask & ~weak).sum())
        sizes = rng.integers(1, 4, size=N)
        sizes[0] = max(sizes[0], 2)
        try:
            net = _lifted_random(alpha, sizes.tolist(), int(rng.integers(2**31)))
        except Exception:
            continue
        ev = np.linalg.eigvals(_dense(net.quotient_laplacian))
        nz = ev[np.abs(ev) > 1e-9]
        # clear separation between persisting and decaying quotient modes
        if np.any((nz.real > 0.06) & (nz.real < a + 0.3)):
            continue
        red = np.linalg.eigvals(net.reduced_laplacian) if net.nonrepresentatives.size \
            else np.zeros(0)
        if red.size and red.real.min() < a + 0.2:
            continue
        pat = asymptotic_pattern(A, B, K, net, 1.0)
        assert pat.group_consensus
        _assert_groups_match_simulation(pat.groups,
                                        _final_distances(A, B, K, net, 1.0, 60.0))
        if net.is_consensusable():
            assert _refines(pat.groups, net.final_state_groups())
            finer += pat.groups != net.final_state_groups()
        checked += 1
    assert checked == 10 and finer >= 3


def test_cycle_quotient_complex_mode_persists_at_small_delta():
    # directed 12-cycle of clusters: Theorem 3 gives one group, but for
    # delta < 0.3705 the mode 1 - exp(i pi / 6) of the oscillator is unstable
    N = 12
    alpha = np.zeros((N, N))
    for i in range(N):
        alpha[(i + 1) % N, i] = 1.0
    net = _lift(alpha, [2] * N, intra=2.0)
    assert net.final_state_groups() == (tuple(range(N)),)
    small = asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, 0.2)
    assert small.group_consensus
    lam = 1 - np.exp(2j * np.pi / N)
    assert np.abs(np.linalg.eigvals(A_OSC - 0.2 * lam * B_OSC @ K_RIC).real.max()) > 0
    assert small.n_groups == N
    _assert_groups_match_simulation(small.groups,
                                    _final_distances(A_OSC, B_OSC, K_RIC, net, 0.2, 150.0))
    big = asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, 1.0)
    assert big.groups == (tuple(range(N)),) and big.matches_theorem3
    T = _horizon(_closed_loop(A_OSC, B_OSC, K_RIC, net, 1.0))
    _assert_groups_match_simulation(big.groups,
                                    _final_distances(A_OSC, B_OSC, K_RIC, net, 1.0, T))


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_random_networks_oscillator_against_simulation(seed):
    rng = np.random.default_rng(seed)
    N = int(rng.integers(3, 6))
    sizes = rng.integers(1, 4, size=N).tolist()
    sizes[0] = max(sizes[0], 2)
    if random_equitable_network is not None:
        net = random_equitable_network(N, sizes, n_roots=int(rng.integers(1, 3)),
                                       spanning="cycle", seed=seed)
    else:  # pragma: no cover
        alpha = rng.uniform(0.5, 2, (N, N)) * (rng.random((N, N)) < 0.4)
        np.fill_diagonal(alpha, 0)
        net = _lift(alpha, sizes)
    pattern_bound = 1 / (2 * float(lambda_underline(net)))
    for delta in (0.3, pattern_bound):
        pat = asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, delta)
        assert pat.group_consensus
        assert _refines(pat.groups, net.final_state_groups())
        if delta >= pattern_bound:
            assert pat.matches_theorem3          # Theorem 3
        T = _horizon(_closed_loop(A_OSC, B_OSC, K_RIC, net, delta))
        _assert_groups_match_simulation(
            pat.groups, _final_distances(A_OSC, B_OSC, K_RIC, net, delta, T))


# ---------------------------------------------------------------------------
# projectors, group-consensus flag, warnings
# ---------------------------------------------------------------------------

def test_quotient_projector_properties():
    net = paper_network()
    Lq = _dense(net.quotient_laplacian)
    for sel, rank in (([0.0], 2), ([0.2], 3), ([0.0, 0.2], 5)):
        P = quotient_spectral_projector(net, sel)
        assert np.allclose(P @ P, P, atol=1e-12)
        assert np.allclose(P @ Lq, Lq @ P, atol=1e-12)
        assert round(np.trace(P).real) == rank
    # diagonalizable random quotient: compare with the eigenvector formula
    rng = np.random.default_rng(3)
    alpha = rng.uniform(0.5, 2, (5, 5)) * (rng.random((5, 5)) < 0.6)
    np.fill_diagonal(alpha, 0)
    net = _lift(alpha, [2] * 5)
    Lq = _dense(net.quotient_laplacian)
    w, V = np.linalg.eig(Lq)
    k = int(np.argmax(np.abs(w)))
    P_ev = np.outer(V[:, k], np.linalg.inv(V)[k])
    P = quotient_spectral_projector(net, [w[k]])
    if abs(w[k].imag) > 1e-9:
        assert np.iscomplexobj(P)
    assert np.allclose(P, P_ev, atol=1e-9)


def test_group_consensus_fails_at_small_delta():
    net = paper_network()
    A, B, K = np.array([[0.5]]), np.array([[1.0]]), np.array([[1.0]])
    pat = asymptotic_pattern(A, B, K, net, 0.2)     # 0.5 - 0.2*lambda > 0
    assert not pat.group_consensus and pat.group_consensus_rate < 0
    red = np.linalg.eigvals(net.reduced_laplacian).real
    assert pat.group_consensus_rate == pytest.approx(-(0.5 - 0.2 * red.min()))
    # every quotient mode persists: all five clusters apart
    assert pat.n_groups == 5 and pat.persisting.all()
    assert math.isnan(pat.slowest_merge_rate)
    assert math.isnan(pat.merge_time_constant)
    assert "NO" in str(pat)


def test_hurwitz_agent_warns_and_merges_everything():
    A = np.array([[-1.0]])
    with pytest.warns(HurwitzWarning):
        pat = asymptotic_pattern(A, [[1.0]], [[1.0]], paper_network(), 1.0)
    assert pat.groups == ((0, 1, 2, 3, 4),)
    assert pat.slowest_merge_rate == pytest.approx(1.0)   # the zero mode: A


def test_pattern_sweep_matches_pointwise_and_plots():
    import matplotlib.pyplot as plt

    A, B, K = np.array([[0.2]]), np.array([[1.0]]), np.array([[1.0]])
    alpha = np.zeros((4, 4))
    alpha[1, 0], alpha[2, 0], alpha[3, 2] = 0.05, 1.0, 0.05
    net = _lift(alpha, [2, 3, 2, 2], intra=2.0)
    deltas = np.array([5.0, 0.3, 1.0, 20.0])
    sw = pattern_vs_coupling(A, B, K, net, deltas)
    assert sw.deltas.tolist() == deltas.tolist() and len(sw) == 4
    for k, d in enumerate(deltas):
        p = asymptotic_pattern(A, B, K, net, d)
        assert sw.groups[k] == p.groups and sw.n_groups[k] == p.n_groups
        assert sw.group_consensus[k] == p.group_consensus
        np.testing.assert_equal(sw.slowest_merge_rate[k], p.slowest_merge_rate)
    out = sw.plot()
    assert out.axes.shape == (2, 1)
    order = np.argsort(deltas)
    assert out.artists["n_groups"].get_ydata().tolist() == sw.n_groups[order].tolist()
    assert out.artists["n_groups"].get_xdata().tolist() == deltas[order].tolist()
    assert len(out.artists["bounds"]) == 4
    plt.close(out.figure)


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------

def test_validation():
    net = paper_network()
    with pytest.raises(DimensionError, match="B"):
        asymptotic_pattern(A_OSC, np.ones((3, 1)), K_RIC, net, 1.0)
    with pytest.raises(DimensionError, match="K"):
        pattern_vs_coupling(A_OSC, B_OSC, np.ones((2, 2)), net, [1.0])
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="delta"):
            asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, bad)
    with pytest.raises(TypeError):
        asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, True)
    with pytest.raises(ValueError, match="deltas"):
        pattern_vs_coupling(A_OSC, B_OSC, K_RIC, net, [1.0, -2.0])
    with pytest.raises(ValueError):
        pattern_vs_coupling(A_OSC, B_OSC, K_RIC, net, [])
    with pytest.raises(ValueError):
        asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, 1.0, group_tol=-1)
    W = np.zeros((4, 4))
    W[1, 0] = W[3, 2] = 1.0
    W[2, 0] = 1.0
    with pytest.raises(NotEquitableError):
        asymptotic_pattern(A_OSC, B_OSC, K_RIC, ClusteredNetwork(W, [[0, 1], [2, 3]]), 1.0)
    A = A_OSC.copy()
    asymptotic_pattern(A, B_OSC, K_RIC, net, 1.0)
    assert np.array_equal(A, A_OSC)


# ---------------------------------------------------------------------------
# keywords, scale invariance, defective L_G at every scale (issues 9, 10)
# ---------------------------------------------------------------------------

def test_tolerance_keywords():
    net = paper_network()
    with pytest.raises(TypeError, match="zero_tol"):
        asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, 1.0, zero_tol=1e-8)
    pat = asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, 1.0, eig_tol=1e-7, group_tol=1e-6)
    d = pat.to_dict()
    assert d["eig_tol"] == 1e-7 and d["group_tol"] == 1e-6 and d["tol"] == 100 * np.finfo(float).eps
    assert "zero_tol" not in d
    with pytest.raises(ValueError, match="eig_tol"):
        quotient_spectral_projector(net, [0.0], eig_tol=-1.0)


@pytest.mark.parametrize("c", [1e-8, 1.0, 1e8])
def test_paper_jordan_block_and_merge_rate_at_every_scale(c):
    """The paper's L_G: 0 twice, a 3 x 3 Jordan block at 0.2 (scaled by c).
    At delta = 0.4587 / c the three groups merge through lambda = 0.2 c at
    the rate of A - 0.4587 * 0.2 BK, with Jordan index 3 -- whatever c."""
    W = np.asarray(paper_network().adjacency)
    net = ClusteredNetwork(c * W, [list(x) for x in paper_network().cluster_positions], convention="in")
    pat = asymptotic_pattern(A_OSC, B_OSC, K_RIC, net, 0.4587 / c)
    assert pat.groups == ((0, 1, 3), (2,), (4,))
    np.testing.assert_array_equal(pat.multiplicities, [2, 3])
    M = A_OSC - 0.4587 * 0.2 * B_OSC @ K_RIC
    rate = -np.max(np.linalg.eigvals(M).real)
    assert pat.slowest_merge_rate == pytest.approx(rate, rel=1e-4)
    assert pat.merge_jordan_index[0] == 3
    P = quotient_spectral_projector(net, [0.0])
    np.testing.assert_allclose(P, quotient_spectral_projector(paper_network(), [0.0]),
                               atol=1e-6)
    # Theorem 3's weights (rows of Pi at the representatives), held here
    np.testing.assert_allclose(P[4], [0.25, 0, 0.5, 0.25, 0], atol=1e-6)


def test_sweep_reuses_one_quotient_decomposition(monkeypatch):
    """pattern_vs_coupling: one Schur form of L_G for every delta, kept per
    network for later calls; the sparse route never forms L-hat densely."""
    import gcons_control.protocol.pattern as pattern_mod
    from gcons_control.graph.generators import random_equitable_network

    calls = []
    orig = pattern_mod._QuotientModes.__init__

    def counting(self, *a, **k):
        calls.append(1)
        orig(self, *a, **k)

    monkeypatch.setattr(pattern_mod._QuotientModes, "__init__", counting)
    net = random_equitable_network(8, 10, seed=3, n_roots=2)
    A = np.array([[0.0, 1.0], [-1.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    K = B.T @ sla.solve_continuous_are(A, B, np.eye(2), np.eye(1))
    sw = pattern_mod.pattern_vs_coupling(A, B, K, net, np.geomspace(0.01, 10, 7),
                                         method="sparse", progress=False)
    pattern_mod.asymptotic_pattern(A, B, K, net, 0.3, method="sparse")
    assert len(calls) == 1 and len(sw) == 7

    def no_dense(*a, **k):
        raise AssertionError("dense L-hat formed")

    monkeypatch.setattr(pattern_mod, "eigenvalues", no_dense)
    pattern_mod.asymptotic_pattern(A, B, K, net, 0.3, method="sparse")


def test_group_consensus_undecided_only_while_no_mode_is_certainly_unstable():
    """Scalar agent x' = x + u on the paper network: mode lambda of L-hat is
    1 - delta lambda.  At delta = 0.5 the smallest lambda (1.0901) gives +0.455:
    certainly unstable, so no consensus and nothing undecided, although the
    lambda = 2 mode sits on the axis.  At delta = 1 / min lambda only the
    boundary mode is left: undecided, with a PrecisionWarning."""
    import warnings

    from gcons_control.exceptions import PrecisionWarning
    from tests.references import PAPER_CLUSTERS, paper_adjacency, ref_reduced_laplacian

    lam = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    assert np.isclose(np.min(lam.real), 1.0901, atol=1e-4) and np.any(np.isclose(lam, 2.0))
    net = paper_network()
    with warnings.catch_warnings():
        warnings.simplefilter("error", PrecisionWarning)
        p = asymptotic_pattern([[1.0]], [[1.0]], [[1.0]], net, 0.5)
    assert p.group_consensus is False and p.group_consensus_uncertain is False
    with pytest.warns(PrecisionWarning, match="group_consensus_uncertain"):
        p = asymptotic_pattern([[1.0]], [[1.0]], [[1.0]], net, 1.0 / np.min(lam.real))
    assert p.group_consensus is False and p.group_consensus_uncertain is True
