"""Regression tests of the numerics at every scale: seven cases.

Setup: ``net = paper_network()``, the harmonic oscillators
with the Riccati gain (Q = I), ``W = adjacency``, ``C = clusters``.  Every
expected value is a hand computation or the paper's printed number held
here: for the oscillator and a real eigenvalue ``lambda > 0`` the mode
``A - delta lambda BK`` has the characteristic polynomial
``s^2 + delta lambda k2 s + (1 + delta lambda k1)`` (``K = [k1, k2]``).

1. ``asymptotic_pattern`` scale invariant (``1e-5 W`` at ``delta = 1e5``);
2. ``admissible_coupling`` on ``1e-9 W`` not empty;
3. eigenvalues ``3e-3`` and ``2e8`` in one network: none turned into a zero;
4. Assumption 1 per pair: a heavy edge elsewhere cannot mask a violation;
5. Krylov error control relative to the propagated vector;
6. every delta in ``[1e-10, 1e10]`` stable on the paper example;
7. ``consensus_gain`` needs ``Q > 0``.

The property tests of the same rules over random draws are in
``tests/graph/test_graph_scale_invariance.py`` and
``tests/protocol/test_protocol_scale_invariance.py``.
"""

import math
import warnings

import numpy as np
import pytest
import scipy.linalg
from scipy.linalg import expm

import gcons_control as gc
from gcons_control import ClusteredNetwork, coarsest_equitable_refinement
from gcons_control.exceptions import NotEquitableError, ParameterError
from gcons_control.graph import spectral
from tests.references import (
    PAPER_CLUSTERS,
    paper_adjacency,
    ref_forest_size,
    ref_laplacian,
    ref_reduced_laplacian,
    riccati_oscillator,
)

A, B, K = riccati_oscillator()
K1, K2 = K.ravel()
#: sigma(L-hat) of the paper, by hand: 1.6 -+ sqrt(0.26), 1.2 (twice), 2
LHAT = np.array([1.6 - np.sqrt(0.26), 1.2, 1.2, 2.0, 1.6 + np.sqrt(0.26)])
#: Fig. 3 / Theorem 3: C1, C2, C4 share a state; C3 and C5 apart
PAPER_GROUPS = ((0, 1, 3), (2,), (4,))


def mode_abscissa(delta, lam):
    """max Re of the roots of s^2 + d l k2 s + (1 + d l k1)."""
    return float(np.max(np.roots([1.0, delta * lam * K2, 1.0 + delta * lam * K1]).real))


def scaled(c):
    return gc.ClusteredNetwork(c * paper_adjacency(), PAPER_CLUSTERS, convention="in")


# ---------------------------------------------------------------------------
# item 1: asymptotic_pattern is scale invariant
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("c", [1e-12, 1e-5, 1.0, 1e5, 1e12])
def test_item1_asymptotic_pattern_scaled_weights(c):
    pat = gc.asymptotic_pattern(A, B, K, scaled(c), 1.0 / c)
    assert pat.groups == PAPER_GROUPS
    assert pat.group_consensus
    # the quotient's zero eigenvalue (twice, Lemma 1) and the 3 x 3 Jordan
    # block at 0.2 c are one cluster each, at every scale
    np.testing.assert_allclose(pat.quotient_eigenvalues, [0.0, 0.2 * c], rtol=1e-5, atol=0)
    np.testing.assert_array_equal(pat.multiplicities, [2, 3])


def test_item1_the_issue_case():
    W = paper_adjacency()
    net = gc.ClusteredNetwork(1e-5 * W, PAPER_CLUSTERS, convention="in")
    assert gc.asymptotic_pattern(A, B, K, net, 1e5).groups == PAPER_GROUPS
    assert gc.asymptotic_pattern(A, B, K, gc.paper_network(), 1.0).groups == PAPER_GROUPS


