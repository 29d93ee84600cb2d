"""Theorem 3's final states through the block-triangular solver
(graph/_msolve.py), min Re lambda(L-hat) by pruned blocks (graph/_invariant.py)
and the unspanned-cluster search on many small clusters.

Expected values from independent derivations: the spectral projector on the
kernel of L from SVD null spaces (``scipy.linalg.null_space`` of L and L^T,
``Pi = R (Lf^T R)^-1 Lf^T``), ``expm(-L t)`` at large t, ``np.linalg.solve``
of the same M-matrix, dense ``np.linalg.eigvals`` of L-hat built by
tests.references, brute-force reachability (networkx).
"""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.linalg import expm, null_space

from gcons_control import ClusteredNetwork, analyze
from gcons_control.exceptions import ConvergenceError, ParameterTypeError
from gcons_control.graph import _invariant, _msolve, final_states, spectral, topology
from gcons_control.graph.generators import random_equitable_network
from tests.references import (
    quotient_lift,
    ref_laplacian,
    ref_reduced_laplacian,
    ref_unspanned,
)


# ---------------------------------------------------------------------------
# networks: quotients of the benchmark shapes, lifted
# ---------------------------------------------------------------------------
def shape_quotient(N, shape, rng, roots=3):
    """Dense quotient weights: clusters 0..roots-1 are roots; 'chain': i hears
    i - 1 and root i % roots; 'tree': a random earlier cluster and root
    i % roots; 'random': 3 random clusters (one large strong component)."""
    A = np.zeros((N, N))
    for i in range(roots, N):
        if shape == "chain":
            src = [i - 1, i % roots]
        elif shape == "tree":
            src = [int(rng.integers(0, i)), i % roots]
        else:
            src = rng.choice(np.delete(np.arange(N), i), size=3, replace=False).tolist()
        for j in src:
            A[i, j] += rng.uniform(0.5, 2.0)
    return A


def shape_network(N, shape, seed, sizes=None):
    rng = np.random.default_rng(seed)
    alpha = shape_quotient(N, shape, rng)
    sizes = sizes or [int(s) for s in rng.integers(1, 4, N)]
    W, clusters = quotient_lift(alpha, sizes, rng=rng)
    return W, clusters


def ref_projector(W):
    """lim_{t -> inf} expm(-L t) from the null spaces of L and L^T (0 is a
    semisimple eigenvalue of a Laplacian)."""
    L = ref_laplacian(W)
    R = null_space(L)
    Lf = null_space(L.T)
    return R @ np.linalg.solve(Lf.T @ R, Lf.T)


@pytest.fixture
def krylov_everywhere(monkeypatch):
    """Every strong-component block goes to the iterative solver."""
    monkeypatch.setattr(_msolve, "DIRECT_BLOCK", 0)


SHAPES = ["chain", "tree", "random"]


# ---------------------------------------------------------------------------
# final states (Theorem 3, eq. (24)) against dense references
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("seed", [0, 1])
def test_final_state_matrix_matches_null_space_projector(shape, seed):
    W, clusters = shape_network(14, shape, seed)
    net = ClusteredNetwork(W, clusters, convention="in")
    Pi = final_states.final_state_matrix(net, progress=False)
    np.testing.assert_allclose(Pi, ref_projector(W), atol=1e-10)


@pytest.mark.parametrize("shape", SHAPES)
def test_krylov_path_matches_null_space_projector(shape, krylov_everywhere):
    W, clusters = shape_network(16, shape, 3)
    net = ClusteredNetwork(W, clusters, convention="in")
    Pi = final_states.final_state_matrix(net, progress=False)
    np.testing.assert_allclose(Pi, ref_projector(W), atol=1e-10)


def test_final_state_matrix_matches_expm_at_large_t(krylov_everywhere):
    W, clusters = shape_network(8, "random", 5, sizes=[2] * 8)
    net = ClusteredNetwork(W, clusters, convention="in")
    L = ref_laplacian(W)
    ev = np.linalg.eigvals(L)
    t = 60.0 / np.min(ev.real[np.abs(ev) > 1e-9])
    np.testing.assert_allclose(final_states.final_state_matrix(net, progress=False),
                               expm(-L * t), atol=1e-9)


