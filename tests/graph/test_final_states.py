"""gcons_control.graph.final_states: the reaches of Section III-B, the
Frobenius form of eqs. (19)-(20) and Theorem 3's final states (eq. (24)).

Expected values: hand computation (the reference cases of tests.references), brute force
with networkx (reaches), ``scipy.linalg.expm(-L t)`` for large t (Pi).
"""

import numpy as np
import pytest
from hypothesis import given
from scipy.linalg import expm

from gcons_control import ClusteredNetwork
from gcons_control.exceptions import (
    DenseTooLargeError,
    NotConsensusableError,
    NotEquitableError,
)
from gcons_control.graph import final_states
from gcons_control.paper.example import paper_network
from tests.references import (
    PROPERTY_SETTINGS,
    REF_CASES,
    as_dense,
    equitable_lifts,
    multi_root_lifts,
    non_equitable_W,
    ref_alpha,
    ref_laplacian,
    ref_reaches,
)


# ---------------------------------------------------------------------------
# reaches (Section III-B)
# ---------------------------------------------------------------------------
def _sorted_reaches(r):
    pairs = sorted(zip(r.reaches, r.exclusive))
    return tuple(p[0] for p in pairs), tuple(p[1] for p in pairs)


class TestReaches:
    def test_reaches(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        r = net.reaches()
        assert _sorted_reaches(r) == (ref_case.reaches, ref_case.exclusive)
        assert r.common == ref_case.common
        assert r.n_reaches == ref_case.quotient_forest
        reaches, excl, common = ref_reaches(ref_alpha(ref_case.W, ref_case.clusters))
        assert tuple(reaches) == ref_case.reaches and tuple(common) == ref_case.common
        d = r.to_dict()
        assert sorted(map(tuple, d["reaches"])) == list(ref_case.reaches)
        # every root lies in its reach's exclusive part
        for reach, ex, root in zip(r.reaches, r.exclusive, r.roots):
            assert set(root) <= set(ex) <= set(reach)

    def test_two_roots_roots(self):
        net = ClusteredNetwork(REF_CASES[2].W, REF_CASES[2].clusters, convention="in")
        assert sorted(net.reaches().roots) == [(0,), (1,)]

    def test_chain_with_permuted_nodes(self):
        case = REF_CASES[1]
        perm = np.array([4, 2, 5, 0, 3, 1])
        P = np.zeros((6, 6))
        P[perm, np.arange(6)] = 1
        W = P @ case.W @ P.T
        clusters = [[int(perm[v]) for v in c] for c in case.clusters][::-1]  # C2, C1, C0
        net = ClusteredNetwork(W, clusters, convention="in")
        assert net.spanning_forest_size() == 1 and net.quotient_spanning_forest_size() == 1
        assert net.has_cluster_spanning_trees() and net.is_consensusable()
        r = net.reaches()
        assert r.reaches == ((0, 1, 2),) and r.roots == ((2,),)   # listed last = old C0

    @PROPERTY_SETTINGS
    @given(equitable_lifts(max_clusters=6))
    def test_reaches_brute_force(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        reaches, excl, common = ref_reaches(lift.alpha)
        got_r, got_e = _sorted_reaches(net.reaches())
        assert list(got_r) == reaches and list(got_e) == excl
        assert net.reaches().common == common

    def test_module_function_is_the_method(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        assert final_states.reaches(net) is net.reaches()          # kept per network


# ---------------------------------------------------------------------------
# eq. (20): Frobenius form
# ---------------------------------------------------------------------------
def _check_frobenius(net, W):
    r = net.reaches()
    L = ref_laplacian(W)
    order = np.asarray(r.frobenius_order)
    n = L.shape[0]
    assert sorted(order.tolist()) == list(range(n))                  # a permutation
    blocks = [np.asarray(b) for b in r.blocks]
    assert len(blocks) == r.n_reaches + 1
    np.testing.assert_array_equal(np.concatenate(blocks), order)     # blocks partition
    lab = net.labels
    for b, ex in zip(blocks[:-1], r.exclusive):
        assert set(lab[b].tolist()) == set(ex)                       # C-bar_p
    assert set(lab[blocks[-1]].tolist()) == set(r.common)            # F
    P = L[np.ix_(order, order)]
    offs = np.r_[0, np.cumsum([b.size for b in blocks])]
    for p in range(len(blocks)):
        a, e = offs[p], offs[p + 1]
        # zero blocks above the diagonal, and between the reach blocks
        assert np.all(P[a:e, e:] == 0), "nonzero above the block diagonal"
        if p < r.n_reaches:
            assert np.all(P[a:e, :a] == 0), "reach blocks are coupled"
    return blocks, P, offs


class TestFrobenius:
    def test_reference_cases(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        _check_frobenius(net, ref_case.W)

    @PROPERTY_SETTINGS
    @given(equitable_lifts(max_clusters=6))
    def test_random_lifts(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        blocks, P, offs = _check_frobenius(net, lift.W)
        if net.has_cluster_spanning_trees():
            # Lemma 7: each L_p has exactly one zero eigenvalue, L_F is
            # nonsingular with eigenvalues in the open right half-plane
            for p in range(len(blocks) - 1):
                ev = np.linalg.eigvals(P[offs[p]:offs[p + 1], offs[p]:offs[p + 1]])
                assert np.sum(np.abs(ev) < 1e-9) == 1
            if blocks[-1].size:
                ev = np.linalg.eigvals(P[offs[-2]:, offs[-2]:])
                assert ev.real.min() > 1e-9


# ---------------------------------------------------------------------------
# Theorem 3: final states
# ---------------------------------------------------------------------------
def _large_t(L):
    ev = np.linalg.eigvals(L)
    nz = ev.real[np.abs(ev) > 1e-9 * max(1.0, np.abs(L).max())]
    return 80.0 / nz.min() if nz.size else 1.0


def _check_pi(net, W):
    L = ref_laplacian(W)
    Pi = net.final_state_matrix()
    n = L.shape[0]
    assert Pi.shape == (n, n)
    np.testing.assert_allclose(Pi @ Pi, Pi, atol=1e-10)               # idempotent
    np.testing.assert_allclose(L @ Pi, 0.0, atol=1e-10)
    np.testing.assert_allclose(Pi.sum(axis=1), 1.0, atol=1e-10)       # rows sum to 1
    assert Pi.min() >= -1e-10                                         # stochastic
    np.testing.assert_allclose(expm(-L * _large_t(L)), Pi, atol=1e-6)
    U, V = net.final_state_factors()
    np.testing.assert_allclose(U @ V.T, Pi, atol=1e-14)
    np.testing.assert_allclose(V.sum(axis=0), 1.0)                    # nu_p^T 1 = 1
    np.testing.assert_allclose(V.T @ L, 0.0, atol=1e-10)              # left null
    return Pi


class TestFinalState:
    def test_reference_cases(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        if not ref_case.consensusable:
            with pytest.raises(NotConsensusableError):
                net.final_state_matrix()
            with pytest.raises(NotConsensusableError):
                net.final_state_groups()
            return
        Pi = _check_pi(net, ref_case.W)
        np.testing.assert_allclose(Pi, ref_case.Pi, atol=1e-12)
        assert net.final_state_groups() == ref_case.final_groups

    def test_not_equitable_raises(self):
        net = ClusteredNetwork(non_equitable_W(), [[0, 1], [2, 3, 4]], convention="in")
        with pytest.raises(NotEquitableError):
            net.final_state_matrix()

    def test_dense_limit(self):
        net = ClusteredNetwork(REF_CASES[1].W, REF_CASES[1].clusters, convention="in")
        with pytest.raises(DenseTooLargeError, match="final_state_factors"):
            net.final_state_matrix(dense_limit=5)

    @PROPERTY_SETTINGS
    @given(equitable_lifts(spanning=True))
    def test_pi_properties_with_cluster_spanning_trees(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        assert net.is_consensusable()
        Pi = _check_pi(net, lift.W)
        # group consensus: rows of one cluster coincide
        for c in lift.clusters:
            np.testing.assert_allclose(Pi[c], np.broadcast_to(Pi[c[0]], Pi[c].shape),
                                       atol=1e-9)
        # the groups are the classes of equal Pi rows (brute force)
        reps = [c[0] for c in lift.clusters]
        groups = net.final_state_groups()
        assert sorted(g for grp in groups for g in grp) == list(range(len(reps)))
        for grp in groups:
            for a in grp:
                for b in range(len(reps)):
                    same = np.allclose(Pi[reps[a]], Pi[reps[b]], atol=1e-7)
                    assert same == (b in grp)

    @PROPERTY_SETTINGS
    @given(multi_root_lifts())
    def test_pi_with_several_reaches(self, lift):
        # Theorem 3 with m > 1 reaches: eq. (24b) on the common part F
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        assert net.is_consensusable()
        r = net.reaches()
        assert r.n_reaches >= 2
        Pi = _check_pi(net, lift.W)
        L = ref_laplacian(lift.W)
        F = np.asarray(r.blocks[-1])
        if F.size:
            R = np.setdiff1d(np.arange(lift.n), F)
            X = -np.linalg.solve(L[np.ix_(F, F)], L[np.ix_(F, R)])
            assert X.min() >= -1e-12                                # Remark:
            np.testing.assert_allclose(X.sum(axis=1), 1.0)          # row stochastic
            np.testing.assert_allclose(Pi[F], X @ Pi[R], atol=1e-10)
            np.testing.assert_allclose(Pi[:, F], 0.0, atol=1e-12)

    @PROPERTY_SETTINGS
    @given(equitable_lifts(spanning=False))
    def test_no_final_state_without_cluster_spanning_trees(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        assert not net.is_consensusable()
        with pytest.raises(NotConsensusableError):
            net.final_state_factors()


    def test_groups_row_tol(self):
        # C2 hears 0.3 + eps from C0 and 0.1 from C1 (hand: weights .75 / .25);
        # C3 hears the same from C0 and C1 as C2 does except for eps: the rows
        # of U-bar of C2 and C3 differ by about eps / .4
        W = np.zeros((8, 8))
        for a in (0, 2, 4, 6):
            W[a, a + 1] = W[a + 1, a] = 1.0
        eps = 1e-6
        W[4, 0] = W[5, 1] = 0.3
        W[4, 2] = W[5, 3] = 0.1
        W[6, 0] = W[7, 1] = 0.3 + eps
        W[6, 2] = W[7, 3] = 0.1
        net = ClusteredNetwork(W, [[0, 1], [2, 3], [4, 5], [6, 7]], convention="in")
        assert net.final_state_groups() == ((0,), (1,), (2,), (3,))
        assert net.final_state_groups(group_tol=1e-4) == ((0,), (1,), (2, 3))
        assert final_states.final_state_groups(net, group_tol=1e-4) == ((0,), (1,), (2, 3))
        with pytest.raises(ValueError, match="group_tol"):
            net.final_state_groups(group_tol=-1)
        U, _ = net.final_state_factors()
        np.testing.assert_allclose(U[4], [.75, .25], rtol=1e-12)
        assert not U.flags.writeable

    @pytest.mark.parametrize("scale", [1e-12, 1.0, 1e12])
    def test_groups_scale_invariant(self, scale):
        net = paper_network()
        scaled = ClusteredNetwork(np.asarray(net.adjacency) * scale, net.clusters,
                                  nodes=net.nodes, convention="in")
        assert scaled.final_state_groups() == ((0, 1, 3), (2,), (4,))
        np.testing.assert_allclose(scaled.final_state_matrix(), net.final_state_matrix(),
                                   rtol=1e-12, atol=1e-15)


class TestPaperExample:
    @pytest.fixture(params=[False, True], ids=["dense", "sparse"])
    def net(self, request):
        return paper_network(sparse=request.param)

    def test_structure(self, net):
        assert net.n_agents == 10 and net.n_clusters == 5
        # the paper's C1 = {1, 2}, ..., C5 = {9, 10} (Section IV-B), rows 0..9
        assert net.clusters == ((1, 2), (3, 4), (5, 6), (7, 8), (9, 10))
        assert net.cluster_positions == ((0, 1), (2, 3), (4, 5), (6, 7), (8, 9))
        A = as_dense(net.adjacency)
        assert set(np.unique(A)) == {0.0, 0.1, 1.0}
        lab = net.labels
        intra = A[lab[:, None] == lab[None, :]]
        inter = A[lab[:, None] != lab[None, :]]
        assert set(np.unique(intra)) <= {0.0, 1.0} and set(np.unique(inter)) <= {0.0, 0.1}
        assert net.is_equitable() and net.has_cluster_spanning_trees()
        assert net.is_consensusable()

    def test_published_numbers(self, net):
        from gcons_control.graph.spectral import (
            lambda_underline,
            min_re_reduced_eigenvalue,
        )
        Lh = net.reduced_laplacian
        assert round(np.linalg.eigvals(Lh).real.min(), 4) == 1.0901
        ev = np.linalg.eigvals(ref_laplacian(as_dense(net.adjacency)))
        assert round(ev.real[np.abs(ev) > 1e-9].min(), 4) == 0.2
        assert round(min_re_reduced_eigenvalue(net).value, 4) == 1.0901
        assert round(lambda_underline(net).value, 4) == 0.2
        assert net.final_state_groups() == ((0, 1, 3), (2,), (4,))

    def test_C5_between_C1_and_C3(self, net):
        W = as_dense(net.adjacency)
        L = ref_laplacian(W)
        Pi = _check_pi(net, W)
        # Remark after Theorem 3: with R = nodes of C1, C2, C3, C4 and F = C5,
        # -L_F^-1 L_FR is row stochastic
        F = [8, 9]
        R = list(range(8))
        X = -np.linalg.solve(L[np.ix_(F, F)], L[np.ix_(F, R)])
        assert X.min() >= -1e-14
        np.testing.assert_allclose(X.sum(axis=1), 1.0)
        np.testing.assert_allclose(L[np.ix_(F, R + F)].sum(axis=1), 0.0, atol=1e-15)
        # x_9 -> theta x_C1 + (1 - theta) x_C3 with 0 < theta < 1
        theta = X[0, [0, 1, 2, 3, 6, 7]].sum()
        assert 0 < theta < 1
        for f in F:
            np.testing.assert_allclose(Pi[f], theta * Pi[0] + (1 - theta) * Pi[4],
                                       atol=1e-10)
        assert not np.allclose(Pi[0], Pi[4])        # C1 and C3 stay distinct
        np.testing.assert_allclose(Pi[0], Pi[2])    # C1 and C2 merge
        np.testing.assert_allclose(Pi[0], Pi[6])    # C1 and C4 merge


def test_row_grouping_brute_force_with_many_equal_rows():
    # single linkage in the inf-norm (the rule of final_state_groups), against
    # networkx components of the pairwise relation, on rows with many exact
    # and near duplicates
    import networkx as nx

    from gcons_control._grouping import group_close

    rng = np.random.default_rng(0)
    for _ in range(20):
        base = rng.random((4, 3))
        X = base[rng.integers(0, 4, 60)] + rng.choice([0.0, 0.0, 1e-12, 1e-6], (60, 1))
        atol = 1e-9
        G = nx.Graph()
        G.add_nodes_from(range(60))
        d = np.abs(X[:, None, :] - X[None, :, :]).max(axis=2)
        G.add_edges_from(zip(*np.nonzero(d <= atol)))
        ref = tuple(sorted(tuple(sorted(c)) for c in nx.connected_components(G)))
        assert group_close(X, atol) == ref