# ---------------------------------------------------------------------------
# item 2: admissible_coupling on tiny weights
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("c", [1e-9, 1.0, 1e9])
def test_item2_admissible_coupling_scaled_weights(c):
    res = gc.admissible_coupling(A, B, K, scaled(c))
    assert res.group.set.intervals == ((0.0, np.inf),)
    assert res.pattern.set.intervals == ((0.0, np.inf),)
    # bounds (17) and (23): 1 / (2 min Re lambda(L-hat)), 1 / (2 * 0.2)
    assert res.paper_bound == pytest.approx(1 / (2 * c * LHAT[0]), rel=1e-10)
    assert res.pattern.paper_bound == pytest.approx(1 / (2 * c * 0.2), rel=1e-10)
    assert 1e9 / c in res and 1e-9 / c in res
    # one mode per distinct eigenvalue of L-hat, 1.2 with multiplicity 2
    modes = sorted((m.eigenvalue.real, m.multiplicity) for m in res.group.modes)
    np.testing.assert_allclose([m[0] for m in modes], c * np.unique(LHAT.round(12)),
                               rtol=1e-9)
    assert [m[1] for m in modes] == [1, 2, 1, 1]


def test_item2_the_issue_case():
    net = gc.ClusteredNetwork(1e-9 * paper_adjacency(), PAPER_CLUSTERS, convention="in")
    res = gc.admissible_coupling(A, B, K, net)
    assert not res.group.is_empty and str(res.group.set) == "(0, inf)"
    assert res.paper_bound == pytest.approx(4.587e8, rel=1e-3)
    assert gc.modal_stability(A, B, K, net, 1e9).is_stable


def case3():
    W = np.zeros((4, 4))
    W[0, 1] = W[1, 0] = 1e8
    W[2, 3] = W[3, 2] = W[2, 0] = W[3, 1] = 1e-3
    return W, [[0, 1], [2, 3]]


def case4():
    W = np.zeros((6, 6))
    W[2, 0] = .01
    W[3, 0] = .02
    W[2, 1] = W[3, 1] = .01
    W[4, 5] = W[5, 4] = 1e8
    W[4, 0] = W[5, 0] = 1
    return W, [[0], [1], [2, 3], [4, 5]]


# ---------------------------------------------------------------------------
# item 3: eigenvalues 3e-3 and 2e8 in one network
# ---------------------------------------------------------------------------

def four_node_network():
    W, C = case3()
    return gc.ClusteredNetwork(W, C, convention="in"), W


def test_item3_reference_spectrum_by_hand():
    _, W = four_node_network()
    lhat = np.sort(np.linalg.eigvals(ref_reduced_laplacian(W, [[0, 1], [2, 3]])).real)
    np.testing.assert_allclose(lhat, [3e-3, 2e8], rtol=1e-6)


def test_item3_coupling_bounds():
    net, _ = four_node_network()
    b = gc.coupling_bounds(net)
    # L-hat = {3e-3, 2e8}; L_G = [[0, 0], [-1e-3, 1e-3]] -> lambda_underline 1e-3
    assert b.min_re_reduced == pytest.approx(3e-3, rel=1e-6)
    assert b.group == pytest.approx(1 / 6e-3, rel=1e-6)
    assert b.lambda_underline == pytest.approx(1e-3, rel=1e-9)
    assert b.pattern == pytest.approx(500.0, rel=1e-9)


def test_item3_modal_stability():
    net, _ = four_node_network()
    ms = gc.modal_stability(A, B, K, net, 1.0)
    # the slow mode lambda = 3e-3 decides: Re = -3e-3 k2 / 2
    assert ms.is_stable
    assert ms.abscissa == pytest.approx(mode_abscissa(1.0, 3e-3), rel=1e-6)
    assert ms.abscissa == pytest.approx(-2.028e-3, rel=1e-3)
    lap = gc.modal_stability(A, B, K, net, 1.0, modes="laplacian")
    assert lap.is_stable and lap.n_zero == 1
    assert lap.abscissa == pytest.approx(mode_abscissa(1.0, 1e-3), rel=1e-6)
    res = gc.admissible_coupling(A, B, K, net)
    assert res.group.set.intervals == ((0.0, np.inf),)
    assert res.paper_bound == pytest.approx(1 / 6e-3, rel=1e-6)