def test_large_strongly_connected_source_null_vector(krylov_everywhere):
    # one big root cluster that is a directed cycle with chords: its left
    # null vector goes through the iterative path on a large block
    rng = np.random.default_rng(7)
    n = 60
    W = np.zeros((n + 4, n + 4))
    for l in range(n):
        W[(l + 1) % n, l] = rng.uniform(0.5, 1.5)
        W[int(rng.integers(n)), l] += rng.uniform(0.1, 0.5) * (rng.random() < 0.3)
    np.fill_diagonal(W, 0.0)
    W[n:, 0] = 1.0                                   # a follower cluster hears node 0
    W[n + 1, n] = W[n, n + 1] = W[n + 3, n + 2] = W[n + 2, n + 3] = 1.0
    W[n + 2:, 0] = 0.0
    W[n + 2:, 1] = 1.0
    clusters = [list(range(n)), [n, n + 1], [n + 2, n + 3]]
    net = ClusteredNetwork(W, clusters, convention="in")
    U, V = final_states.final_state_factors(net, progress=False)
    np.testing.assert_allclose(U @ V.T, ref_projector(W), atol=1e-10)


@pytest.mark.parametrize("c", [1e-6, 1e6])
def test_scaling_the_weights_changes_no_final_state(c, krylov_everywhere):
    W, clusters = shape_network(15, "random", 11)
    ref = final_states.final_state_matrix(ClusteredNetwork(W, clusters, convention="in"), progress=False)
    scaled = ClusteredNetwork(W * c, clusters, convention="in")
    np.testing.assert_allclose(final_states.final_state_matrix(scaled, progress=False),
                               ref, atol=1e-10)
    assert (final_states.final_state_groups(scaled, progress=False)
            == final_states.final_state_groups(ClusteredNetwork(W, clusters, convention="in")))


def test_many_small_clusters_match_the_direct_solve():
    # 2000 clusters of 2 with a random quotient (the benchmark's shape):
    # the Krylov path on L_G restricted to F against a dense solve
    N = 600
    rng = np.random.default_rng(2)
    rows = np.repeat(np.arange(3, N), 4)
    cols = rng.integers(0, N - 1, rows.size)
    cols = cols + (cols >= rows)
    Q = sp.csr_array((rng.uniform(0.5, 2, rows.size), (rows, cols)), shape=(N, N))
    Q.sum_duplicates()
    W, lab = random_equitable_network(None, 2, quotient=Q, seed=0, return_arrays=True)
    net = ClusteredNetwork(W, lab, convention="in")
    Ub = final_states._cluster_weights(net, False)
    r = net.reaches()
    F = np.asarray(r.common)
    assert F.size == N - 3
    Lq = net.quotient_laplacian
    Lq = Lq.toarray() if sp.issparse(Lq) else np.asarray(Lq)
    R = np.setdiff1d(np.arange(N), F)
    ref = np.linalg.solve(Lq[np.ix_(F, F)], -Lq[np.ix_(F, R)] @ Ub[R])
    np.testing.assert_allclose(Ub[F], ref, atol=1e-11)
    np.testing.assert_allclose(Ub.sum(axis=1), 1.0, atol=1e-12)


# ---------------------------------------------------------------------------
# the solver itself
# ---------------------------------------------------------------------------
def random_m_matrix(rng, n, p=0.1, leak=0.05):
    A = (rng.random((n, n)) < p) * rng.uniform(0.2, 1.0, (n, n))
    np.fill_diagonal(A, 0.0)
    return np.diag(A.sum(axis=1) + leak * rng.random(n) + 1e-3) - A


