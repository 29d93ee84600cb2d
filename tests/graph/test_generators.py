"""Tests of gcons_control.graph.generators (random EEP lifts of quotient graphs)."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import connected_components

from gcons_control.exceptions import (
    ParameterError,
    DimensionError,
    ParameterTypeError,
    ClusteringError,
)
from gcons_control.graph.generators import random_equitable_network, random_quotient

# ---------------------------------------------------------------------------
# helpers: plain numpy / scipy checks, independent of ClusteredNetwork
# ---------------------------------------------------------------------------


def in_weights(A, labels, n_clusters):
    """M[l, j] = total in-weight of node l from cluster j (dense)."""
    n = A.shape[0]
    H = sp.csr_array((np.ones(n), (np.arange(n), labels)), shape=(n, n_clusters))
    return (A @ H).toarray()


def assert_eep(A, labels, n_clusters, rtol=1e-12):
    """Every node of cluster i has the same in-weight from each cluster j != i;
    returns the quotient weights alpha read off the first node of each cluster."""
    M = in_weights(A, labels, n_clusters)
    alpha = np.zeros((n_clusters, n_clusters))
    for i in range(n_clusters):
        rows = M[labels == i]
        rows[:, i] = 0.0
        ref = rows[0]
        np.testing.assert_allclose(rows, np.broadcast_to(ref, rows.shape), rtol=rtol,
                                   atol=rtol * max(1.0, M.max()))
        alpha[i] = ref
    return alpha


def source_components(G):
    """Number of source strong components of the csgraph-oriented graph G."""
    G = sp.csr_array(G)
    n_comp, comp = connected_components(G, directed=True, connection="strong")
    coo = G.tocoo()
    has_in = np.zeros(n_comp, bool)
    cross = comp[coo.row] != comp[coo.col]
    has_in[comp[coo.col[cross]]] = True
    return int((~has_in).sum())


def clusters_spanned_internally(A, labels, n_clusters):
    """Whether each cluster's induced subgraph contains a directed spanning tree."""
    out = []
    for i in range(n_clusters):
        idx = np.flatnonzero(labels == i)
        sub = A[idx][:, idx]
        out.append(source_components(sub.T) == 1)   # csgraph: (k, l) is edge k -> l
    return np.array(out)


def n_roots_of(alpha):
    return source_components(sp.csr_array(alpha).T)


def weakly_connected(alpha):
    return connected_components(sp.csr_array(alpha), directed=True,
                                connection="weak")[0] == 1


def arrays(*args, **kwargs):
    return random_equitable_network(*args, return_arrays=True, **kwargs)


# ---------------------------------------------------------------------------
# the lift is an EEP with the requested quotient
# ---------------------------------------------------------------------------


OPTIONS = [
    {},
    dict(inter_split="equal"),
    dict(spanning="cycle"),
    dict(shuffle=True),
    dict(inter_degree=1, intra_degree=0),
    dict(inter_degree=5, intra_degree=6),          # degrees above some cluster sizes
    dict(ensure_cluster_spanning_trees=False),
    dict(n_roots=3, quotient_degree=3.0),
    dict(n_roots=None, quotient_degree=0.5),
    dict(weight_range=(1.0, 1.0)),
]