class TestCase3:
    # L-hat (representatives 0 and 2): rows 1 and 3,
    # [[1e8 - (-1e8), 0], [-1e-3 - 0, 2e-3 - (-1e-3)]] = [[2e8, 0], [-1e-3, 3e-3]]:
    # eigenvalues exactly 2e8 and 3e-3.  L_G = [[0, 0], [-1e-3, 1e-3]].

    @pytest.mark.parametrize("c", [1e-12, 1.0, 1e12])
    def test_zero_counts(self, c):
        W, C = case3()
        net = ClusteredNetwork(c * W, C, convention="in")
        assert ref_forest_size(W) == 1
        assert net.spanning_forest_size() == net.zero_eigenvalue_count() == 1
        assert net.zero_eigenvalue_count(which="quotient") == 1
        assert net.zero_eigenvalue_count(which="reduced") == 0
        with warnings.catch_warnings():
            warnings.simplefilter("error")          # the cross-check agrees
            assert net.zero_eigenvalue_count(method="algebraic") == 1
            assert net.zero_eigenvalue_count(which="reduced", method="algebraic") == 0
        assert net.is_consensusable()

    @pytest.mark.parametrize("c", [1e-12, 1.0, 1e12])
    def test_spectra(self, c):
        W, C = case3()
        net = ClusteredNetwork(c * W, C, convention="in")
        np.testing.assert_allclose(spectral.eigenvalues(net, "reduced").real,
                                   [3e-3 * c, 2e8 * c], rtol=1e-12)
        np.testing.assert_array_equal(spectral.eigenvalues(net, "reduced").imag, 0)
        assert spectral.min_re_reduced_eigenvalue(net) == pytest.approx(3e-3 * c, rel=1e-12)
        assert spectral.lambda_underline(net) == pytest.approx(1e-3 * c, rel=1e-12)
        np.testing.assert_allclose(spectral.eigenvalues(net, "quotient").real, [0, 1e-3 * c],
                                   rtol=1e-12, atol=0)
        # sigma(L) = sigma(L_G) u sigma(L-hat) and the exact zero
        ev = spectral.eigenvalues(net)
        assert ev[0] == 0
        np.testing.assert_allclose(ev[1:].real, np.array([1e-3, 3e-3, 2e8]) * c, rtol=1e-12)
        # the bound (17): 1 / (2 * 3e-3)
        assert 1 / (2 * spectral.min_re_reduced_eigenvalue(net)) == pytest.approx(
            1 / (6e-3 * c), rel=1e-12)


# ---------------------------------------------------------------------------
# item 4: Assumption 1 per pair of clusters
# ---------------------------------------------------------------------------

class TestCase4:
    # C2 = {2, 3} hears .01 (node 2) and .02 (node 3) from C0 = {0}.

    def test_not_equitable_despite_the_heavy_edge(self):
        W, C = case4()
        net = ClusteredNetwork(W, C)
        assert not net.is_equitable()
        with pytest.raises(NotEquitableError) as info:
            net.check_equitable()
        (v,) = info.value.violations
        assert (v["i"], v["j"]) == (2, 0)
        np.testing.assert_allclose(v["in_weights"], [.01, .02])
        assert v["scale"] == pytest.approx(.02) and info.value.tol == 1e-9
        # no Theorem 3 prediction on a non-equitable clustering
        with pytest.raises(NotEquitableError):
            net.final_state_matrix()
        with pytest.raises(NotEquitableError):
            net.final_state_groups()

    def test_refinement_and_the_consensus_expm_reaches(self):
        W, C = case4()
        refined = coarsest_equitable_refinement(W, C)
        assert refined == ((0,), (1,), (2,), (3,), (4, 5))
        net = ClusteredNetwork(W, refined, allow_trivial=True, convention="in")
        assert net.is_equitable() and net.is_consensusable()
        Pi = net.final_state_matrix()
        # by hand: x2 -> (.01 x0 + .01 x1) / .02, x3 -> (.02 x0 + .01 x1) / .03,
        # x4, x5 -> x0 (they hear only node 0 from outside)
        np.testing.assert_allclose(Pi[2, :2], [.5, .5], rtol=1e-12)
        np.testing.assert_allclose(Pi[3, :2], [2 / 3, 1 / 3], rtol=1e-12)
        np.testing.assert_allclose(Pi[4:, 0], [1, 1], rtol=1e-12)
        # and that is what the dynamics do: the slowest rate is deg(2) = .02
        E = expm(-ref_laplacian(W) * 4000.0)
        np.testing.assert_allclose(E, Pi, atol=1e-9)
        assert abs(E[2, 0] - E[3, 0]) > 0.1        # nodes 2 and 3 do not agree
        assert net.final_state_groups() == ((0, 4), (1,), (2,), (3,))


