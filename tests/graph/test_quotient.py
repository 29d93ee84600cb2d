"""gcons_control.graph.quotient: Definition 2's quotient graph (eqs. (6)-(7)),
the reduced Laplacian L-hat in its three forms (eqs. (10)-(13)) and Lemma 2's
transform (eqs. (14)-(15)).

Expected values come from hand computation or from the reference
implementations in tests/references.py (built block by block from the paper's
formulas), never from the code under test.
"""

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given

from gcons_control import ClusteredNetwork
from gcons_control.graph import quotient
from tests.references import (
    PROPERTY_SETTINGS,
    REF_CASES,
    as_dense,
    equitable_lifts,
    non_equitable_W,
    permuted_case,
    random_equitable_lift,
    ref_alpha,
    ref_laplacian,
    ref_quotient_laplacian,
    ref_reduced_laplacian,
    spectra_match,
    spectral_atol,
)


def indicator(clusters, n):
    H = np.zeros((n, len(clusters)))
    for i, c in enumerate(clusters):
        H[c, i] = 1.0
    return H


# ---------------------------------------------------------------------------
# Definition 2: quotient graph
# ---------------------------------------------------------------------------
class TestQuotient:
    def test_alpha_per_receiving_node_not_networkx(self):
        # C0 = {0, 1} -> C1 = {2, 3}: every node of C1 hears 1.0 from C0;
        # C1 -> C0: every node of C0 hears 0.2 from C1.
        G = nx.DiGraph()
        G.add_weighted_edges_from([(0, 2, 1.0), (1, 3, 1.0), (2, 0, 0.2), (3, 1, 0.2),
                                   (0, 1, 1.0), (1, 0, 1.0), (2, 3, 1.0), (3, 2, 1.0)])
        net = ClusteredNetwork.from_networkx(G, [[0, 1], [2, 3]])
        Q = net.quotient_graph()
        assert nx.utils.graphs_equal(Q, quotient.quotient_graph(net))
        assert Q[0][1]["weight"] == pytest.approx(1.0)     # alpha_10: edge 0 -> 1
        assert Q[1][0]["weight"] == pytest.approx(0.2)     # alpha_01: edge 1 -> 0
        np.testing.assert_allclose(as_dense(net.quotient_adjacency), [[0, .2], [1, 0]])
        # networkx's quotient_graph sums all edges between the blocks, in both
        # directions, without averaging per node: 1 + 1 + .2 + .2 both ways
        NQ = nx.quotient_graph(G, [{0, 1}, {2, 3}])
        w = sorted(d["weight"] for _, _, d in NQ.edges(data=True))
        assert w == pytest.approx([2.4, 2.4])
        assert Q[0][1]["weight"] != pytest.approx(w[0])

    def test_quotient_graph_attributes(self):
        case = REF_CASES[2]
        net = ClusteredNetwork(case.W, case.clusters, convention="in")
        Q = net.quotient_graph()
        assert isinstance(Q, nx.DiGraph) and sorted(Q.nodes) == [0, 1, 2]
        assert Q.nodes[2]["members"] == (4, 5) and Q.nodes[2]["size"] == 2
        assert sorted(Q.edges(data="weight")) == [(0, 2, 0.3), (1, 2, 0.1)]
        assert not any(u == v for u, v in Q.edges)          # no self-loops

    def test_definition2_average_when_not_equitable(self):
        W = non_equitable_W()
        clusters = [[0, 1], [2, 3, 4]]
        net = ClusteredNetwork(W, clusters)
        np.testing.assert_allclose(as_dense(net.quotient_adjacency), ref_alpha(W, clusters))
        assert as_dense(net.quotient_adjacency)[1, 0] == pytest.approx((0.5 + 0.5 + 0.9) / 3)

    def test_quotient_laplacian_rows(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        Lq = as_dense(net.quotient_laplacian)
        np.testing.assert_allclose(Lq, ref_quotient_laplacian(ref_case.W, ref_case.clusters))
        np.testing.assert_allclose(Lq.sum(axis=1), 0.0, atol=1e-15)
        np.testing.assert_array_equal(np.diag(as_dense(net.quotient_adjacency)), 0.0)

    @PROPERTY_SETTINGS
    @given(equitable_lifts())
    def test_LH_equals_HLG(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        H = indicator(lift.clusters, lift.n)
        L = ref_laplacian(lift.W)
        LG = as_dense(net.quotient_laplacian)
        np.testing.assert_allclose(L @ H, H @ LG, atol=1e-12)
        # the quotient weights are the ones the lift was built from
        np.testing.assert_allclose(as_dense(net.quotient_adjacency), lift.alpha, atol=1e-12)
        Q = net.quotient_graph()
        for j, i, w in Q.edges(data="weight"):
            assert w == pytest.approx(lift.alpha[i, j])
        assert Q.number_of_edges() == np.count_nonzero(lift.alpha)


# ---------------------------------------------------------------------------
# Lemma 2
# ---------------------------------------------------------------------------
def _expected_similar(W, clusters):
    """S^-1 L S in cluster order from eq. (14), built from the paper's blocks."""
    L = ref_laplacian(W)
    LG = ref_quotient_laplacian(W, clusters)
    order = [v for c in clusters for v in c]
    pos = {v: p for p, v in enumerate(order)}
    n = len(order)
    out = np.zeros((n, n))
    for i, ci in enumerate(clusters):
        for j, cj in enumerate(clusters):
            r0, c0 = pos[ci[0]], pos[cj[0]]
            out[r0, c0] = LG[i, j]                                     # beta_ij
            out[r0, c0 + 1:c0 + len(cj)] = L[ci[0], cj[1:]]            # gamma_ij
            out[r0 + 1:r0 + len(ci), c0 + 1:c0 + len(cj)] = (
                L[np.ix_(ci[1:], cj[1:])] - L[ci[0], cj[1:]][None, :])  # L-hat_ij
    return out, order


class TestLemma2:
    def _check(self, W, clusters, sparse=False):
        net = ClusteredNetwork(sp.csr_array(W) if sparse else W, clusters, convention="in")
        L = ref_laplacian(W)
        n, N = L.shape[0], len(clusters)
        tr = net.lemma2_transform()
        T, Ti = as_dense(tr.T), as_dense(tr.T_inv)
        np.testing.assert_allclose(Ti @ T, np.eye(n), atol=1e-15)
        bt = as_dense(tr.block_triangular)
        np.testing.assert_allclose(Ti @ L @ T, bt, atol=1e-12)
        np.testing.assert_allclose(bt[N:, :N], 0.0, atol=1e-12)          # lower-left
        np.testing.assert_allclose(as_dense(tr.lower_left_block), 0.0, atol=1e-12)
        LG = ref_quotient_laplacian(W, clusters)
        Lh = ref_reduced_laplacian(W, clusters)
        reps = [c[0] for c in clusters]
        nonreps = [v for c in clusters for v in c[1:]]
        np.testing.assert_allclose(bt[:N, :N], LG, atol=1e-12)
        np.testing.assert_allclose(bt[:N, N:], L[np.ix_(reps, nonreps)], atol=1e-15)
        np.testing.assert_allclose(bt[N:, N:], Lh, atol=1e-12)
        np.testing.assert_allclose(as_dense(tr.quotient_block), LG, atol=1e-12)
        np.testing.assert_allclose(as_dense(tr.reduced_block), Lh, atol=1e-12)
        # eq. (5) and eq. (14) in cluster order
        sim, order = _expected_similar(W, clusters)
        np.testing.assert_array_equal(tr.order, order)
        np.testing.assert_allclose(as_dense(tr.partitioned), L[np.ix_(order, order)])
        S, Si = as_dense(tr.S), as_dense(tr.S_inv)
        np.testing.assert_allclose(S @ Si, np.eye(n), atol=1e-15)
        np.testing.assert_allclose(Si @ as_dense(tr.partitioned) @ S, as_dense(tr.similar),
                                   atol=1e-12)
        np.testing.assert_allclose(as_dense(tr.similar), sim, atol=1e-12)
        # S_i = [[1, 0], [1, I]] blockwise
        offs = np.r_[0, np.cumsum([len(c) for c in clusters])]
        for a, b in zip(offs[:-1], offs[1:]):
            blk = np.eye(b - a)
            blk[1:, 0] = 1
            np.testing.assert_array_equal(S[a:b, a:b], blk)
        return net

    def test_reference_cases(self, ref_case):
        for sparse in (False, True):
            self._check(ref_case.W, ref_case.clusters, sparse)

    def test_hand_computed_reduced_laplacian(self):
        net = ClusteredNetwork(REF_CASES[0].W, REF_CASES[0].clusters, convention="in")
        np.testing.assert_allclose(net.reduced_laplacian, [[2.25, -0.25], [-0.5, 2.5]])
        np.testing.assert_allclose(as_dense(net.quotient_laplacian),
                                   [[0.25, -0.25], [-0.5, 0.5]])

    def test_spectrum_union_reference_cases(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        union = np.r_[np.linalg.eigvals(as_dense(net.quotient_laplacian)),
                      np.linalg.eigvals(net.reduced_laplacian)]
        spectra_match(union, ref_case.spectrum, 1e-6)
        spectra_match(np.linalg.eigvals(ref_laplacian(ref_case.W)), union, 1e-6)

    def test_three_forms_of_reduced_laplacian(self):
        lift = random_equitable_lift(np.random.default_rng(5), [3, 1, 4, 2],
                                     quotient_density=0.7, intra_density=0.5)
        for A in (lift.W, lift.sparse()):
            net = ClusteredNetwork(A, lift.clusters, convention="in")
            dense = net.reduced_laplacian
            m = dense.shape[0]
            assert m == lift.n - len(lift.clusters)
            np.testing.assert_allclose(net.reduced_laplacian_sparse().toarray(), dense,
                                       atol=1e-15)
            op = net.reduced_laplacian_operator()
            assert op.shape == (m, m)
            np.testing.assert_allclose(op @ np.eye(m), dense, atol=1e-14)
            np.testing.assert_allclose(np.column_stack([op.matvec(e) for e in np.eye(m)]),
                                       dense, atol=1e-14)
            np.testing.assert_allclose(np.column_stack([op.rmatvec(e) for e in np.eye(m)]),
                                       dense.T, atol=1e-14)

    @PROPERTY_SETTINGS
    @given(equitable_lifts())
    def test_spectrum_union_and_block_triangular(self, lift):
        net = self._check(lift.W, lift.clusters)
        L = ref_laplacian(lift.W)
        union = np.r_[np.linalg.eigvals(as_dense(net.quotient_laplacian)),
                      np.linalg.eigvals(net.reduced_laplacian)]
        spectra_match(np.linalg.eigvals(L), union, spectral_atol(L, 1e-4))
        # the same as characteristic polynomials, evaluated away from sigma(L)
        d = max(1.0, np.abs(L).sum(axis=1).max())
        for z in (3j * d, -2.5 * d + 1j * d):
            lhs = np.linalg.det(z * np.eye(lift.n) - L)
            rhs = (np.linalg.det(z * np.eye(len(lift.clusters)) - as_dense(net.quotient_laplacian))
                   * np.linalg.det(z * np.eye(net.reduced_laplacian.shape[0])
                                   - net.reduced_laplacian))
            assert abs(lhs - rhs) <= 1e-9 * abs(lhs)

    @pytest.mark.parametrize("seed", range(3))
    def test_relabelling_invariance(self, seed):
        case = REF_CASES[2]
        perm = np.random.default_rng(seed).permutation(6)
        W, clusters = permuted_case(case, perm)
        net = self._check(W, clusters)
        base = ClusteredNetwork(case.W, case.clusters, convention="in")
        np.testing.assert_allclose(net.reduced_laplacian, base.reduced_laplacian)
        np.testing.assert_allclose(as_dense(net.quotient_laplacian),
                                   as_dense(base.quotient_laplacian))

    def test_parts_and_operator(self):
        lift = random_equitable_lift(np.random.default_rng(8), [3, 2, 4],
                                     quotient_density=0.8, intra_density=0.5)
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        Lt, G, R = quotient.reduced_laplacian_parts(net)
        L = ref_laplacian(lift.W)
        nr = [v for c in lift.clusters for v in c[1:]]
        reps = [c[0] for c in lift.clusters]
        np.testing.assert_array_equal(Lt.toarray(), L[np.ix_(nr, nr)])        # eq. (12)
        np.testing.assert_array_equal(G.toarray(), L[np.ix_(reps, nr)])       # eq. (11)
        np.testing.assert_array_equal(R.toarray().argmax(axis=1),
                                      [i for i, c in enumerate(lift.clusters) for _ in c[1:]])
        op = quotient.parts_operator(Lt, G, R)
        np.testing.assert_allclose(op @ np.eye(len(nr)),
                                   ref_reduced_laplacian(lift.W, lift.clusters), atol=1e-14)