@pytest.mark.parametrize("options", OPTIONS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lift_is_eep_without_network(options, seed):
    sizes = [1, 2, 3, 7, 4, 10]
    A, labels = arrays(len(sizes), sizes, seed=seed, **options)
    n = A.shape[0]
    assert isinstance(A, sp.csr_array)
    assert A.shape == (sum(sizes), sum(sizes)) and labels.shape == (n,)
    assert np.bincount(labels, minlength=len(sizes)).tolist() == sizes
    assert A.has_canonical_format          # sorted, no duplicate entries
    assert np.all(A.diagonal() == 0)       # no self-loops
    assert np.all(A.data > 0) and np.all(np.isfinite(A.data))
    alpha = assert_eep(A, labels, len(sizes))
    assert np.all(np.diag(alpha) == 0)
    assert weakly_connected(alpha)
    if options.get("n_roots", 1) is not None:
        assert n_roots_of(alpha) == options.get("n_roots", 1)
    if options.get("ensure_cluster_spanning_trees", True):
        assert clusters_spanned_internally(A, labels, len(sizes)).all()


@pytest.mark.parametrize("options", OPTIONS)
def test_lift_is_eep_for_clustered_network(options):
    net = random_equitable_network(5, [3, 1, 4, 6, 2], seed=11, **options)
    assert net.is_sparse and net.n_agents == 16 and net.n_clusters == 5
    assert net.cluster_sizes.tolist() == [3, 1, 4, 6, 2]
    assert net.is_equitable()
    net.check_equitable()
    alpha = assert_eep(net.adjacency, net.labels, 5)
    np.testing.assert_allclose(net.quotient_adjacency.toarray(), alpha, rtol=1e-12, atol=0)
    L_G = np.diag(alpha.sum(axis=1)) - alpha
    np.testing.assert_allclose(net.quotient_laplacian.toarray(), L_G, rtol=1e-12,
                               atol=1e-15)
    if options.get("ensure_cluster_spanning_trees", True):
        assert net.has_cluster_spanning_trees() and net.is_consensusable()
        # Proposition 1: both spanning forests have the same number of trees
        assert net.spanning_forest_size() == net.quotient_spanning_forest_size()


@pytest.mark.parametrize("split", ["random", "equal"])
@pytest.mark.parametrize("as_sparse", [False, True])
def test_given_quotient_is_reproduced(split, as_sparse):
    alpha = np.array([[0.0, 0.0, 0.0, 0.0],
                      [1.0, 0.0, 0.25, 0.0],
                      [0.0, 2.0, 0.0, 0.0],
                      [0.3, 0.7, 1e-3, 0.0]])
    original = alpha.copy()
    q = sp.csr_array(alpha) if as_sparse else alpha
    net = random_equitable_network(None, [2, 5, 3, 4], quotient=q, inter_split=split,
                                   seed=3)
    np.testing.assert_array_equal(alpha, original)            # caller's array untouched
    np.testing.assert_allclose(net.quotient_adjacency.toarray(), alpha, rtol=1e-12, atol=0)
    L_G = np.diag(alpha.sum(axis=1)) - alpha
    np.testing.assert_allclose(net.quotient_laplacian.toarray(), L_G, rtol=1e-12, atol=0)
    got = assert_eep(net.adjacency, net.labels, 4)
    np.testing.assert_allclose(got, alpha, rtol=1e-12, atol=0)
    # zero entries of the quotient stay zero: no edges between those clusters
    np.testing.assert_array_equal(got == 0, alpha == 0)


def test_given_quotient_with_lift_of_random_quotient():
    alpha = random_quotient(8, n_roots=2, mean_degree=2.5, seed=5)
    net = random_equitable_network(8, 6, quotient=alpha, seed=6, shuffle=True)
    np.testing.assert_allclose(net.quotient_adjacency.toarray(), alpha, rtol=1e-12, atol=0)
    assert net.spanning_forest_size() == net.quotient_spanning_forest_size() == 2
    assert net.zero_eigenvalue_count(method="algebraic") == 2
    assert net.zero_eigenvalue_count(which="quotient", method="algebraic") == 2


def test_equal_split_gives_bitwise_equal_in_weights():
    A, labels = arrays(4, [5, 6, 7, 8], inter_split="equal", inter_degree=3,
                       quotient_degree=3.0, seed=4)
    M = in_weights(A, labels, 4)
    for i in range(4):
        rows = M[labels == i]
        rows[:, i] = 0.0
        assert np.array_equal(rows, np.broadcast_to(rows[0], rows.shape))


def test_degrees_and_weights():
    sizes = np.array([1, 2, 3, 8, 9])
    lo, hi = 0.25, 0.75
    A, labels = arrays(5, sizes, inter_degree=3, intra_degree=2, weight_range=(lo, hi),
                       quotient_degree=3.0, seed=9)
    coo = A.tocoo()
    same = labels[coo.row] == labels[coo.col]
    assert np.all((coo.data[same] >= lo) & (coo.data[same] <= hi))
    alpha = assert_eep(A, labels, 5)
    # inter: every node of cluster i has min(3, |C_j|) in-neighbours in cluster j
    count = np.zeros((A.shape[0], 5), dtype=int)
    np.add.at(count, (coo.row[~same], labels[coo.col[~same]]), 1)
    expect = np.where(alpha[labels] > 0, np.minimum(3, sizes)[None, :], 0)
    np.testing.assert_array_equal(count, expect)
    # intra: the tree root gets min(2, s - 1) random in-neighbours, every other
    # node its tree parent plus min(2, s - 2) distinct others
    intra = np.bincount(coo.row[same], minlength=A.shape[0])
    for i, s in enumerate(sizes):
        expect = sorted([min(2, s - 1)] + [1 + min(2, s - 2)] * (s - 1))
        assert sorted(intra[labels == i].tolist()) == expect


def test_intra_degree_zero_tree_only():
    A, labels = arrays(3, 6, intra_degree=0, seed=2)
    coo = A.tocoo()
    same = labels[coo.row] == labels[coo.col]
    # a spanning tree per cluster: exactly |C_i| - 1 intra-cluster edges
    assert np.bincount(labels[coo.row[same]], minlength=3).tolist() == [5, 5, 5]
    assert clusters_spanned_internally(A, labels, 3).all()


def test_cycle_makes_clusters_strongly_connected():
    A, labels = arrays(4, [2, 3, 5, 9], spanning="cycle", intra_degree=0, seed=0)
    for i in range(4):
        idx = np.flatnonzero(labels == i)
        sub = A[idx][:, idx]
        assert connected_components(sub, directed=True, connection="strong")[0] == 1
        assert sub.nnz == len(idx)


def test_without_spanning_trees_clusters_may_be_unspanned():
    # no intra-cluster edges and a root cluster of several agents: it cannot be
    # spanned (nothing enters it), so the network is not consensusable
    path = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])   # 0 -> 1 -> 2
    net = random_equitable_network(3, 4, quotient=path, ensure_cluster_spanning_trees=False,
                                   intra_degree=0, seed=0)
    coo = net.adjacency.tocoo()
    assert not np.any(net.labels[coo.row] == net.labels[coo.col])
    assert net.is_equitable()
    assert not net.has_cluster_spanning_trees()
    assert not net.is_consensusable()
    A, labels = arrays(6, 8, ensure_cluster_spanning_trees=False, intra_degree=1, seed=1)
    assert_eep(A, labels, 6)