@pytest.mark.parametrize("direct_block", [0, 1, 5, 256])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_msolve_matches_dense_solve(seed, direct_block):
    rng = np.random.default_rng(seed)
    # block triangular with blocks of several sizes, randomly permuted
    M = random_m_matrix(rng, 80, p=0.02)
    M[40:70, 40:70] = random_m_matrix(rng, 30, p=0.3)
    perm = rng.permutation(80)
    M = M[np.ix_(perm, perm)]
    B = rng.standard_normal((80, 3))
    X = _msolve.msolve(sp.csr_array(M), B, direct_block=direct_block, progress=False)
    np.testing.assert_allclose(X, np.linalg.solve(M, B), rtol=1e-9, atol=1e-11)
    x = _msolve.msolve(sp.csr_array(M), B[:, 0], direct_block=direct_block, progress=False)
    assert x.shape == (80,)
    np.testing.assert_allclose(x, X[:, 0], rtol=1e-9, atol=1e-11)


def test_topological_order_is_topological():
    rng = np.random.default_rng(4)
    for _ in range(10):
        n = int(rng.integers(5, 200))
        A = (rng.random((n, n)) < 3.0 / n).astype(float)
        np.fill_diagonal(A, 0)
        nb, lab = _msolve.topological_order(sp.csr_array(A))
        r, c = np.nonzero(A)                  # edge c -> r
        assert np.all(lab[c] <= lab[r])
        # same partition as the strong components
        import networkx as nx
        G = nx.DiGraph()
        G.add_nodes_from(range(n))
        G.add_edges_from(zip(c.tolist(), r.tolist()))
        comps = {frozenset(s) for s in nx.strongly_connected_components(G)}
        assert comps == {frozenset(np.flatnonzero(lab == k).tolist()) for k in range(nb)}


def test_non_convergence_is_a_convergence_error(monkeypatch):
    rng = np.random.default_rng(0)
    n = 300
    # a directed ring with a tiny leak: Jacobi-BiCGSTAB needs about n steps
    M = sp.diags_array([np.ones(n), -np.ones(n - 1)], offsets=[0, -1]).tolil()
    M[0, n - 1] = -(1 - 1e-3)
    M = sp.csr_array(M)
    monkeypatch.setattr(_msolve, "_BICGSTAB_ITER", 2)
    monkeypatch.setattr(_msolve, "_ilu_gmres", lambda A, b, x, norm_A, rtol: x)
    with pytest.raises(ConvergenceError, match=r"block of 300 rows") as info:
        _msolve.msolve(M, rng.standard_normal(n), direct_block=10, what="test solve",
                       progress=False)
    assert info.value.block_size == 300 and info.value.residual > _msolve.SOLVE_RTOL
    assert "SOLVE_RTOL" in str(info.value) and "test solve" in str(info.value)
    # the fallback (ILU-GMRES) solves it when allowed
    monkeypatch.undo()
    monkeypatch.setattr(_msolve, "_BICGSTAB_ITER", 2)
    b = rng.standard_normal(n)
    x = _msolve.msolve(M, b, direct_block=10, progress=False)
    np.testing.assert_allclose(M @ x, b, atol=1e-9)


def test_progress_false_is_quiet_and_progress_is_checked(capsys):
    W, clusters = shape_network(10, "random", 0)
    net = ClusteredNetwork(W, clusters, convention="in")
    analyze(net, progress=False)
    assert capsys.readouterr().err == ""
    with pytest.raises(ParameterTypeError, match="progress"):
        analyze(net, progress="yes")
    with pytest.raises(ParameterTypeError, match="progress"):
        final_states.final_state_groups(net, progress=None)
    with pytest.raises(ParameterTypeError, match="progress"):
        spectral.min_re_reduced_eigenvalue(net, progress=2)


# ---------------------------------------------------------------------------
# min Re lambda(L-hat): pruned blocks against dense eig of L-hat
# ---------------------------------------------------------------------------
def dense_min_re(W, clusters):
    ev = np.linalg.eigvals(ref_reduced_laplacian(W, clusters))
    return float(ev.real.min())