# ---------------------------------------------------------------------------
# item 5: Krylov error control relative to the propagated vector
# ---------------------------------------------------------------------------

def _closed_loop_matrix(A_, B_, K_, net, delta):
    L = net.laplacian
    L = L.toarray() if hasattr(L, "toarray") else np.asarray(L)
    return np.kron(np.eye(L.shape[0]), A_) - delta * np.kron(L, B_ @ K_)


def test_item5_the_issue_case():
    net = gc.paper_network()
    x0 = 1e12 * gc.random_initial_state(net, 2, seed=0)
    t = np.linspace(0, 10, 101)
    r = gc.simulate(A, B, K, net, 2.5, t, x0, method="krylov")
    M = _closed_loop_matrix(A, B, K, net, 2.5)
    ref = np.column_stack([scipy.linalg.expm(M * tk) @ x0.ravel() for tk in t])
    rel = np.linalg.norm(r.states - ref, axis=0) / np.linalg.norm(ref, axis=0)
    assert rel.max() <= 1e-9          # was 0.71 (the breakdown test used |x0|)


def test_item5_invariant_under_scaling_x0():
    net = gc.random_equitable_network(4, 10, seed=3)
    x0 = np.random.default_rng(0).standard_normal((net.n_agents, 2))
    t = np.linspace(0, 10, 51)
    base = gc.simulate(A, B, K, net, 2.5, t, x0, method="krylov", krylov_dim=8)
    assert base.params["restarts"] > 1
    # a power of 2 scales every quantity of the run exactly: the same steps;
    # another factor rounds x0 itself, so only the states are compared
    for s in (2.0 ** -40, 2.0 ** -20, 2.0 ** 20, 2.0 ** 40, 1e-12, 1e-6, 1e6, 1e12):
        r = gc.simulate(A, B, K, net, 2.5, t, s * x0, method="krylov", krylov_dim=8)
        if math.frexp(s)[0] == 0.5:
            assert (r.params["restarts"], r.params["matvecs"]) == \
                (base.params["restarts"], base.params["matvecs"])
        diff = np.linalg.norm(r.states / s - base.states, axis=0)
        assert np.all(diff <= 1e-10 * np.linalg.norm(base.states, axis=0))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("rtol,krylov_dim", [(1e-10, 30), (1e-8, 10)])