@pytest.mark.parametrize("n_roots", [1, 2, 4])
def test_network_zero_eigenvalues_match_n_roots(n_roots):
    net = random_equitable_network(6, [2, 3, 4, 3, 2, 5], n_roots=n_roots, seed=n_roots)
    assert net.is_consensusable()
    assert net.quotient_spanning_forest_size() == n_roots
    assert net.spanning_forest_size() == n_roots
    L = net.laplacian.toarray()
    eig = np.linalg.eigvals(L)
    assert int(np.sum(np.abs(eig) < 1e-9 * max(1.0, np.abs(np.diag(L)).max()))) == n_roots


@settings(max_examples=100, deadline=None)
@given(sizes=st.lists(st.integers(1, 6), min_size=2, max_size=6),
       inter_degree=st.integers(1, 4), intra_degree=st.integers(0, 4),
       split=st.sampled_from(["random", "equal"]),
       spanning=st.sampled_from(["tree", "cycle"]),
       ensure=st.booleans(), shuffle=st.booleans(),
       qdeg=st.floats(0.0, 4.0), root_frac=st.floats(0.0, 1.0),
       seed=st.integers(0, 2**32 - 1))
def test_property_random_lifts(sizes, inter_degree, intra_degree, split, spanning,
                               ensure, shuffle, qdeg, root_frac, seed):
    n = len(sizes)
    n_roots = 1 + int(root_frac * (n - 2))          # 1 .. n - 1
    A, labels = arrays(n, sizes, inter_degree=inter_degree, intra_degree=intra_degree,
                       inter_split=split, spanning=spanning,
                       ensure_cluster_spanning_trees=ensure, shuffle=shuffle,
                       quotient_degree=qdeg, n_roots=n_roots, seed=seed)
    assert np.bincount(labels, minlength=n).tolist() == sizes
    assert A.has_canonical_format and np.all(A.diagonal() == 0) and np.all(A.data > 0)
    alpha = assert_eep(A, labels, n)
    assert n_roots_of(alpha) == n_roots and weakly_connected(alpha)
    if ensure:
        assert clusters_spanned_internally(A, labels, n).all()
        # Proposition 1 on the full graph: as many source components as the quotient
        assert source_components(A.T) == n_roots