@pytest.mark.parametrize("seed", range(4))
def test_min_re_matches_dense_eig_on_random_equitable_networks(seed, monkeypatch):
    W, lab = random_equitable_network(12, 8, seed=seed, return_arrays=True)
    W = W.toarray()
    clusters = [np.flatnonzero(lab == i).tolist() for i in range(12)]
    ref = dense_min_re(W, clusters)
    for method in ("auto", "dense", "sparse"):
        v = spectral.min_re_reduced_eigenvalue(ClusteredNetwork(W, clusters, convention="in"), method=method,
                                               progress=False)
        assert float(v) == pytest.approx(ref, rel=1e-8), method
    # ARPACK on unions of blocks from the first non-tiny block on
    monkeypatch.setattr(_invariant, "SMALL_BLOCK", 0)
    monkeypatch.setattr(_invariant, "DENSE_WORK", 0.0)
    monkeypatch.setattr(_invariant, "BATCH_ROWS", 20)
    v = spectral.min_re_reduced_eigenvalue(ClusteredNetwork(W, clusters, convention="in"), progress=False)
    assert float(v) == pytest.approx(ref, rel=1e-8)


@pytest.mark.parametrize("shape", SHAPES)
def test_min_re_matches_dense_eig_on_shapes(shape):
    W, clusters = shape_network(12, shape, 1, sizes=[3] * 12)
    v = spectral.min_re_reduced_eigenvalue(ClusteredNetwork(W, clusters, convention="in"), progress=False)
    assert float(v) == pytest.approx(dense_min_re(W, clusters), rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_block_lower_bounds_hold(seed):
    # every eigenvalue of every L-hat block has Re >= the quotient bound g_T
    W, lab = random_equitable_network(10, 6, seed=seed, return_arrays=True)
    net = ClusteredNetwork(W, lab, convention="in")
    b = spectral.strong_component_blocks(net, "reduced")
    q = topology.quotient_condensation(net)
    g = _invariant.quotient_lower_bounds(net, q.labels, q.n_components)
    ev, owner, _ = spectral._dense_eigenvalues(b)
    assert np.all(ev.real >= g[b.group[owner]] - 1e-12 * np.abs(ev).max())
    # and the bound is attained by a block without inner couplings only if tight
    assert np.isfinite(g).all()


@pytest.mark.parametrize("c", [1e-5, 1e5])
def test_min_re_scales_with_the_weights(c, monkeypatch):
    monkeypatch.setattr(_invariant, "DENSE_WORK", 0.0)
    W, lab = random_equitable_network(6, 30, seed=3, return_arrays=True)
    base = float(spectral.min_re_reduced_eigenvalue(ClusteredNetwork(W, lab, convention="in"), progress=False))
    scaled = spectral.min_re_reduced_eigenvalue(ClusteredNetwork(W * c, lab, convention="in"), progress=False)
    assert float(scaled) == pytest.approx(c * base, rel=1e-8)


# ---------------------------------------------------------------------------
# cluster spanning trees on many small clusters
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("local", [False, True])
@pytest.mark.parametrize("seed", range(6))
def test_unspanned_clusters_match_brute_force(seed, local, monkeypatch):
    if local:                       # always the one local search first
        monkeypatch.setattr(topology, "_FEW_SEARCHES", -1)
    rng = np.random.default_rng(seed)
    N, n = 12, 36
    lab = rng.integers(0, N, n)
    lab[:N] = np.arange(N)
    W = (rng.random((n, n)) < 0.06) * rng.uniform(0.5, 1.5, (n, n))
    np.fill_diagonal(W, 0.0)
    clusters = [np.flatnonzero(lab == i).tolist() for i in range(N)]
    net = ClusteredNetwork(W, clusters, convention="in")
    assert net.unspanned_clusters() == ref_unspanned(W, clusters)


@pytest.mark.parametrize("local", [False, True])
def test_unspanned_on_many_small_tree_clusters(local, monkeypatch):
    if local:
        monkeypatch.setattr(topology, "_FEW_SEARCHES", -1)
    rng = np.random.default_rng(3)
    alpha = shape_quotient(20, "random", rng)
    W, clusters = quotient_lift(alpha, [3] * 20, rng=rng)
    W[1, 0] = 0.0                      # break the path inside root cluster 0: 0 -/-> 1
    W[1, 2] = 1.0                      # node 1 now hears node 2 of its own cluster
    net = ClusteredNetwork(W, clusters, convention="in")
    assert net.unspanned_clusters() == ref_unspanned(W, clusters)