def test_item5_rtol_is_delivered_on_unstable_agents(seed, rtol, krylov_dim):
    """Random agents with abscissa in [0.5, 2] (growing states, up to e^16):
    the relative error against scipy.linalg.expm at every time point is a
    small multiple of rtol."""
    rng = np.random.default_rng(seed)
    net = gc.random_equitable_network(4, 6, seed=seed)
    n = 3
    A_ = rng.standard_normal((n, n))
    A_ += (rng.uniform(0.5, 2.0) - np.max(np.linalg.eigvals(A_).real)) * np.eye(n)
    B_ = rng.standard_normal((n, 1))
    K_ = gc.consensus_gain(A_, B_, dt=0)[0]          # dt=0: continuous, said so
    delta = float(rng.choice([0.02, 0.3, 2.0]))
    x0 = rng.standard_normal((net.n_agents, n)) * 10.0 ** rng.uniform(-12, 12)
    t = np.linspace(0, 8, 81)
    M = _closed_loop_matrix(A_, B_, K_, net, delta)
    idx = np.arange(0, 81, 4)
    ref = np.column_stack([scipy.linalg.expm(M * t[k]) @ x0.ravel() for k in idx])
    assert np.linalg.norm(ref[:, -1]) > 3 * np.linalg.norm(ref[:, 0])     # it grows
    r = gc.simulate(A_, B_, K_, net, delta, t, x0, method="krylov", rtol=rtol,
                    krylov_dim=krylov_dim, dt=0)
    assert r.params["restarts"] > 1 or krylov_dim == 30
    rel = np.linalg.norm(r.states[:, idx] - ref, axis=0) / np.linalg.norm(ref, axis=0)
    assert rel.max() <= 3 * rtol


# ---------------------------------------------------------------------------
# item 6: every delta in [1e-10, 1e10] is stable in all four
# ---------------------------------------------------------------------------

DELTAS = np.geomspace(1e-10, 1e10, 21)


def test_item6_modal_stability_every_delta():
    net = gc.paper_network()
    for d in DELTAS:
        for modes in ("reduced", "quotient", "laplacian"):
            ms = gc.modal_stability(A, B, K, net, d, modes=modes)
            assert ms.is_stable, (d, modes, ms.abscissa)
        ms = gc.modal_stability(A, B, K, net, d)
        # LAPACK's backward error: eps times the mode matrix norm
        exact = max(mode_abscissa(d, lam) for lam in LHAT)
        norm = np.linalg.norm(A - d * LHAT[-1] * B @ K, 2)
        assert abs(ms.abscissa - exact) <= 1e-6 * abs(exact) + 1e-14 * norm


def test_item6_true_abscissas():
    net = gc.paper_network()
    a = gc.modal_stability(A, B, K, net, 1e-9).abscissa
    assert a == pytest.approx(-1e-9 * LHAT[0] * K2 / 2, rel=1e-6)       # -7.4e-10
    assert a == pytest.approx(-7.4e-10, rel=1e-2)
    b = gc.modal_stability(A, B, K, net, 1e9).abscissa
    assert b == pytest.approx(mode_abscissa(1e9, LHAT[0]), rel=1e-5)     # -0.306
    assert b == pytest.approx(-K1 / K2, rel=1e-5)          # the finite root as d -> inf
    assert b == pytest.approx(-0.306, rel=2e-3)


def test_item6_admissible_region_and_pattern_every_delta():
    net = gc.paper_network()
    res = gc.admissible_coupling(A, B, K, net)
    reg = gc.consensus_region(A, B, K, n=5)
    lhat = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    sweep = gc.pattern_vs_coupling(A, B, K, net, DELTAS)
    for d, pat in zip(DELTAS, sweep.patterns):
        assert d in res.group and d in res.pattern
        assert bool(np.all(reg.contains(d * lhat))), d
        assert pat.group_consensus and pat.groups == PAPER_GROUPS, d


# ---------------------------------------------------------------------------
# item 7: consensus_gain needs Q > 0 (also in test_design)
# ---------------------------------------------------------------------------

def test_item7_semidefinite_q():
    with pytest.raises(ParameterError, match="Q must be positive definite.*smallest eigenvalue is 0"):
        gc.consensus_gain([[1.0]], [[1.0]], Q=[[0.0]])
    # a positive definite Q, however small, is accepted: P = 1 + sqrt(1 + q)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        K_, P_, _ = gc.consensus_gain([[1.0]], [[1.0]], Q=[[1e-6]])
    assert P_[0, 0] == pytest.approx(1 + np.sqrt(1 + 1e-6), rel=1e-9)
    assert 1.0 - K_[0, 0] / 2 < 0                 # A - BK/2 Hurwitz, eq. (18)