# ---------------------------------------------------------------------------
# seeds
# ---------------------------------------------------------------------------


def _same(a, b):
    (A, la), (B, lb) = a, b
    return (np.array_equal(la, lb) and np.array_equal(A.indptr, B.indptr)
            and np.array_equal(A.indices, B.indices) and np.array_equal(A.data, B.data))


@pytest.mark.parametrize("options", [{}, dict(shuffle=True), dict(n_roots=None)])
def test_reproducible_from_seed(options):
    args = (7, [3, 4, 5, 6, 2, 8, 1])
    assert _same(arrays(*args, seed=123, **options), arrays(*args, seed=123, **options))
    assert _same(arrays(*args, seed=np.random.default_rng(5), **options),
                 arrays(*args, seed=np.random.default_rng(5), **options))
    assert not _same(arrays(*args, seed=123, **options), arrays(*args, seed=124, **options))
    rng = np.random.default_rng(0)           # a Generator is advanced in place
    assert not _same(arrays(*args, seed=rng, **options), arrays(*args, seed=rng, **options))
    net1 = random_equitable_network(*args, seed=8, **options)
    net2 = random_equitable_network(*args, seed=8, **options)
    assert (net1.adjacency != net2.adjacency).nnz == 0
    assert np.array_equal(net1.labels, net2.labels)


def test_seed_none_gives_fresh_networks():
    a, b = arrays(5, 20, seed=None), arrays(5, 20, seed=None)
    assert not _same(a, b)


def test_random_quotient_reproducible():
    np.testing.assert_array_equal(random_quotient(9, seed=1), random_quotient(9, seed=1))
    assert not np.array_equal(random_quotient(9, seed=1), random_quotient(9, seed=2))


# ---------------------------------------------------------------------------
# random_quotient
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 3, 5, 12, 40])
@pytest.mark.parametrize("mean_degree", [0.0, 0.7, 2.0, 100.0])
def test_random_quotient_roots_and_connectivity(n, mean_degree):
    for n_roots in sorted({1, 2, n // 2, n - 1}):
        if not 1 <= n_roots <= n or 2 <= n_roots == n:
            continue
        for seed in range(5):
            alpha = random_quotient(n, mean_degree=mean_degree, n_roots=n_roots,
                                    alpha_range=(0.2, 0.9), seed=seed)
            assert alpha.shape == (n, n)
            assert np.all(np.diag(alpha) == 0)
            nz = alpha[alpha != 0]
            assert np.all((nz >= 0.2) & (nz <= 0.9))
            assert n_roots_of(alpha) == n_roots
            assert weakly_connected(alpha)
            L_G = np.diag(alpha.sum(axis=1)) - alpha
            zeros = np.sum(np.abs(np.linalg.eigvals(L_G)) < 1e-9)
            assert zeros == n_roots


def test_random_quotient_options():
    a = random_quotient(30, n_roots=None, mean_degree=0.3, weakly_connected=False, seed=0)
    assert not weakly_connected(a)               # sparse ER: isolated clusters remain
    b = random_quotient(30, n_roots=None, mean_degree=0.3, seed=0)
    assert weakly_connected(b)
    c = random_quotient(6, n_roots=6, weakly_connected=False, seed=0)
    assert n_roots_of(c) == 6 and not np.any(c)
    d = random_quotient(50, sparse=True, seed=0)
    assert isinstance(d, sp.csr_array) and d.shape == (50, 50)
    assert n_roots_of(d) == 1 and d.diagonal().sum() == 0
    full = random_quotient(5, mean_degree=10.0, seed=0)    # complete digraph
    assert np.count_nonzero(full) == 20
    assert random_quotient(1, seed=0).tolist() == [[0.0]]


# ---------------------------------------------------------------------------
# arguments
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("args, kwargs, error, match", [
    ((0, 3), {}, ClusteringError, "n_clusters"),
    ((2.0, 3), {}, TypeError, "n_clusters"),
    ((True, 3), {}, TypeError, "n_clusters"),
    ((None, 3), {}, ClusteringError, "n_clusters"),
    ((2, 0), {}, ClusteringError, "cluster_sizes"),
    ((2, [3, 0]), {}, ClusteringError, r"cluster_sizes\[1\]"),
    ((2, [3, 3, 3]), {}, ClusteringError, "n_clusters"),
    ((2, [3.0, 3.0]), {}, TypeError, "cluster_sizes"),
    ((2, "33"), {}, TypeError, "cluster_sizes"),
    ((2, [[3, 3]]), {}, ClusteringError, "one-dimensional"),
    ((None, []), {}, ClusteringError, "cluster_sizes"),
    ((2, 3), dict(inter_degree=0), ValueError, "inter_degree"),
    ((2, 3), dict(inter_degree=1.5), TypeError, "inter_degree"),
    ((2, 3), dict(intra_degree=-1), ValueError, "intra_degree"),
    ((2, 3), dict(weight_range=(0.0, 1.0)), ValueError, "weight_range"),
    ((2, 3), dict(weight_range=(2.0, 1.0)), ValueError, "weight_range"),
    ((2, 3), dict(weight_range=1.0), TypeError, "weight_range"),
    ((2, 3), dict(weight_range=(1.0, np.inf)), ValueError, r"weight_range\[1\]"),
    ((2, 3), dict(alpha_range=(-1.0, 1.0)), ValueError, "alpha_range"),
    ((2, 3), dict(quotient_degree=-1.0), ValueError, "quotient_degree"),
    ((2, 3), dict(quotient_degree="1"), TypeError, "quotient_degree"),
    ((3, 3), dict(n_roots=0), ValueError, "n_roots"),
    ((3, 3), dict(n_roots=4), ValueError, "n_roots"),
    ((3, 3), dict(n_roots=3), ValueError, "n_roots"),
    ((2, 3), dict(inter_split="dirichlet"), ValueError, "inter_split"),
    ((2, 3), dict(spanning="star"), ValueError, "spanning"),
    ((2, 3), dict(ensure_cluster_spanning_trees=1), TypeError,
     "ensure_cluster_spanning_trees"),
    ((2, 3), dict(shuffle="yes"), TypeError, "shuffle"),
    ((2, 3), dict(return_arrays=None), TypeError, "return_arrays"),
    ((2, 3), dict(seed=1.5), TypeError, "seed"),
    ((2, 3), dict(seed=-1), TypeError, "seed"),
    ((1, 5), {}, ClusteringError, "allow_trivial"),
    ((4, 1), {}, ClusteringError, "allow_trivial"),
    ((2, 3), dict(quotient=np.zeros((3, 3))), DimensionError, "n_clusters"),
    ((None, [2, 2]), dict(quotient=np.zeros((3, 3))), DimensionError, "cluster_sizes"),
    ((None, 2), dict(quotient=np.zeros((2, 3))), DimensionError, "square"),
    ((None, 2), dict(quotient=np.zeros(4)), DimensionError, "square"),
    ((None, 2), dict(quotient=[[0, -1], [1, 0]]), ParameterError, "nonnegative"),
    ((None, 2), dict(quotient=[[0, np.nan], [1, 0]]), ParameterError, "NaN"),
    ((None, 2), dict(quotient=[[1, 1], [1, 0]]), ParameterError, "diagonal"),
    ((None, 2), dict(quotient=[["a", "b"], ["c", "d"]]), ParameterTypeError, "numeric"),
    ((None, 2), dict(quotient=np.eye(2) * 1j), ParameterTypeError, "real"),
    ((None, 2), dict(quotient=sp.csr_array(np.eye(2) * 1j)), ParameterTypeError, "real"),
    ((None, 2), dict(quotient=sp.csr_array([[0, 1], [-1, 0]])), ParameterError,
     "nonnegative"),
    ((2, 3), dict(eep_tol=-1.0), ValueError, "eep_tol"),
    ((2, 3), dict(eep_tol="small"), TypeError, "eep_tol"),
    ((None, 2), dict(quotient=np.zeros((2, 2)), n_roots=2), ValueError, "quotient"),
    ((None, 2), dict(quotient=np.zeros((2, 2)), quotient_degree=3), ValueError,
     "quotient"),
])
def test_argument_errors(args, kwargs, error, match):
    with pytest.raises(error, match=match):
        random_equitable_network(*args, **kwargs)


def test_error_classes_are_builtin_subclasses():
    with pytest.raises(ValueError):
        random_equitable_network(2, 0)
    with pytest.raises(ValueError):
        random_equitable_network(None, 2, quotient=np.zeros((2, 3)))


def test_trivial_clusterings_allowed_on_request():
    net = random_equitable_network(1, 5, allow_trivial=True, seed=0)
    assert net.n_clusters == 1 and net.has_cluster_spanning_trees()
    net = random_equitable_network(4, 1, allow_trivial=True, seed=0)
    assert net.n_agents == 4 and net.is_equitable()
    A, labels = arrays(4, 1, seed=0)                    # arrays: no trivial check
    assert A.shape == (4, 4) and labels.tolist() == [0, 1, 2, 3]


def test_tol_is_passed_on():
    net = random_equitable_network(3, 4, seed=0, eep_tol=1e-6)
    assert net.eep_tol == 1e-6


@pytest.mark.parametrize("kwargs, match", [
    (dict(n_clusters=0), "n_clusters"),
    (dict(n_clusters=3, mean_degree=-0.5), "mean_degree"),
    (dict(n_clusters=3, n_roots=3), "n_roots"),
    (dict(n_clusters=3, n_roots=5, weakly_connected=False), "n_roots"),
    (dict(n_clusters=3, alpha_range=(1, 0.5)), "alpha_range"),
    (dict(n_clusters=3, sparse=1), "sparse"),
    (dict(n_clusters=3, weakly_connected=None), "weakly_connected"),
    (dict(n_clusters=3, seed="x"), "seed"),
])
def test_random_quotient_argument_errors(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        random_quotient(**kwargs)


# ---------------------------------------------------------------------------
# scale
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_hundred_thousand_agents():
    A, labels = arrays(200, 500, seed=0, shuffle=True)
    assert A.shape == (100_000, 100_000) and labels.shape == (100_000,)
    assert 400_000 < A.nnz < 1_000_000
    net = random_equitable_network(200, 500, seed=1)
    assert net.n_agents == 100_000
    assert net.is_equitable()
    assert net.has_cluster_spanning_trees()
    assert net.spanning_forest_size() == net.quotient_spanning_forest_size() == 1
